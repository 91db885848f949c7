"""The probed action layouts of the env families outside Gymnasium: Gymnasium-Robotics' Fetch and
Franka Kitchen, Meta-World, dm_control through shimmy.

Fetch, Kitchen and Meta-World build on mujoco 3.3.0–3.11.0 (Meta-World up to 3.16.0): run this
file in that venv (``.ci/run``'s second one); dm_control needs mujoco ≥ 4.0.1. Each test skips,
saying why, where its package is missing or its env does not build on the installed mujoco.
Expected values come from the envs' own attributes (``action_scale``, ``mocap_low``, the weld
constraint, the actuators' joints), not from mjinspect.
"""

from __future__ import annotations

import time
import warnings

import gymnasium as gym
import mujoco
import pytest

from mjinspect.introspect.action import action_report
from mjinspect.introspect.model import model_report
from mjinspect.introspect.physics import find_physics
from mjinspect.introspect.report import ActionBase
from tests.conftest import use_package

BUDGET = 1.0  # s: probing one env's actions; describe as a whole has 3 s


def _make(env_id: str, **kwargs) -> gym.Env:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return gym.make(env_id, **kwargs)
    except Exception as exc:  # noqa: BLE001 - the package's own build failing on this mujoco
        pytest.skip(f"{env_id} does not build on mujoco {mujoco.__version__}: {exc!r}"[:300])


def _probe(env: gym.Env):
    physics = find_physics(env)
    model = model_report(physics.model)
    start = time.perf_counter()
    report = action_report(env, model, seed=0, physics=physics)
    return report, time.perf_counter() - start, physics.model


def _welded_to(model: mujoco.MjModel, mocap_body: int) -> int:
    """The body a weld constraint ties ``mocap_body`` to."""
    for e in range(model.neq):
        one, two = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        if int(model.eq_type[e]) == int(mujoco.mjtEq.mjEQ_WELD) and mocap_body in (one, two):
            return two if one == mocap_body else one
    raise AssertionError("no weld on the mocap body")


@pytest.fixture(scope="module")
def robotics():
    return use_package("gymnasium_robotics")


def test_fetch_moves_its_mocap_from_the_welded_gripper_and_its_fingers_from_their_joints(
    robotics,
):
    env = _make("FetchPickAndPlace-v4")
    report, seconds, model = _probe(env)
    assert seconds < BUDGET
    assert report.verification.ok and report.note is None
    mocap = next(b for b in range(model.nbody) if model.body_mocapid[b] >= 0)
    gripper = _welded_to(model, mocap)
    for c in range(3):
        row = report.rows[c]
        (effect,) = row.effects
        assert (row.mapping, effect.field, effect.element, effect.scale) == (
            "delta",
            "mocap_pos",
            c,
            0.05,
        )
        assert effect.base == ActionBase(
            "xpos", 3 * gripper + c, model.body(gripper).name, "body", "xyz"[c]
        )
        assert effect.offset == 0 and effect.clip is None
    fingers = report.rows[3]
    assert fingers.mapping == "delta"
    assert [e.element for e in fingers.effects] == list(range(model.nu)) == [0, 1]
    for e in fingers.effects:
        joint = int(model.actuator_trnid[e.element, 0])
        assert e.base.field == "qpos" and e.base.element == model.jnt_qposadr[joint]
        assert e.base.entity == model.joint(joint).name and (e.scale, e.offset) == (1.0, 0.0)
    # the orientation is the gripper's own plus the env's fixed (1, 0, 1, 0), every step
    quat = [(e.field, e.base.field, e.base.entity, e.offset) for e in report.set_each_step]
    assert quat == [
        ("mocap_quat", "xquat", model.body(gripper).name, q) for q in (1.0, 0.0, 1.0, 0.0)
    ]
    env.close()


def test_a_blocked_fetch_gripper_index_moves_nothing(robotics):
    env = _make("FetchPush-v4")
    assert env.unwrapped.block_gripper and env.unwrapped.model.nu == 0
    report, _, _ = _probe(env)
    assert report.rows[3].mapping == "none" and report.rows[3].effects == ()
    assert [r.mapping for r in report.rows[:3]] == ["delta"] * 3
    env.close()


def test_franka_kitchen_starts_from_its_own_record_of_the_arm(robotics):
    env = _make("FrankaKitchen-v1")
    report, seconds, _ = _probe(env)
    assert seconds < BUDGET
    # ctrl = clip(last observed (noisy) qpos + clipped velocity × dt): an env attribute
    assert [r.mapping for r in report.rows] == ["state"] * 9
    assert all(e.offset_varies and e.base is None for r in report.rows for e in r.effects)
    env.close()


def test_meta_world_clips_its_mocap_delta_to_the_mocap_box_and_opens_both_fingers():
    use_package("metaworld")
    env = _make("Meta-World/MT1", env_name="drawer-open-v3")
    sawyer = env.unwrapped
    report, seconds, _ = _probe(env)
    assert seconds < BUDGET
    assert report.verification.ok and report.note is None
    for c in range(3):
        (effect,) = report.rows[c].effects
        assert report.rows[c].mapping == "delta"
        assert effect.base == ActionBase("mocap_pos", c, "mocap", "body", "xyz"[c])
        assert effect.scale == sawyer.action_scale
        assert effect.clip == (sawyer.mocap_low[c], sawyer.mocap_high[c])
    grip = report.rows[3]
    assert grip.mapping == "affine"
    assert [(e.field, e.element, e.scale, e.offset) for e in grip.effects] == [
        ("ctrl", 0, 1.0, 0.0),
        ("ctrl", 1, -1.0, 0.0),
    ]
    assert [(e.field, e.offset, e.base) for e in report.set_each_step] == [
        ("mocap_quat", q, None) for q in (1.0, 0.0, 1.0, 0.0)
    ]
    # probing reset the env: its step counter did not run out
    assert sawyer.curr_path_length == 0
    env.step(env.action_space.sample())
    env.close()


def test_dm_control_writes_actions_to_ctrl_one_to_one():
    use_package("shimmy")
    env = _make("dm_control/cheetah-run-v0")
    report, seconds, model = _probe(env)
    assert seconds < BUDGET
    assert report.identity and report.size == model.nu == 6
    assert [r.actuator for r in report.rows] == [model.actuator(i).name for i in range(6)]
    env.close()
