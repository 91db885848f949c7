"""The observation layout: rebuilt from MjData on random states for every v4/v5 env and kwarg set,
semantic facts derived independently, a custom env that mixes every transform, and MuJoCo's own
conventions (free-joint order, spatial vectors rotation first, cinert layout) checked directly."""

from __future__ import annotations

import inspect
import time
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.envs.registration import load_env_creator
from gymnasium.spaces import Box

from mjinspect.observation import (
    LayoutError,
    derive_layout,
    mark_dead,
    observation_report,
    rebuild,
    verify_layout,
)
from mjinspect.render.explain import explain
from mjinspect.report import Minus, ObsRow, RolloutStats
from mjinspect.targets import stock_env_ids

warnings.filterwarnings("ignore")

# --------------------------------------------------------------------------- env cases


def _constructor(env_id: str) -> inspect.Signature:
    return inspect.signature(load_env_creator(gym.registry[env_id].entry_point).__init__)


def _obs_flags(env_id: str) -> dict[str, bool]:
    """Boolean constructor kwargs that shape the observation, with their defaults."""
    return {
        name: p.default
        for name, p in _constructor(env_id).parameters.items()
        if isinstance(p.default, bool) and ("observation" in name or name == "use_contact_forces")
    }


def _other_kwargs(env_id: str) -> list[dict]:
    """Non-default kwarg sets that do not name the observation: frame skip, noise, a weight."""
    params = _constructor(env_id).parameters
    out = [{"frame_skip": 1}] if "frame_skip" in params else []
    if "reset_noise_scale" in params:
        out.append({"reset_noise_scale": 1.0})
    weights = [n for n, p in params.items() if n.endswith("_weight") and p.default is not None]
    out += [{weights[0]: 2.0 * params[weights[0]].default}] if weights else []
    return out


def _cases() -> list[tuple[str, dict]]:
    cases: list[tuple[str, dict]] = []
    for env_id in stock_env_ids():
        cases.append((env_id, {}))
        flags = _obs_flags(env_id)
        flipped = {name: not default for name, default in flags.items()}
        cases += [(env_id, {name: value}) for name, value in flipped.items()]
        if len(flags) > 1:
            cases.append((env_id, flipped))
        elif flags and "reset_noise_scale" in _constructor(env_id).parameters:
            cases.append((env_id, {**flipped, "reset_noise_scale": 1.0}))
        elif not flags:  # no observation kwargs: layout must not move under other kwargs
            cases += [(env_id, kwargs) for kwargs in _other_kwargs(env_id)[:2]]
    cases.append(("Ant-v4", {"use_contact_forces": True, "contact_force_range": (-0.5, 2.0)}))
    cases.append(("Ant-v5", {"contact_force_range": (-0.5, 2.0)}))
    return cases


def _make(env_id: str, **kwargs) -> gym.Env:
    try:
        env = gym.make(env_id, **kwargs)
    except ImportError as exc:
        if env_id == "Pusher-v4" and "mujoco<3" in str(exc):
            pytest.skip(f"Pusher-v4 refuses mujoco {mujoco.__version__}: {exc}")
        raise
    env.reset(seed=0)
    return env


def _case_id(case: tuple[str, dict]) -> str:
    env_id, kwargs = case
    return env_id + "".join(f"-{k}={v}" for k, v in kwargs.items())


@pytest.mark.parametrize("case", _cases(), ids=_case_id)
def test_layout_rebuilds_observation(case):
    env_id, kwargs = case
    env = _make(env_id, **kwargs)
    rows = derive_layout(env)
    obs = env.unwrapped._get_obs()
    assert [r.index for r in rows] == list(range(obs.size))
    assert [r for r in rows if r.transform == "unattributed"] == []
    assert not any(r.dead for r in rows)
    np.testing.assert_array_equal(rebuild(rows, env.unwrapped.data), obs)
    check = verify_layout(env, rows, states=30, seed=1)
    assert check.ok and check.states == 30 and check.max_abs_error <= 1e-9


def test_every_buildable_id_is_covered():
    tested = {env_id for env_id, _ in _cases()}
    for env_id in stock_env_ids():
        assert env_id in tested
    assert {"Ant-v4", "Humanoid-v5", "Reacher-v5", "Pusher-v5"} <= tested


