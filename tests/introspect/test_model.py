"""Tests of mjinspect.introspect.model on tiny MJCF strings: every element kind the model layer reports.

Labels of unnamed elements are tested in test_naming.py, loading files in test_targets.py."""

from __future__ import annotations

import math

import mujoco
import pytest

from mjinspect.introspect.model import model_report
from mjinspect.introspect.targets import load


@pytest.fixture
def sink(sink_path):
    return model_report(load(str(sink_path)).model)


def test_joint_kinds_addresses_and_units(sink):
    by = {j.label: j for j in sink.joints}
    assert [j.type for j in sink.joints] == ["free", "ball", "slide", "hinge"]
    root, shoulder, slide, elbow = (
        by["root"],
        by["joint 1 (in body 2)"],
        by["slide_x"],
        by["elbow"],
    )
    assert (root.qpos_adr, root.qpos_width, root.dof_adr, root.dof_width) == (0, 7, 0, 6)
    assert (shoulder.qpos_adr, shoulder.qpos_width, shoulder.dof_adr, shoulder.dof_width) == (
        7,
        4,
        6,
        3,
    )
    assert (slide.qpos_adr, slide.dof_adr) == (11, 9)
    assert (elbow.qpos_adr, elbow.dof_adr) == (12, 10)
    assert not shoulder.named and root.named
    assert slide.range == (-0.1, 0.1) and slide.range_deg is None and slide.unit == "m"
    # MJCF ranges are in degrees by default; the compiled model holds radians.
    assert elbow.range == pytest.approx((-math.pi / 2, math.pi / 2))
    assert elbow.range_deg == pytest.approx((-90, 90))
    assert elbow.damping == (0.5,) and elbow.armature == (0.01,)  # from the default class
    assert root.damping == (0.0,) * 6
    assert not root.limited and root.range is None


def test_body_tree(sink):
    assert [b.parent for b in sink.bodies] == [-1, 0, 1, 2, 3]
    assert [b.depth for b in sink.bodies] == [0, 1, 2, 3, 4]
    assert sink.bodies[1].children == (2,)
    assert sink.bodies[1].mass == pytest.approx(2.0)
    assert [g.type for g in sink.bodies[0].geoms] == ["plane"]
    assert sink.bodies[3].geoms[0].rgba == pytest.approx((0.1, 0.2, 0.3, 1))
    assert [s.label for s in sink.bodies[4].sites] == ["tip_site"]


def test_actuators_on_joint_tendon_site(sink):
    a = sink.actuators
    assert [x.target_type for x in a] == ["joint", "joint", "tendon", "site", "joint"]
    assert a[0].target == "elbow" and a[0].target_qpos_adr == 12 and a[0].target_dof_adr == 10
    assert a[0].generalized_force_range == (-25.0, 25.0) and a[0].force_unit == "N·m"
    # clipped by forcerange before the gear: gear 10 × clip([-2, 2], [-5, 5])
    assert a[1].target == "slide_x"
    assert a[1].generalized_force_range == (-20.0, 20.0) and a[1].force_unit == "N"
    assert a[2].target == "rope" and a[2].generalized_force_range == (0.0, 3.0)
    assert a[3].target == "tip_site" and a[3].generalized_force_range is None
    assert a[3].gear == (0, 0, 1, 0, 0, 0)
    # a position servo has a bias term: its force depends on the state
    assert a[4].biastype == "affine" and a[4].generalized_force_range is None
    assert sink.action_order_differs  # ctrl 0 drives elbow (qpos 12), ctrl 1 slide_x (11)


def test_action_order_warning_only_when_out_of_qpos_order():
    xml = """<mujoco><worldbody><body><joint name="a"/><geom size=".1"/>
      <body><joint name="b"/><geom size=".1"/></body></body></worldbody>
      <actuator><motor joint="b"/><motor joint="a"/></actuator></mujoco>"""
    m = model_report(mujoco.MjModel.from_xml_string(xml))
    assert m.action_order_differs
    assert "ctrl 0 → b (qpos 1)" in m.action_order_note  # by control: the model has no actions
    xml_ok = xml.replace(
        '<motor joint="b"/><motor joint="a"/>', '<motor joint="a"/><motor joint="b"/>'
    )
    assert not model_report(mujoco.MjModel.from_xml_string(xml_ok)).action_order_differs


