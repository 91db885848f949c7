"""Tests of mjinspect.introspect.action: action index → the MjData entries it moves (probed) → actuator →
target joint/tendon/site, gear, bounds.

Checked against MuJoCo's own arrays (``actuator_trnid``, ``actuator_gear``, ``jnt_qposadr`` …),
against what MuJoCo does with the control (the generalized force it applies, ``qfrc_actuator``),
and against envs written here whose step moves a mocap body by a scaled, clipped delta.
Gymnasium-Robotics' and Meta-World's envs are in test_family_action.py.
"""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.introspect.action import action_report
from mjinspect.introspect.describe import describe_loaded
from mjinspect.introspect.labels import trn_obj
from mjinspect.introspect.model import model_report
from mjinspect.introspect.physics import find_physics
from mjinspect.introspect.report import ActionBase, ActionEffect, Target
from mjinspect.introspect.targets import Loaded, load
from tests.conftest import use_package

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
    assert row.gear == tuple(model.actuator_gear[i])  # all six numbers
    assert row.ctrlrange == tuple(model.actuator_ctrlrange[i])
    # probed: the env writes action i to ctrl[i], unchanged
    assert row.mapping == "ctrl"
    (effect,) = row.effects
    assert (effect.field, effect.element, effect.scale, effect.offset) == ("ctrl", i, 1.0, 0.0)
    assert effect.base is None and effect.clip is None and row.unexplained == ()
    # the bounds come from the env's action space, which gymnasium takes from ctrlrange
    assert (row.low, row.high) == (env.action_space.low[i], env.action_space.high[i])
    assert (row.low, row.high) == pytest.approx(tuple(model.actuator_ctrlrange[i]), rel=1e-7)