def test_pusher_v4_is_skipped_for_the_stated_reason():
    with pytest.raises(ImportError, match=r"mujoco<3"):
        gym.make("Pusher-v4")


# --------------------------------------------------------------------------- semantic checks


def _by(rows, field: str) -> list[ObsRow]:
    return [r for r in rows if r.field == field]


def _body_id(env, name: str) -> int:
    return mujoco.mj_name2id(env.unwrapped.model, mujoco.mjtObj.mjOBJ_BODY, name)


def test_ant_v5_contact_rows_are_clipped_torque_first():
    env = _make("Ant-v5")
    model = env.unwrapped.model
    rows = derive_layout(env)
    assert len(rows) == 105
    first = (model.nq - 2) + model.nv  # after qpos[2:] and qvel
    row = rows[first]
    assert (row.field, row.element, row.transform, row.clip) == ("cfrc_ext", 6, "clip", (-1, 1))
    assert (row.component, row.unit, row.entity_type) == ("torque_x", "N·m", "body")
    assert row.entity == mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, 1)
    assert explain(row) == f"obs[{first}] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m"
    contact = _by(rows, "cfrc_ext")
    assert [r.element for r in contact] == list(range(6, 6 * model.nbody))
    assert [r.unit for r in contact[:6]] == ["N·m"] * 3 + ["N"] * 3
    assert {r.clip for r in contact} == {(-1.0, 1.0)}


def test_ant_contact_force_range_moves_the_clip_bounds():
    env = _make("Ant-v4", use_contact_forces=True, contact_force_range=(-0.5, 2.0))
    rows = derive_layout(env)
    model = env.unwrapped.model
    assert len(rows) == (model.nq - 2) + model.nv + 6 * model.nbody == 111
    assert {r.clip for r in _by(rows, "cfrc_ext")} == {(-0.5, 2.0)}
    assert len(derive_layout(_make("Ant-v4"))) == 27


def test_ant_free_joint_components():
    rows = derive_layout(_make("Ant-v5", exclude_current_positions_from_observation=False))
    qpos, qvel = _by(rows, "qpos"), _by(rows, "qvel")
    assert [r.component for r in qpos[:7]] == ["x", "y", "z", "qw", "qx", "qy", "qz"]
    assert [r.unit for r in qpos[:7]] == ["m"] * 3 + ["unitless"] * 4
    assert [r.component for r in qvel[:6]] == ["lin_x", "lin_y", "lin_z", "ang_x", "ang_y", "ang_z"]
    assert [r.unit for r in qvel[:6]] == ["m/s"] * 3 + ["rad/s"] * 3
    assert {r.unit for r in qvel[6:]} == {"rad/s"}  # hinge velocities, not "angle (rad)"


@pytest.mark.parametrize("env_id", ["Hopper-v4", "Hopper-v5", "Walker2d-v5"])
def test_hopper_walker_velocities_clip_at_ten(env_id):
    env = _make(env_id)
    rows = derive_layout(env)
    qvel = _by(rows, "qvel")
    assert [r.element for r in qvel] == list(range(env.unwrapped.model.nv))
    assert {(r.transform, r.clip) for r in qvel} == {("clip", (-10.0, 10.0))}
    assert {r.transform for r in _by(rows, "qpos")} == {"identity"}
    model = env.unwrapped.model
    unit = {int(mujoco.mjtJoint.mjJNT_SLIDE): "m/s", int(mujoco.mjtJoint.mjJNT_HINGE): "rad/s"}
    expected = [unit[int(model.jnt_type[model.dof_jntid[d]])] for d in range(model.nv)]
    assert [r.unit for r in qvel] == expected and expected[:3] == ["m/s", "m/s", "rad/s"]


