"""Tests of mjinspect.action: action index → actuator → target joint/tendon/site, gear, bounds.

Checked against MuJoCo's own arrays (``actuator_trnid``, ``actuator_gear``, ``jnt_qposadr`` …) and
against what MuJoCo does with the control: the generalized force it applies (``qfrc_actuator``).
"""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.action import action_report
from mjinspect.model import model_report
from mjinspect.naming import trn_obj
from mjinspect.targets import load

# A motor on a hinge with gear 150, a tendon actuator, a site actuator, a position servo and an
# unnamed motor whose forcerange clips before its gear — in an order that is not the qpos order.
ARM = """
<mujoco model="arm">
  <option timestep="0.01"/>
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="shoulder" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
      <body name="lower" pos="0.3 0 0">
        <joint name="elbow" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
        <site name="hand" pos="0.3 0 0"/>
        <body name="finger" pos="0.3 0 0">
          <joint name="slide" type="slide" axis="1 0 0" range="-0.05 0.05"/>
          <geom size="0.02"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="coupler"><joint joint="shoulder" coef="1"/><joint joint="elbow" coef="-1"/></fixed>
  </tendon>
  <actuator>
    <motor name="elbow_motor" joint="elbow" gear="150" ctrlrange="-1 1"/>
    <motor name="pull" tendon="coupler" gear="2" ctrlrange="0 1"/>
    <general name="thrust" site="hand" gear="0 0 1 0 0 0" ctrlrange="-1 1"/>
    <position name="servo" joint="slide" kp="50" ctrlrange="-0.05 0.05"/>
    <motor joint="shoulder" gear="30" ctrlrange="-2 2" forcerange="-1 1"/>
  </actuator>
</mujoco>
"""