@pytest.mark.parametrize(
    ("i", "actuator", "named", "target", "gear", "force_range", "unit"),
    [
        (0, "elbow_motor", True, "joint elbow", (150, 0, 0, 0, 0, 0), (-150.0, 150.0), "N·m"),
        (1, "pull", True, "tendon coupler", (2, 0, 0, 0, 0, 0), (0.0, 2.0), "-"),
        (2, "thrust", True, "site hand", (0, 0, 1, 0, 0, 0), None, "-"),
        # kp × (ctrl − qpos): state-dependent
        (3, "servo", True, "joint slide", (1, 0, 0, 0, 0, 0), None, "N"),
        (
            4,
            "actuator 4 (on shoulder)",
            False,
            "joint shoulder",
            (30, 0, 0, 0, 0, 0),
            (-30, 30),
            "N·m",
        ),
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
    assert report.identity and report.note is None and report.set_each_step == ()
    assert report.verification.ok and report.verification.max_abs_error == 0


def test_order_differs_from_qpos_order_and_says_how(arm):
    report = arm[1]
    assert report.order_differs
    assert report.order_note == (
        "action order differs from the joints' qpos order: action 0 → elbow (qpos 1), "
        "action 3 → slide (qpos 2), action 4 → shoulder (qpos 0)"
    )


def test_a_site_actuators_gear_is_not_reported_as_zero(arm):
    env, report = arm
    assert tuple(env.model.actuator_gear[2]) == (0, 0, 1, 0, 0, 0)
    assert report.rows[2].gear == (0, 0, 1, 0, 0, 0)


def test_an_env_without_physics_is_reported_unprobed_not_refused():
    env = SimpleNamespace(action_space=Box(-1.0, 1.0, (2,)))
    report = action_report(env, model_report(mujoco.MjModel.from_xml_string(ARM)))
    assert [r.mapping for r in report.rows] == ["unprobed", "unprobed"]
    assert report.note == "the env holds no MjModel and MjData to probe"
    assert [r.actuator for r in report.rows] == [None, None]  # never guessed
    assert not report.identity and not report.order_differs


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
    assert [r.gear[0] for r in report.rows] == list(model.actuator_gear[:, 0]) == [150.0] * 8
    assert report.identity
    assert [r.generalized_force_range for r in report.rows] == [(-150.0, 150.0)] * 8
    assert [(r.low, r.high) for r in report.rows] == [tuple(c) for c in model.actuator_ctrlrange]
    loaded.close()


ORIENTATION = """<mujoco><option timestep="0.01"/><worldbody>
  <body name="b"><joint name="ball" type="ball"/><geom size=".1"/></body></worldbody>
  <actuator><orientation name="ori" joint="ball" kp="1" ctrlrange="-1 1"/>
    <motor name="spin" joint="ball" gear="0 0 1 0 0 0" ctrlrange="-1 1"/></actuator></mujoco>"""


@pytest.mark.skipif(not hasattr(mujoco.mjtTrn, "mjTRN_SO3"), reason="new in mujoco 4")
def test_an_actuator_with_several_controls_covers_several_action_indices(tmp_path_factory):
    env = xml_env(tmp_path_factory, ORIENTATION, "orientation")
    model = env.model
    assert (model.nactuator, model.nu, env.action_space.shape) == (2, 4, (4,))
    report = action_report(env, model_report(model))
    assert [r.actuator for r in report.rows] == ["ori", "ori", "ori", "spin"]
    assert [r.control for r in report.rows] == ["expmap_x", "expmap_y", "expmap_z", None]
    assert [r.mapping for r in report.rows] == ["ctrl"] * 4 and report.identity
    assert [r.target for r in report.rows] == ["ball"] * 4
    assert report.rows[3].gear == (0, 0, 1, 0, 0, 0)
    env.close()


# --------------------------------------------------------------------------- mocap actions

# A hand on a free joint, welded to a mocap body, with two position-servo fingers on slides.
PICKER = """
<mujoco model="picker">
  <option timestep="0.01"/>
  <worldbody>
    <body name="hand" pos="0 0 0.5">
      <freejoint/>
      <geom type="box" size=".05 .05 .02" mass="0.5"/>
      <body name="left" pos="0 .04 -.04">
        <joint name="left_slide" type="slide" axis="0 1 0" range="-.03 .03"/><geom size=".01"/>
      </body>
      <body name="right" pos="0 -.04 -.04">
        <joint name="right_slide" type="slide" axis="0 1 0" range="-.03 .03"/><geom size=".01"/>
      </body>
    </body>
    <body name="target" mocap="true" pos="0 0 .5">
      <geom size=".01" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <equality><weld body1="target" body2="hand"/></equality>
  <actuator>
    <position name="close_left" joint="left_slide" kp="100" ctrlrange="-.03 .03"/>
    <position name="close_right" joint="right_slide" kp="100" ctrlrange="-.03 .03"/>
  </actuator>
</mujoco>
"""
LOW, HIGH = np.array([-0.3, -0.2, 0.2]), np.array([0.3, 0.2, 0.8])


class PickerEnv(MujocoEnv):
    """Actions 0–2 move the mocap ``target`` by 0.02·a, clipped to the box [LOW, HIGH] (as
    Meta-World does), or with ``follow`` from where the welded hand is by 0.05·a (as Fetch does);
    action 3 closes both fingers (``follow``: relative to their position; ``remember``: relative
    to where the env saw them after its last step, as Franka Kitchen does); action 4 does nothing.
    Every step sets the mocap's orientation."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"]}

    def __init__(self, path: str, *, follow=False, remember=False, reject_bounds=False):
        self.metadata = {**self.metadata, "render_fps": 50}
        self.follow, self.remember, self.reject_bounds = follow, remember, reject_bounds
        self.seen = np.zeros(2)
        space = Box(-np.inf, np.inf, (19,), np.float64)  # nq 9 (free 7 + 2 slides) + nv 8 + 2
        super().__init__(path, 2, observation_space=space)
        self.action_space = Box(-1.0, 1.0, (5,), np.float32)

    def step(self, action):
        action = np.asarray(action, dtype=np.float32)
        if self.reject_bounds and np.any(np.abs(action) >= 1):
            raise ValueError("actions must lie strictly inside (-1, 1)")
        d = self.data
        if self.follow:
            hand = d.body("hand")
            d.mocap_pos[0] = hand.xpos + 0.05 * action[:3]
            d.mocap_quat[0] = hand.xquat
            fingers = d.qpos[[self.model.jnt_qposadr[j] for j in (1, 2)]]
            ctrl = fingers + 0.01 * action[3]
        elif self.remember:
            d.mocap_pos[0] = np.clip(d.mocap_pos[0] + 0.02 * action[:3], LOW, HIGH)
            d.mocap_quat[0] = (1.0, 0.0, 0.0, 0.0)
            ctrl = self.seen + 0.01 * action[3]
        else:
            d.mocap_pos[0] = np.clip(d.mocap_pos[0] + 0.02 * action[:3], LOW, HIGH)
            d.mocap_quat[0] = (1.0, 0.0, 0.0, 0.0)
            ctrl = np.array([0.01 + 0.02 * action[3], -(0.01 + 0.02 * action[3])])
        self.do_simulation(ctrl, self.frame_skip)
        self.seen = self._fingers() + 0.001  # an env's own, slightly wrong, record of the state
        return self._get_obs(), 0.0, False, False, {}

    def _fingers(self):
        return self.data.qpos[[self.model.jnt_qposadr[j] for j in (1, 2)]].copy()

    def _get_obs(self):
        return np.concatenate([self.data.qpos, self.data.qvel, self.data.mocap_pos[0, :2]])

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        self.seen = self._fingers()
        return self._get_obs()


def picker(tmp_path_factory, **kwargs) -> PickerEnv:
    path = tmp_path_factory.mktemp("picker") / "picker.xml"
    path.write_text(PICKER)
    env = PickerEnv(str(path), **kwargs)
    env.reset(seed=0)
    return env


@pytest.fixture(scope="module")
def clipped(tmp_path_factory):
    env = picker(tmp_path_factory)
    yield env, action_report(env, model_report(env.model), seed=0)
    env.close()


def _mocap(c: int, scale: float, base: ActionBase, clip=None) -> ActionEffect:
    return ActionEffect(
        field="mocap_pos",
        element=c,
        entity="target",
        entity_type="body",
        component="xyz"[c],
        unit="m",
        scale=scale,
        offset=0.0,
        base=base,
        clip=clip,
    )


def _finger(i: int, scale: float, offset: float, base: ActionBase | None = None) -> ActionEffect:
    return ActionEffect(
        field="ctrl",
        element=i,
        entity=("close_left", "close_right")[i],
        entity_type="actuator",
        component=None,
        unit="m",  # a position servo's control is its slide's target position
        scale=scale,
        offset=offset,
        base=base,
        target_type="joint",
        target=("left_slide", "right_slide")[i],
        gear=(1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    )


@pytest.mark.parametrize("c", range(3))
def test_a_clipped_mocap_delta_is_a_delta_on_the_mocap_itself_with_its_bounds(clipped, c):
    row = clipped[1].rows[c]
    itself = ActionBase("mocap_pos", c, "target", "body", "xyz"[c])
    assert row.effects == (_mocap(c, 0.02, itself, clip=(LOW[c], HIGH[c])),)
    assert row.mapping == "delta" and row.unexplained == ()
    assert (row.low, row.high) == (-1.0, 1.0)
    assert row.actuator is None and row.gear is None and row.target is None  # no actuator


def test_one_index_driving_two_fingers_is_affine_on_both(clipped):
    row = clipped[1].rows[3]
    left, right = row.effects
    assert (left.field, left.element, left.scale, left.offset) == ("ctrl", 0, 0.02, 0.01)
    assert (right.field, right.element, right.scale, right.offset) == ("ctrl", 1, -0.02, -0.01)
    assert row.effects == (_finger(0, 0.02, 0.01), _finger(1, -0.02, -0.01))
    assert row.mapping == "affine"
    assert row.actuator is None  # two actuators: named in the effects, not guessed as one


def test_an_unused_index_moves_nothing(clipped):
    row = clipped[1].rows[4]
    assert (row.mapping, row.effects, row.unexplained) == ("none", (), ())


def test_what_every_step_sets_whatever_the_action(clipped):
    report = clipped[1]
    quat = [
        (e.field, e.element, e.component, e.scale, e.offset, e.base) for e in report.set_each_step
    ]
    assert quat == [
        ("mocap_quat", k, ("qw", "qx", "qy", "qz")[k], 0.0, (1.0, 0.0, 0.0, 0.0)[k], None)
        for k in range(4)
    ]
    assert not report.identity and not report.order_differs
    assert report.verification.ok and report.verification.max_abs_error < 1e-8
    assert report.note is None


def test_probing_leaves_the_env_at_its_seeded_reset(clipped):
    env, _ = clipped
    after = env._get_obs()
    np.testing.assert_array_equal(after, env.reset(seed=0)[0])
    env.step(env.action_space.sample())  # and it steps on


@pytest.fixture(scope="module")
def following(tmp_path_factory):
    env = picker(tmp_path_factory, follow=True)
    yield env, action_report(env, model_report(env.model), seed=0)
    env.close()


@pytest.mark.parametrize("c", range(3))
def test_a_mocap_delta_from_the_welded_body_names_that_body(following, c):
    env, report = following
    hand = env.model.body("hand").id
    base = ActionBase("xpos", 3 * hand + c, "hand", "body", "xyz"[c])
    assert report.rows[c].effects == (_mocap(c, 0.05, base),)
    assert report.rows[c].mapping == "delta"


def test_finger_controls_relative_to_their_joints_name_the_joint(following):
    env, report = following
    model = env.model
    bases = [
        ActionBase("qpos", int(model.jnt_qposadr[model.joint(name).id]), name, "joint", "position")
        for name in ("left_slide", "right_slide")
    ]
    row = report.rows[3]
    assert row.effects == (_finger(0, 0.01, 0.0, bases[0]), _finger(1, 0.01, 0.0, bases[1]))
    assert row.mapping == "delta"
    quat = [(e.field, e.base.field, e.base.entity, e.offset) for e in report.set_each_step]
    assert quat == [("mocap_quat", "xquat", "hand", 0.0)] * 4
    assert report.verification.ok


def test_an_offset_the_env_keeps_itself_is_said_to_vary_with_its_state(tmp_path_factory):
    env = picker(tmp_path_factory, remember=True)
    row = action_report(env, model_report(env.model), seed=0).rows[3]
    # from the reset state the fingers' controls look affine; after one real step they start
    # from the env's own record, which no MjData value is
    assert row.mapping == "state"
    assert [(e.element, e.scale, e.offset, e.base, e.offset_varies) for e in row.effects] == [
        (0, 0.01, 0.0, None, True),
        (1, 0.01, 0.0, None, True),
    ]
    env.close()


def test_an_env_that_raises_under_probing_keeps_its_observation_layout(tmp_path_factory):
    env = picker(tmp_path_factory, reject_bounds=True)
    loaded = Loaded(Target("env", "picker"), env.model, env.data, env, find_physics(env))
    report = describe_loaded(loaded, steps=50, sections=("observation", "action"))
    assert report.observation is not None and report.observation.verification.ok
    action = report.action
    assert action.note == (
        "could not probe the actions: the env raised ValueError: actions must lie strictly "
        "inside (-1, 1)"
    )
    assert [r.mapping for r in action.rows] == ["unprobed"] * 5
    assert all(r.effects == () and r.actuator is None for r in action.rows)
    np.testing.assert_array_equal(env._get_obs(), env.reset(seed=0)[0])  # reset all the same
    env.close()


def test_the_layout_is_the_same_for_the_same_seed(tmp_path_factory, clipped):
    env = picker(tmp_path_factory)
    assert action_report(env, model_report(env.model), seed=0) == clipped[1]
    env.close()


# --------------------------------------------------------------------------- Adroit


def test_adroit_writes_act_mean_plus_a_times_act_rng():
    use_package("gymnasium_robotics")
    import gymnasium as gym

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("AdroitHandDoor-v1")
    hand = env.unwrapped
    report = action_report(env, model_report(hand.model), seed=0)
    assert report.verification.ok and report.note is None
    for i, row in enumerate(report.rows):
        (effect,) = row.effects
        assert (effect.field, effect.element, effect.base, effect.clip) == ("ctrl", i, None, None)
        assert effect.scale == pytest.approx(hand.act_rng[i], rel=1e-12)
        assert effect.offset == hand.act_mean[i]
        expected = "ctrl" if (hand.act_mean[i], hand.act_rng[i]) == (0, 1) else "affine"
        assert row.mapping == expected
        assert row.actuator == hand.model.actuator(i).name
    assert sum(r.mapping == "affine" for r in report.rows) == 27
    env.close()


def test_a_probed_layout_is_json_the_shipped_schema_validates(clipped):
    import json

    import jsonschema

    from mjinspect.introspect.report import EnvReport
    from mjinspect.introspect.versions import versions
    from mjinspect.render.jsonout import describe_json
    from mjinspect.schema import shipped_schema

    env, action = clipped
    report = EnvReport(Target("env", "picker"), versions(), model_report(env.model), action=action)
    data = json.loads(describe_json(report))
    jsonschema.validate(data, shipped_schema())
    row = data["action"]["rows"][0]
    assert row["effects"][0]["base"] == {
        "field": "mocap_pos",
        "element": 0,
        "entity": "target",
        "entity_type": "body",
        "component": "x",
    }
    assert row["effects"][0]["clip"] == [-0.3, 0.3] and row["gear"] is None
    data["action"]["rows"][0]["effects"][0]["scale"] = "fast"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, shipped_schema())


def test_a_discrete_action_space_is_said_not_to_be_a_box():
    from gymnasium.spaces import Discrete

    env = SimpleNamespace(action_space=Discrete(3))
    report = action_report(env, model_report(mujoco.MjModel.from_xml_string(ARM)))
    assert report.note == "the action space is a Discrete, not a Box"
    assert [r.mapping for r in report.rows] == ["unprobed"] * 3


def test_a_step_that_never_reaches_mujoco_is_said_so(tmp_path_factory):
    class Frozen(PickerEnv):
        def step(self, action):
            return self._get_obs(), 0.0, False, False, {}

    path = tmp_path_factory.mktemp("frozen") / "picker.xml"
    path.write_text(PICKER)
    env = Frozen(str(path))
    report = action_report(env, model_report(env.model))
    assert report.note == (
        "could not probe the actions: env.step returned without calling mj_step on its MjData"
    )
    assert {r.mapping for r in report.rows} == {"unprobed"}
    env.close()


def test_unbounded_actions_are_probed_on_minus_one_to_one(tmp_path_factory):
    env = xml_env(tmp_path_factory, ARM, "unbounded")
    env.action_space = Box(-np.inf, np.inf, (5,), np.float64)
    report = action_report(env, model_report(env.model))
    assert report.identity and [r.mapping for r in report.rows] == ["ctrl"] * 5
    assert {(r.low, r.high) for r in report.rows} == {(-np.inf, np.inf)}
    env.close()