@pytest.mark.parametrize("env_id", ["Reacher-v4", "Reacher-v5"])
def test_reacher_cos_sin_and_xpos_difference(env_id):
    env = _make(env_id)
    rows = derive_layout(env)
    assert [(r.transform, r.field, r.element) for r in rows[:4]] == [
        ("cos", "qpos", 0),
        ("cos", "qpos", 1),
        ("sin", "qpos", 0),
        ("sin", "qpos", 1),
    ]
    assert {r.unit for r in rows[:4]} == {"unitless"}
    diff = [r for r in rows if r.transform == "difference"]
    tip, target = _body_id(env, "fingertip"), _body_id(env, "target")
    assert len(diff) == (3 if env_id.endswith("v4") else 2)
    for c, row in enumerate(diff):
        assert (row.field, row.element, row.component, row.unit) == (
            "xpos",
            3 * tip + c,
            "xyz"[c],
            "m",
        )
        assert row.minus == Minus(field="xpos", element=3 * target + c, entity="target")
    assert explain(diff[0]) == (
        f"obs[{diff[0].index}] = xpos[{tip}].x − xpos[{target}].x — body fingertip − body target, m"
    )


@pytest.mark.parametrize("env_id", ["InvertedDoublePendulum-v4", "InvertedDoublePendulum-v5"])
def test_inverted_double_pendulum_sin_cos_and_clips(env_id):
    env = _make(env_id)
    rows = derive_layout(env)
    nq = env.unwrapped.model.nq
    assert (rows[0].field, rows[0].element, rows[0].transform) == ("qpos", 0, "identity")
    assert [(r.transform, r.element) for r in rows[1:nq]] == [("sin", q) for q in range(1, nq)]
    assert [(r.transform, r.element) for r in rows[nq : 2 * nq - 1]] == [
        ("cos", q) for q in range(1, nq)
    ]
    assert {(r.transform, r.clip) for r in rows[2 * nq - 1 :]} == {("clip", (-10.0, 10.0))}
    assert {r.field for r in rows[2 * nq - 1 :]} == {"qvel", "qfrc_constraint"}
    constraint = _by(rows, "qfrc_constraint")
    assert len(constraint) == (nq if env_id.endswith("v4") else 1)
    assert constraint[0].unit == "N"  # the cart's slide dof


def _tiny_stats(env: gym.Env, *, steps: int, seed: int) -> RolloutStats:
    """A seeded random rollout, standing in for ``mjinspect.stats.rollout_stats`` in this file."""
    rng = np.random.default_rng(seed)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    start = time.perf_counter()
    for _ in range(steps):
        low, high = env.action_space.low, env.action_space.high
        obs, _, terminated, truncated, _ = env.step(rng.uniform(low, high).astype(np.float32))
        seen.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    elapsed = time.perf_counter() - start
    table = np.array(seen)
    return RolloutStats(
        steps=steps,
        seed=seed,
        mean=tuple(table.mean(axis=0)),
        std=tuple(table.std(axis=0)),
        min=tuple(table.min(axis=0)),
        max=tuple(table.max(axis=0)),
        episode_lengths=(),
        episode_returns=(),
        steps_per_second=steps / elapsed,
    )