class XmlEnv(MujocoEnv):
    """The smallest MujocoEnv around an MJCF file: gymnasium sets up its action space."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"]}

    def __init__(self, path: str, render_fps: int):
        self.metadata = {**self.metadata, "render_fps": render_fps}
        model = mujoco.MjModel.from_xml_path(path)
        space = Box(-np.inf, np.inf, (model.nq + model.nv,), np.float64)
        super().__init__(path, 1, observation_space=space)

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}

    def _get_obs(self):
        return np.concatenate([self.data.qpos, self.data.qvel])

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


def xml_env(tmp_path_factory, xml: str, name: str) -> XmlEnv:
    path = tmp_path_factory.mktemp("action") / f"{name}.xml"
    path.write_text(xml)
    env = XmlEnv(str(path), render_fps=100)  # timestep 0.01, frame_skip 1
    env.reset(seed=0)
    return env


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    env = xml_env(tmp_path_factory, ARM, "arm")
    yield env, action_report(env, model_report(env.model))
    env.close()


@pytest.mark.parametrize("i", range(5))
def test_each_row_is_the_models_actuator_i(arm, i):
    env, report = arm
    model = env.model
    row = report.rows[i]
    obj = trn_obj(int(model.actuator_trntype[i]))
    target_id = int(model.actuator_trnid[i, 0])
    assert row.index == i
    assert row.target == mujoco.mj_id2name(model, obj, target_id)
    assert row.target_type == obj.name.removeprefix("mjOBJ_").lower()
    if row.target_type == "joint":
        assert row.qpos_adr == model.jnt_qposadr[target_id]
        assert row.dof_adr == model.jnt_dofadr[target_id]
    else:
        assert row.qpos_adr is None and row.dof_adr is None
    assert row.gear == model.actuator_gear[i, 0]
    assert row.ctrlrange == tuple(model.actuator_ctrlrange[i])
    # the bounds come from the env's action space, which gymnasium takes from ctrlrange
    assert (row.low, row.high) == (env.action_space.low[i], env.action_space.high[i])
    assert (row.low, row.high) == pytest.approx(tuple(model.actuator_ctrlrange[i]), rel=1e-7)


@pytest.mark.parametrize(
    ("i", "actuator", "named", "target", "gear", "force_range", "unit"),
    [
        (0, "elbow_motor", True, "joint elbow", 150.0, (-150.0, 150.0), "N·m"),
        (1, "pull", True, "tendon coupler", 2.0, (0.0, 2.0), "-"),
        (2, "thrust", True, "site hand", 0.0, None, "-"),
        (3, "servo", True, "joint slide", 1.0, None, "N"),  # kp × (ctrl − qpos): state-dependent
        (4, "actuator 4 (on shoulder)", False, "joint shoulder", 30.0, (-30.0, 30.0), "N·m"),
    ],
)
def test_rows_say_actuator_target_gear_and_force_range(
    arm, i, actuator, named, target, gear, force_range, unit
):
    row = arm[1].rows[i]
    assert (row.actuator, row.actuator_named) == (actuator, named)
    assert f"{row.target_type} {row.target}" == target
    assert row.gear == gear
    assert row.generalized_force_range == force_range and row.force_unit == unit


@pytest.mark.parametrize("i", [0, 1, 4])
@pytest.mark.parametrize("end", [0, 1])
def test_the_force_range_is_what_mujoco_applies_at_the_control_bounds(arm, i, end):
    env, report = arm
    model, row = env.model, report.rows[i]
    data = mujoco.MjData(model)
    data.ctrl[i] = row.ctrlrange[end]
    mujoco.mj_forward(model, data)
    force = row.generalized_force_range[end]
    if row.target_type == "joint":
        expected = np.zeros(model.nv)
        expected[row.dof_adr] = force
    else:  # the coupler tendon: +1 × shoulder, −1 × elbow
        expected = force * np.array([1.0, -1.0, 0.0])
    np.testing.assert_allclose(data.qfrc_actuator, expected, atol=1e-9)


def test_the_env_writes_action_i_to_actuator_i(arm):
    env, report = arm
    action = np.array([(r.low + r.high) / 2 + (r.high - r.low) / 4 for r in report.rows])
    env.step(action)
    np.testing.assert_array_equal(env.unwrapped.data.ctrl, action)
    assert report.size == env.action_space.shape[0] == env.model.nu


def test_order_differs_from_qpos_order_and_says_how(arm):
    report = arm[1]
    assert report.order_differs
    assert report.order_note == (
        "action order differs from the joints' qpos order: action 0 → elbow (qpos 1), "
        "action 3 → slide (qpos 2), action 4 → shoulder (qpos 0)"
    )


@pytest.mark.xfail(
    strict=True,
    reason="ActionRow.gear is gear[0] alone: a site actuator with gear '0 0 1 0 0 0' (a thrust "
    "along z) is shown with gear 0 in the action layout",
)
def test_a_site_actuators_gear_is_not_reported_as_zero(arm):
    env, report = arm
    assert tuple(env.model.actuator_gear[2]) == (0, 0, 1, 0, 0, 0)
    assert report.rows[2].gear != 0


def test_an_action_space_that_is_not_one_entry_per_actuator_is_refused(arm):
    env = SimpleNamespace(action_space=Box(-1.0, 1.0, (2,)))
    with pytest.raises(
        ValueError, match="action space has 2 entries but the model has 5 actuators"
    ):
        action_report(env, model_report(arm[0].model))


def test_ant_v4_action_order_is_not_its_joint_order():
    loaded = load("Ant-v4")
    model = loaded.model
    report = action_report(loaded.env, model_report(model))
    joints = model.actuator_trnid[:, 0]
    assert [r.target for r in report.rows] == [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(j)) for j in joints
    ]
    assert [r.target for r in report.rows[:3]] == ["hip_4", "ankle_4", "hip_1"]
    qpos = [r.qpos_adr for r in report.rows]
    assert qpos == list(model.jnt_qposadr[joints]) and qpos != sorted(qpos)
    assert report.order_differs
    for r in report.rows:
        assert f"action {r.index} → {r.target} (qpos {r.qpos_adr})" in report.order_note
    assert [r.gear for r in report.rows] == list(model.actuator_gear[:, 0]) == [150.0] * 8
    assert [r.generalized_force_range for r in report.rows] == [(-150.0, 150.0)] * 8
    assert [(r.low, r.high) for r in report.rows] == [tuple(c) for c in model.actuator_ctrlrange]
    loaded.close()


ORIENTATION = """<mujoco><option timestep="0.01"/><worldbody>
  <body name="b"><joint name="ball" type="ball"/><geom size=".1"/></body></worldbody>
  <actuator><orientation name="ori" joint="ball" kp="1" ctrlrange="-1 1"/>
    <motor name="spin" joint="ball" gear="0 0 1 0 0 0" ctrlrange="-1 1"/></actuator></mujoco>"""


@pytest.mark.xfail(
    strict=True,
    reason="mujoco 4: model.nu counts controls, not actuators (nactuator); an <orientation> "
    "actuator takes 3 controls, and model_report indexes per-actuator arrays up to nu "
    "(IndexError), so 'action index i is actuator i' no longer holds",
)
def test_an_actuator_with_several_controls_covers_several_action_indices(tmp_path_factory):
    env = xml_env(tmp_path_factory, ORIENTATION, "orientation")
    model = env.model
    assert (model.nactuator, model.nu, env.action_space.shape) == (2, 4, (4,))
    report = action_report(env, model_report(model))
    assert [r.actuator for r in report.rows] == ["ori", "ori", "ori", "spin"]
    env.close()