# mujoco 4: an orientation servo takes 4 controls (a quaternion) and has 3 force outputs, so the
# per-control (ctrlrange) and per-output (gear) arrays have more rows than there are actuators.
SEVERAL_CONTROLS = """<mujoco><worldbody><body><joint name="slide" type="slide"/><geom size=".1"/>
  <body><joint name="ball" type="ball"/><geom size=".1" pos=".2 0 0"/></body></body></worldbody>
  <actuator><motor name="before" joint="slide" gear="2" ctrlrange="-1 1"/>
    <orientation name="orient" joint="ball" kp="1" input="quat" ctrlrange="-1 1"/>
    <motor name="after" joint="slide" gear="3" ctrlrange="-2 2"/></actuator></mujoco>"""


@pytest.mark.skipif(not hasattr(mujoco.mjtTrn, "mjTRN_SO3"), reason="new in mujoco 4")
def test_an_actuator_with_several_controls_reads_its_own_rows():
    model = mujoco.MjModel.from_xml_string(SEVERAL_CONTROLS)
    assert (model.nactuator, model.nu, model.nout) == (3, 6, 5)
    before, orient, after = model_report(model).actuators
    assert [(a.ctrl_adr, a.ctrl_num) for a in (before, orient, after)] == [(0, 1), (1, 4), (5, 1)]
    assert orient.ctrl_inputs == ("qw", "qx", "qy", "qz") and after.ctrl_inputs == ()
    assert (orient.trntype, orient.target_type, orient.target) == ("so3", "joint", "ball")
    assert orient.force_unit == "N·m"
    # "after" is actuator 2 but control 5 and force output 4
    assert after.index == 2 and after.gear == (3, 0, 0, 0, 0, 0) and after.ctrlrange == (-2, 2)
    assert after.generalized_force_range == (-6.0, 6.0)
    assert tuple(model.actuator_gear[4]) == after.gear


def test_tendons_sensors_equality_contacts_options(sink):
    fixed, rope = sink.tendons
    assert fixed.kind == "fixed" and [(e.type, e.target, e.coef) for e in fixed.path] == [
        ("joint", "slide_x", 1.0),
        ("joint", "elbow", -0.5),
    ]
    assert rope.kind == "spatial" and rope.range == (0.0, 3.0)
    assert [e.type for e in rope.path] == ["site", "site", "pulley", "site", "site"]
    assert rope.path[2].coef == 2.0
    s = sink.sensors
    assert [(x.type, x.dim, x.adr) for x in s] == [
        ("jointpos", 1, 0),
        ("framequat", 4, 1),
        ("accelerometer", 3, 5),
        ("tendonpos", 1, 8),
    ]
    assert s[1].label == "sensor 1" and not s[1].named and s[1].object == "base"
    assert s[3].object == "coupler"
    assert [(e.type, e.obj1) for e in sink.equalities] == [("connect", "tip")]
    assert [(c.kind, c.first, c.second) for c in sink.contacts] == [("exclude", "base", "slider")]
    o = sink.options
    assert o.timestep == 0.005 and o.integrator == "implicitfast" and o.frame_skip is None
    assert o.gravity == (0, 0, -9.81)


@pytest.mark.parametrize("env_id", ["Ant-v4", "HalfCheetah-v5", "Humanoid-v5"])
def test_env_models_read_from_the_live_env(env_id):
    loaded = load(env_id)
    m = model_report(loaded.model, frame_skip=loaded.frame_skip, max_episode_steps=1000)
    u = loaded.env.unwrapped
    assert m.options.dt == pytest.approx(u.dt)
    assert len(m.actuators) == u.action_space.shape[0]
    assert [a.gear[0] for a in m.actuators] == list(u.model.actuator_gear[:, 0])
    assert sum(j.qpos_width for j in m.joints) == u.model.nq
    loaded.close()
