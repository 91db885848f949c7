"""``mjinspect.introspect.observation.probe``: what `derive_layout` finds in the stock envs (contact forces
clipped torque first, clip bounds that follow kwargs, sin/cos, differences), a custom env that
mixes every transform, MjData restored exactly, and an env that is not a MujocoEnv refused."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from observation_envs import body_id, by, make, probe_env

from mjinspect.introspect.observation import (
    LayoutError,
    derive_layout,
    observation_report,
    rebuild,
    verify_layout,
)
from mjinspect.introspect.observation.fields import FIELD_SIZES
from mjinspect.introspect.observation.probe import observed
from mjinspect.introspect.report import Minus

# --------------------------------------------------------------------------- stock envs


def test_ant_v5_contact_rows_are_clipped_torque_first():
    env = make("Ant-v5")
    model = env.unwrapped.model
    rows = derive_layout(env)
    assert len(rows) == 105
    first = (model.nq - 2) + model.nv  # after qpos[2:] and qvel
    row = rows[first]
    assert (row.field, row.element, row.transform, row.clip) == ("cfrc_ext", 6, "clip", (-1, 1))
    assert (row.component, row.unit, row.entity_type) == ("torque_x", "N·m", "body")
    assert row.entity == mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, 1)
    contact = by(rows, "cfrc_ext")
    assert [r.element for r in contact] == list(range(6, 6 * model.nbody))
    assert [r.unit for r in contact[:6]] == ["N·m"] * 3 + ["N"] * 3
    assert {r.clip for r in contact} == {(-1.0, 1.0)}


def test_ant_contact_force_range_moves_the_clip_bounds():
    env = make("Ant-v4", use_contact_forces=True, contact_force_range=(-0.5, 2.0))
    rows = derive_layout(env)
    model = env.unwrapped.model
    assert len(rows) == (model.nq - 2) + model.nv + 6 * model.nbody == 111
    assert {r.clip for r in by(rows, "cfrc_ext")} == {(-0.5, 2.0)}
    assert len(derive_layout(make("Ant-v4"))) == 27


def test_ant_free_joint_components():
    rows = derive_layout(make("Ant-v5", exclude_current_positions_from_observation=False))
    qpos, qvel = by(rows, "qpos"), by(rows, "qvel")
    assert [r.component for r in qpos[:7]] == ["x", "y", "z", "qw", "qx", "qy", "qz"]
    assert [r.unit for r in qpos[:7]] == ["m"] * 3 + ["unitless"] * 4
    assert [r.component for r in qvel[:6]] == ["lin_x", "lin_y", "lin_z", "ang_x", "ang_y", "ang_z"]
    assert [r.unit for r in qvel[:6]] == ["m/s"] * 3 + ["rad/s"] * 3
    assert {r.unit for r in qvel[6:]} == {"rad/s"}  # hinge velocities, not "angle (rad)"


@pytest.mark.parametrize("env_id", ["Hopper-v4", "Hopper-v5", "Walker2d-v5"])
def test_hopper_walker_velocities_clip_at_ten(env_id):
    env = make(env_id)
    rows = derive_layout(env)
    qvel = by(rows, "qvel")
    assert [r.element for r in qvel] == list(range(env.unwrapped.model.nv))
    assert {(r.transform, r.clip) for r in qvel} == {("clip", (-10.0, 10.0))}
    assert {r.transform for r in by(rows, "qpos")} == {"identity"}
    model = env.unwrapped.model
    unit = {int(mujoco.mjtJoint.mjJNT_SLIDE): "m/s", int(mujoco.mjtJoint.mjJNT_HINGE): "rad/s"}
    expected = [unit[int(model.jnt_type[model.dof_jntid[d]])] for d in range(model.nv)]
    assert [r.unit for r in qvel] == expected and expected[:3] == ["m/s", "m/s", "rad/s"]


@pytest.mark.parametrize("env_id", ["Reacher-v4", "Reacher-v5"])
def test_reacher_cos_sin_and_xpos_difference(env_id):
    env = make(env_id)
    rows = derive_layout(env)
    assert [(r.transform, r.field, r.element) for r in rows[:4]] == [
        ("cos", "qpos", 0),
        ("cos", "qpos", 1),
        ("sin", "qpos", 0),
        ("sin", "qpos", 1),
    ]
    assert {r.unit for r in rows[:4]} == {"unitless"}
    diff = [r for r in rows if r.transform == "difference"]
    tip, target = body_id(env, "fingertip"), body_id(env, "target")
    assert len(diff) == (3 if env_id.endswith("v4") else 2)
    for c, row in enumerate(diff):
        assert (row.field, row.element, row.component, row.unit) == (
            "xpos",
            3 * tip + c,
            "xyz"[c],
            "m",
        )
        assert row.minus == Minus(field="xpos", element=3 * target + c, entity="target")


@pytest.mark.parametrize("env_id", ["InvertedDoublePendulum-v4", "InvertedDoublePendulum-v5"])
def test_inverted_double_pendulum_sin_cos_and_clips(env_id):
    env = make(env_id)
    rows = derive_layout(env)
    nq = env.unwrapped.model.nq
    assert (rows[0].field, rows[0].element, rows[0].transform) == ("qpos", 0, "identity")
    assert [(r.transform, r.element) for r in rows[1:nq]] == [("sin", q) for q in range(1, nq)]
    assert [(r.transform, r.element) for r in rows[nq : 2 * nq - 1]] == [
        ("cos", q) for q in range(1, nq)
    ]
    assert {(r.transform, r.clip) for r in rows[2 * nq - 1 :]} == {("clip", (-10.0, 10.0))}
    assert {r.field for r in rows[2 * nq - 1 :]} == {"qvel", "qfrc_constraint"}
    constraint = by(rows, "qfrc_constraint")
    assert len(constraint) == (nq if env_id.endswith("v4") else 1)
    assert constraint[0].unit == "N"  # the cart's slide dof


def test_humanoid_v5_drops_world_rows():
    env = make("Humanoid-v5")
    model = env.unwrapped.model
    rows = derive_layout(env)
    assert len(rows) == 348
    assert min(r.element for r in by(rows, "cinert")) == 10
    assert min(r.element for r in by(rows, "qfrc_actuator")) == 6
    assert len(by(rows, "cinert")) == 10 * (model.nbody - 1)
    assert [r.component for r in by(rows, "cinert")[:10]] == [
        "I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz", "mcom_x", "mcom_y", "mcom_z", "mass",
    ]  # fmt: skip
    assert [r.unit for r in by(rows, "cinert")[:10]] == ["kg·m²"] * 6 + ["kg·m"] * 3 + ["kg"]
    no_cinert = derive_layout(make("Humanoid-v5", include_cinert_in_observation=False))
    assert len(no_cinert) == 348 - 10 * (model.nbody - 1) and not by(no_cinert, "cinert")


@pytest.mark.parametrize(
    ("env_id", "element"), [("Ant-v5", 7), ("Reacher-v5", 0), ("Hopper-v5", 3)]
)
def test_mutating_one_qpos_element_changes_exactly_its_rows(env_id, element):
    env = make(env_id)
    data = env.unwrapped.data
    rows = derive_layout(env)
    before = env.unwrapped._get_obs()
    data.qpos[element] += 0.3
    after = env.unwrapped._get_obs()
    changed = set(np.flatnonzero(before != after))
    assert changed and changed == {r.index for r in by(rows, "qpos") if r.element == element}
    np.testing.assert_array_equal(rebuild(rows, data), after)


def _snapshot(data: mujoco.MjData) -> dict[str, np.ndarray]:
    """Every array of ``data``; without ``mj_copyData`` (mujoco 3.3.0) the arrays sized by the
    model only, and not the constraint and island arrays or addresses into them: they live in
    MuJoCo's arena, laid out anew by every ``mj_forward`` (two reads of an unused
    ``dof_island`` differ), so they hold no state."""
    names = [
        name
        for name in dir(data)
        if not name.startswith("_") and isinstance(getattr(data, name), np.ndarray)
    ]
    if not hasattr(mujoco, "mj_copyData"):
        names = [n for n in names if n in FIELD_SIZES and "island" not in n and "efc" not in n]
    return {name: getattr(data, name).copy() for name in names}


def test_mjdata_is_restored_exactly_and_layout_is_deterministic():
    env = make("Humanoid-v5")
    data = env.unwrapped.data
    for _ in range(5):
        env.step(env.action_space.sample())
    before, time_before = _snapshot(data), data.time
    rows = derive_layout(env)
    assert verify_layout(env, rows, states=6).ok
    after = _snapshot(data)
    assert data.time == time_before and before.keys() == after.keys()
    for name in before:
        np.testing.assert_array_equal(after[name], before[name], err_msg=name)
    assert derive_layout(env) == rows


def test_not_a_mujoco_env_is_a_layout_error():
    with pytest.raises(LayoutError, match="CartPoleEnv holds no MjModel and MjData"):
        derive_layout(gym.make("CartPole-v1"))


# --------------------------------------------------------------------------- a custom env

# (field, element, transform, extra, component, unit) per index of ProbeEnv; None: unattributed
EXPECTED = [
    ("qpos", 0, "identity", None, "position", "m"),
    ("qpos", 1, "sin", None, "angle", "unitless"),
    ("qpos", 1, "cos", None, "angle", "unitless"),
    ("qvel", 0, "clip", (-2.0, 3.0), "velocity", "m/s"),
    # 0.25·ω is ω over a constant angular velocity, 4 rad/s (`units.scaled_unit`)
    ("qvel", 1, "scale", 0.25, "angular velocity", "unitless (÷ 4 rad/s)"),
    ("xpos", 3, "difference", Minus("site_xpos", 0, "tip"), "x", "m"),
    ("sensordata", 0, "identity", None, "jointpos", "rad"),
    ("sensordata", 3, "identity", None, "z", "m"),
    ("qpos", 5, "identity", None, "qw", "unitless"),
    ("qvel", 5, "identity", None, "ang_x", "rad/s"),
    ("cfrc_ext", 22, "identity", None, "force_y", "N"),
    ("cinert", 29, "identity", None, "mass", "kg"),
    (None, None, "constant", 1.0, None, "-"),
    None,
    None,
    ("qpos", 0, "offset", 0.5, "position", "m"),
    ("qvel", 4, "scale", -1.0, "lin_z", "m/s"),
]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_custom_env_mixed_transforms(tmp_path, dtype):
    report = observation_report(probe_env(tmp_path, dtype=dtype), states=20)
    got = []
    for row in report.rows:
        if row.transform == "unattributed":
            assert (row.field, row.entity, row.component) == (None, None, None)
            got.append(None)
            continue
        extra = {
            "clip": row.clip,
            "scale": row.scale,
            "difference": row.minus,
            "constant": row.offset,
            "offset": row.offset,
        }.get(row.transform)
        got.append((row.field, row.element, row.transform, extra, row.component, row.unit))
    assert got == EXPECTED
    assert report.unattributed == 2 and report.verification.ok
    assert [r.note for r in report.rows[13:15]] == [
        "depends on 3 MjData elements at once",
        "depends on MjData elements through a function mjinspect does not fit",
    ]
    assert [r.entity for r in report.rows[:2]] == ["slider", "hinge"]
    assert report.rows[6].entity_type == "sensor" and report.rows[6].entity == "hinge_pos"
    assert report.rows[10].entity == "ball" and report.rows[11].entity == "pole"


# --------------------------------------------------------------------------- finding the env


def test_observed_unwraps_and_reads_float64(tmp_path):
    env = gym.wrappers.TimeLimit(probe_env(tmp_path, dtype=np.float32), max_episode_steps=5)
    found = observed(env)
    assert found.physics.owner is env.unwrapped and found.physics.data is env.unwrapped.data
    assert found.observer.how == "env.unwrapped._get_obs()"
    obs = found.observe()
    assert obs.dtype == np.float64 and obs.shape == (17,)
    np.testing.assert_array_equal(obs, env.unwrapped._get_obs().astype(np.float64))
    assert found.rtol == 16 * float(np.finfo(np.float32).eps)


# --------------------------------------------------------------------------- derived quantities


def test_quantities_mujoco_derives_are_fitted_on_consistent_states(tmp_path):
    from tests.observation_envs import derived_env

    report = observation_report(derived_env(tmp_path), states=20)
    rows = report.rows
    assert report.unattributed == 0 and report.verification.ok
    velocity = [r.derivation for r in rows[:3]]
    assert [(d.kind, d.obj_type, d.label, d.component) for d in velocity] == [
        ("velocity", "site", "tip", c) for c in (3, 4, 5)
    ]
    assert {r.scale for r in rows[:3]} == {0.02}  # dt = 2 × 0.01
    angles = [r.derivation for r in rows[3:6]]
    assert {(d.kind, d.label) for d in angles} == {("euler", "arm")}
    # one convention reproduces all three (rxyz, or szyx with the angles reversed)
    assert len({d.axes for d in angles}) == 1
    relative = [r.derivation for r in rows[6:9]]
    assert [(d.kind, d.label, d.ref_label, d.component) for d in relative] == [
        ("relative", "tip", "base", c) for c in range(3)
    ]
    (distance,) = rows[9:]
    assert distance.derivation.kind == "distance" and distance.scale == 2.0
    assert {distance.derivation.label, distance.derivation.ref_label} == {"tip", "base"}


def test_quaternions_and_euler_angles_match_scipy_signs_and_conventions():
    rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    from mjinspect.introspect.observation.derived import EULER_AXES, euler, quaternion

    mats = rotation.random(64, random_state=3).as_matrix()
    np.testing.assert_allclose(quaternion(mats, "xyzw"), rotation.from_matrix(mats).as_quat())
    for axes in EULER_AXES:  # scipy: lower case extrinsic (s), upper case intrinsic (r)
        seq = axes[1:] if axes[0] == "s" else axes[1:].upper()
        expected = rotation.from_matrix(mats).as_euler(seq)
        np.testing.assert_allclose(euler(mats, axes), expected, atol=1e-9, err_msg=axes)