def test_humanoid_v4_world_rows_and_free_joint_actuator_forces_are_dead():
    env = _make("Humanoid-v4")
    model = env.unwrapped.model
    report = observation_report(env, stats=_tiny_stats(env, steps=25, seed=0), states=10)
    rows = report.rows
    assert report.size == 376 and report.unattributed == 0 and report.verification.ok
    world = [r for r in rows if r.entity_type == "body" and r.entity == "world"]
    assert {r.field for r in world} == {"cinert", "cvel", "cfrc_ext"}
    assert len(world) == 10 + 6 + 6 and all(r.dead for r in world)
    free = [r for r in _by(rows, "qfrc_actuator") if r.element < 6]
    assert [r.component for r in free] == [
        "force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z",
    ]  # fmt: skip
    assert [r.unit for r in free] == ["N"] * 3 + ["N·m"] * 3 and all(r.dead for r in free)
    torso_velocity = [r for r in _by(rows, "cvel") if r.element // 6 == 1]
    assert not any(r.dead for r in torso_velocity)
    assert report.dead == sum(r.dead for r in rows) >= len(world) + len(free)
    assert explain(world[0]).endswith(" [dead]")
    assert len(_by(rows, "cinert")) == 10 * model.nbody


def test_humanoid_v5_drops_world_rows():
    env = _make("Humanoid-v5")
    model = env.unwrapped.model
    rows = derive_layout(env)
    assert len(rows) == 348
    assert min(r.element for r in _by(rows, "cinert")) == 10
    assert min(r.element for r in _by(rows, "qfrc_actuator")) == 6
    assert len(_by(rows, "cinert")) == 10 * (model.nbody - 1)
    assert [r.component for r in _by(rows, "cinert")[:10]] == [
        "I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz", "mcom_x", "mcom_y", "mcom_z", "mass",
    ]  # fmt: skip
    assert [r.unit for r in _by(rows, "cinert")[:10]] == ["kg·m²"] * 6 + ["kg·m"] * 3 + ["kg"]
    no_cinert = derive_layout(_make("Humanoid-v5", include_cinert_in_observation=False))
    assert len(no_cinert) == 348 - 10 * (model.nbody - 1) and not _by(no_cinert, "cinert")


@pytest.mark.parametrize(
    ("env_id", "element"), [("Ant-v5", 7), ("Reacher-v5", 0), ("Hopper-v5", 3)]
)
def test_mutating_one_qpos_element_changes_exactly_its_rows(env_id, element):
    env = _make(env_id)
    data = env.unwrapped.data
    rows = derive_layout(env)
    before = env.unwrapped._get_obs()
    data.qpos[element] += 0.3
    after = env.unwrapped._get_obs()
    changed = set(np.flatnonzero(before != after))
    assert changed and changed == {r.index for r in _by(rows, "qpos") if r.element == element}
    np.testing.assert_array_equal(rebuild(rows, data), after)


def _snapshot(data: mujoco.MjData) -> dict[str, np.ndarray]:
    return {
        name: getattr(data, name).copy()
        for name in dir(data)
        if not name.startswith("_") and isinstance(getattr(data, name), np.ndarray)
    }


def test_mjdata_is_restored_exactly_and_layout_is_deterministic():
    env = _make("Humanoid-v5")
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


def test_a_tampered_layout_fails_verification():
    env = _make("Hopper-v5")
    rows = list(derive_layout(env))
    k = next(i for i, r in enumerate(rows) if r.transform == "clip")
    rows[k] = ObsRow(**{**rows[k].__dict__, "clip": (-9.0, 10.0)})
    check = verify_layout(env, rows, states=20)
    assert not check.ok and check.max_abs_error > 0.5


def test_mark_dead_flags_constant_indices_and_checks_length():
    rows = derive_layout(_make("InvertedPendulum-v5"))
    n = len(rows)
    stats = RolloutStats(
        steps=3,
        seed=0,
        mean=(0.0,) * n,
        std=(0.0,) * n,
        min=(0.0, 1.0, 0.0, 2.0),
        max=(0.0, 1.5, 0.5, 2.0),
        episode_lengths=(),
        episode_returns=(),
        steps_per_second=1.0,
    )
    assert [r.dead for r in mark_dead(rows, stats)] == [True, False, False, True]
    short = RolloutStats(**{**stats.__dict__, "min": (0.0,), "max": (0.0,)})
    with pytest.raises(ValueError, match="stats"):
        mark_dead(rows, short)


def test_not_a_mujoco_env_is_a_layout_error():
    with pytest.raises(LayoutError, match="MujocoEnv"):
        derive_layout(gym.make("CartPole-v1"))


# --------------------------------------------------------------------------- a custom env

PROBE_XML = """
<mujoco model="probe">
  <option timestep="0.01"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="cart" pos="0 0 1">
      <joint name="slider" type="slide" axis="1 0 0" range="-1 1" limited="true"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
      <site name="tip" pos="0 0 0.2"/>
      <body name="pole" pos="0 0 0.1">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.05" mass="0.5"/>
      </body>
    </body>
    <body name="ball" pos="1 0 1">
      <freejoint name="free"/>
      <geom type="sphere" size="0.1" mass="0.3"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slider" gear="10" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
  <sensor>
    <jointpos name="hinge_pos" joint="hinge"/>
    <framepos name="tip_pos" objtype="site" objname="tip"/>
  </sensor>
</mujoco>
"""


class ProbeEnv(MujocoEnv):
    """qpos: slider 0, hinge 1, free 2..8; qvel: slider 0, hinge 1, free 2..7; bodies: world,
    cart, pole, ball."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_path: str, *, dtype: type = np.float64) -> None:
        self.dtype = dtype
        space = Box(-np.inf, np.inf, shape=(17,), dtype=dtype)
        super().__init__(xml_path, 2, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        d = self.data
        return np.array(
            [
                d.qpos[0],  # 0 identity
                np.sin(d.qpos[1]),  # 1
                np.cos(d.qpos[1]),  # 2
                np.clip(d.qvel[0], -2.0, 3.0),  # 3 asymmetric clip
                0.25 * d.qvel[1],  # 4 scale
                d.xpos[1, 0] - d.site_xpos[0, 0],  # 5 difference across two fields
                d.sensordata[0],  # 6 jointpos sensor
                d.sensordata[3],  # 7 framepos z
                d.qpos[5],  # 8 free-joint qw
                d.qvel[5],  # 9 free-joint ang_x
                d.cfrc_ext[3, 4],  # 10 ball force_y
                d.cinert[2, 9],  # 11 pole mass
                1.0,  # 12 a constant
                np.linalg.norm(d.qvel[2:5]),  # 13 three elements
                d.qpos[2] * d.qpos[3],  # 14 two elements, not a difference
                d.qpos[0] + 0.5,  # 15 an offset
                -d.qvel[4],  # 16 scale by -1
            ],
            dtype=self.dtype,
        )

    def reset_model(self) -> np.ndarray:
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


class ClockEnv(ProbeEnv):
    """Reads ``data.time``, which the probes do not vary but random states do."""

    def _get_obs(self) -> np.ndarray:
        return np.array([self.data.qpos[0] * (1.0 + self.data.time)])


@pytest.fixture(scope="module")
def probe_xml(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("probe") / "probe.xml"
    path.write_text(PROBE_XML)
    return str(path)


# (field, element, transform, extra, component, unit) per index; None: unattributed
EXPECTED = [
    ("qpos", 0, "identity", None, "position", "m"),
    ("qpos", 1, "sin", None, "angle", "unitless"),
    ("qpos", 1, "cos", None, "angle", "unitless"),
    ("qvel", 0, "clip", (-2.0, 3.0), "velocity", "m/s"),
    ("qvel", 1, "scale", 0.25, "angular velocity", "rad/s"),
    ("xpos", 3, "difference", Minus("site_xpos", 0, "tip"), "x", "m"),
    ("sensordata", 0, "identity", None, "jointpos", "rad"),
    ("sensordata", 3, "identity", None, "z", "m"),
    ("qpos", 5, "identity", None, "qw", "unitless"),
    ("qvel", 5, "identity", None, "ang_x", "rad/s"),
    ("cfrc_ext", 22, "identity", None, "force_y", "N"),
    ("cinert", 29, "identity", None, "mass", "kg"),
    None,
    None,
    None,
    None,
    ("qvel", 4, "scale", -1.0, "lin_z", "m/s"),
]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_custom_env_mixed_transforms(probe_xml, dtype):
    env = ProbeEnv(probe_xml, dtype=dtype)
    env.reset(seed=0)
    report = observation_report(env, states=20)
    got = []
    for row in report.rows:
        if row.transform == "unattributed":
            assert (row.field, row.entity, row.component) == (None, None, None)
            got.append(None)
            continue
        extra = {"clip": row.clip, "scale": row.scale, "difference": row.minus}.get(row.transform)
        got.append((row.field, row.element, row.transform, extra, row.component, row.unit))
    assert got == EXPECTED
    assert report.unattributed == 4 and report.verification.ok
    assert [r.entity for r in report.rows[:2]] == ["slider", "hinge"]
    assert report.rows[6].entity_type == "sensor" and report.rows[6].entity == "hinge_pos"
    assert report.rows[10].entity == "ball" and report.rows[11].entity == "pole"
    assert explain(report.rows[12]) == "obs[12] = unattributed"
    assert explain(report.rows[3]) == (
        "obs[3] = clip(qvel[0], -2, 3) (slider velocity) — joint slider, m/s"
    )
    assert explain(report.rows[4]) == (
        "obs[4] = 0.25 · qvel[1] (hinge angular velocity) — joint hinge, rad/s"
    )


def test_time_dependent_observation_is_refused(probe_xml):
    env = ClockEnv(probe_xml)
    env.reset(seed=0)
    rows = derive_layout(env)
    assert rows[0].transform == "identity"  # all the probes can see at time 0
    with pytest.raises(LayoutError, match="missed"):
        observation_report(env, states=4)


def test_explain_formats_hand_made_rows_without_a_model():
    row = ObsRow(
        index=5,
        field="qvel",
        element=3,
        entity="hip_1",
        entity_type="joint",
        component="angular velocity",
        transform="identity",
        unit="rad/s",
        dead=True,
    )
    assert explain(row) == "obs[5] = qvel[3] (hip_1 angular velocity) — joint hip_1, rad/s [dead]"
    cos = ObsRow(**{**row.__dict__, "transform": "cos", "field": "qpos", "element": 0,
                    "component": "angle", "unit": "unitless", "dead": False})  # fmt: skip
    assert explain(cos) == "obs[5] = cos(qpos[0]) (hip_1 angle) — joint hip_1, unitless"


# --------------------------------------------------------------------------- MuJoCo's conventions

FREE_BODY = """
<mujoco>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="a" pos="0.3 -0.2 1">
      <freejoint/>
      <inertial pos="0 0 0" mass="2" diaginertia="1 2 3"/>
      <body name="b" pos="0.5 0 0">
        <joint name="slide" type="slide" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture
def free_body():
    model = mujoco.MjModel.from_xml_string(FREE_BODY)
    return model, mujoco.MjData(model)


def test_free_joint_qvel_is_linear_world_then_angular_body(free_body):
    model, data = free_body
    qpos = model.qpos0.copy()
    quarter_z = np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    qpos[3:7] = quarter_z
    moved = qpos.copy()
    mujoco.mj_integratePos(model, moved, np.array([1.0, 0, 0, 0, 0, 0, 0]), 0.1)
    np.testing.assert_allclose(moved[:3] - qpos[:3], [0.1, 0, 0], atol=1e-15)  # world x
    turned = qpos.copy()
    mujoco.mj_integratePos(model, turned, np.array([0, 0, 0, 0.2, 0, 0, 0]), 0.5)
    step = np.array([np.cos(0.05), np.sin(0.05), 0, 0])  # 0.1 rad about the body's x
    expected = np.empty(4)
    mujoco.mju_mulQuat(expected, quarter_z, step)  # body frame: q ⊗ dq
    np.testing.assert_allclose(turned[3:7], expected, atol=1e-12)


def test_cvel_is_rotation_first_and_cfrc_ext_torque_first(free_body):
    model, data = free_body
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "b")
    data.qvel[6] = 0.7  # slide along y: pure translation of b relative to a
    data.xfrc_applied[b] = [0, 0, 5.0, 0, 0, 0]  # xfrc_applied is force first
    mujoco.mj_forward(model, data)
    mujoco.mj_rnePostConstraint(model, data)
    np.testing.assert_allclose(data.cvel[b, :3], 0, atol=1e-15)
    np.testing.assert_allclose(data.cvel[b, 3:], [0, 0.7, 0], atol=1e-15)
    np.testing.assert_allclose(data.cfrc_ext[b, 3:], [0, 0, 5.0], atol=1e-12)


def test_cinert_layout(free_body):
    model, data = free_body
    mujoco.mj_forward(model, data)
    a, b = 1, 2
    np.testing.assert_allclose(data.cinert[:, 9], model.body_mass)
    offset = data.xipos - data.subtree_com[model.body_rootid]
    np.testing.assert_allclose(data.cinert[:, 6:9], model.body_mass[:, None] * offset, atol=1e-12)
    # body a: principal axes aligned with the world, so its own inertia shows on I_xx, I_yy, I_zz
    # plus the parallel-axis term of its offset from the subtree's centre of mass.
    dx = offset[a]
    parallel = model.body_mass[a] * (dx @ dx * np.eye(3) - np.outer(dx, dx))
    inertia = np.diag([1.0, 2.0, 3.0]) + parallel
    np.testing.assert_allclose(data.cinert[a, :3], np.diag(inertia), atol=1e-12)
    np.testing.assert_allclose(data.cinert[a, 3:6], inertia[[0, 0, 1], [1, 2, 2]], atol=1e-12)
    assert b == model.nbody - 1
