"""``mjinspect.introspect.observation.fields``: the MjData field catalogue and what one element of a field is
(entity, component, unit) in a live model, and the MuJoCo conventions those names rest on
(free-joint order, spatial vectors rotation first, cinert layout), checked directly."""

from __future__ import annotations

import mujoco
import numpy as np
from conftest import KITCHEN_SINK

from mjinspect.introspect.observation.fields import (
    FIELD_SIZES,
    VECTOR_FIELDS,
    Field,
    Semantics,
    catalogue,
    flat,
)

# --------------------------------------------------------------------------- the catalogue


def _compiled(xml: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


def test_catalogue_lists_the_float_arrays_per_entity_in_mujocos_order():
    model, data = _compiled(KITCHEN_SINK)
    fields = {f.name: f for f in catalogue(model, data)}
    assert fields["qpos"] == Field("qpos", "nq", 1, model.nq)
    assert fields["qvel"] == Field("qvel", "nv", 1, model.nv)
    assert fields["cfrc_ext"] == Field("cfrc_ext", "nbody", 6, model.nbody)
    assert fields["cinert"] == Field("cinert", "nbody", 10, model.nbody)
    assert fields["site_xpos"] == Field("site_xpos", "nsite", 3, model.nsite)
    assert fields["ten_length"] == Field("ten_length", "ntendon", 1, model.ntendon)
    assert fields["sensordata"] == Field("sensordata", "nsensordata", 1, model.nsensordata)
    assert list(fields) == [name for name in FIELD_SIZES if name in fields]
    for f in fields.values():
        array = getattr(data, f.name)
        assert array.dtype == np.float64 and array.size == f.count * f.width, f
    # no entities of the kind (na = 0, no mocap body, camera or light), or integer arrays
    assert not {"act", "mocap_pos", "cam_xpos", "light_xpos", "ten_wrapadr"} & set(fields)
    assert "ten_wrapadr" in FIELD_SIZES


def test_vector_fields_have_one_component_and_unit_per_number():
    for name, (components, units) in VECTOR_FIELDS.items():
        assert len(components) == len(units) == len(set(components)), name
        if name in FIELD_SIZES:
            assert FIELD_SIZES[name][1] == len(components), name
    assert VECTOR_FIELDS["cfrc_ext"][0][:4] == ("torque_x", "torque_y", "torque_z", "force_x")
    assert VECTOR_FIELDS["xfrc_applied"][0][:4] == ("force_x", "force_y", "force_z", "torque_x")


def test_flat_is_a_writable_view():
    model, data = _compiled(KITCHEN_SINK)
    flat(data, "xpos")[3 * 2 + 1] = 7.5
    assert data.xpos[2, 1] == 7.5


# --------------------------------------------------------------------------- meanings


def _meanings(model, data, name: str) -> list[tuple]:
    field = {f.name: f for f in catalogue(model, data)}[name]
    semantics = Semantics(model)
    return [tuple(vars(semantics.of(field, e)).values()) for e in range(field.count * field.width)]


def test_joint_fields_by_joint_type():
    model, data = _compiled(KITCHEN_SINK)
    ball = "joint 1 (in body 2)"  # unnamed: a label, never an invented name
    assert _meanings(model, data, "qpos") == [
        *[("root", "joint", c, "m") for c in "xyz"],
        *[("root", "joint", c, "unitless") for c in ("qw", "qx", "qy", "qz")],
        *[(ball, "joint", c, "unitless") for c in ("qw", "qx", "qy", "qz")],
        ("slide_x", "joint", "position", "m"),
        ("elbow", "joint", "angle", "rad"),
    ]
    assert _meanings(model, data, "qvel") == [
        *[("root", "joint", f"lin_{c}", "m/s") for c in "xyz"],
        *[("root", "joint", f"ang_{c}", "rad/s") for c in "xyz"],
        *[(ball, "joint", f"ang_{c}", "rad/s") for c in "xyz"],
        ("slide_x", "joint", "velocity", "m/s"),
        ("elbow", "joint", "angular velocity", "rad/s"),
    ]
    assert _meanings(model, data, "qfrc_actuator") == [
        *[("root", "joint", f"force_{c}", "N") for c in "xyz"],
        *[("root", "joint", f"torque_{c}", "N·m") for c in "xyz"],
        *[(ball, "joint", f"torque_{c}", "N·m") for c in "xyz"],
        ("slide_x", "joint", "force", "N"),
        ("elbow", "joint", "torque", "N·m"),
    ]
    assert _meanings(model, data, "qacc")[-2:] == [
        ("slide_x", "joint", "acceleration", "m/s²"),
        ("elbow", "joint", "angular acceleration", "rad/s²"),
    ]


def test_tendon_actuator_and_sensor_units_follow_what_they_act_on():
    model, data = _compiled(KITCHEN_SINK)
    # coupler couples a slide and a hinge: no one unit; rope is spatial: metres
    assert _meanings(model, data, "ten_length") == [
        ("coupler", "tendon", "length", "-"),
        ("rope", "tendon", "length", "m"),
    ]
    assert _meanings(model, data, "ten_velocity")[1] == ("rope", "tendon", "velocity", "m/s")
    # on the elbow hinge, on slide_x, on the rope tendon, on a site, a servo on the elbow
    assert [m[3] for m in _meanings(model, data, "actuator_force")] == ["N·m", "N", "N", "-", "N·m"]
    assert [m[3] for m in _meanings(model, data, "actuator_length")] == [
        "rad",
        "m",
        "m",
        "-",
        "rad",
    ]
    assert _meanings(model, data, "actuator_velocity")[1] == (
        "actuator 1 (on slide_x)", "actuator", "velocity", "m/s",
    )  # fmt: skip
    assert {m[2:] for m in _meanings(model, data, "ctrl")} == {("ctrl", "-")}
    assert _meanings(model, data, "sensordata") == [
        ("elbow_pos", "sensor", "jointpos", "rad"),
        *[("sensor 1", "sensor", c, "unitless") for c in ("qw", "qx", "qy", "qz")],
        *[("acc", "sensor", c, "m/s²") for c in "xyz"],
        ("sensor 3", "sensor", "tendonpos", "-"),
    ]


def test_body_site_geom_and_joint_vectors():
    model, data = _compiled(KITCHEN_SINK)
    ext = _meanings(model, data, "cfrc_ext")
    assert ext[6:12] == [
        *[("base", "body", f"torque_{c}", "N·m") for c in "xyz"],
        *[("base", "body", f"force_{c}", "N") for c in "xyz"],
    ]
    assert ext[12][0] == "body 2 (child of base)"
    applied = _meanings(model, data, "xfrc_applied")
    assert [m[2:] for m in applied[:6]] == [
        *[(f"force_{c}", "N") for c in "xyz"],
        *[(f"torque_{c}", "N·m") for c in "xyz"],
    ]
    assert _meanings(model, data, "site_xpos")[6:] == [("tip_site", "site", c, "m") for c in "xyz"]
    assert _meanings(model, data, "geom_xpos")[12] == ("tip_geom", "geom", "x", "m")
    elbow = 3  # root, the ball joint, slide_x, elbow
    assert _meanings(model, data, "xanchor")[3 * elbow + 2] == ("elbow", "joint", "z", "m")
    assert _meanings(model, data, "xaxis")[3 * elbow] == ("elbow", "joint", "x", "unitless")
    assert [m[2:] for m in _meanings(model, data, "cinert")[10:20]] == [
        *[(c, "kg·m²") for c in ("I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz")],
        *[(c, "kg·m") for c in ("mcom_x", "mcom_y", "mcom_z")],
        ("mass", "kg"),
    ]


MOCAP = """
<mujoco>
  <worldbody>
    <light name="lamp" pos="0 0 3"/>
    <camera name="eye" pos="0 -2 1"/>
    <body name="free"><freejoint/><geom size="0.1"/></body>
    <body name="target" mocap="true" pos="1 0 0"><geom size="0.1" contype="0" conaffinity="0"/></body>
  </worldbody>
</mujoco>
"""


def test_mocap_camera_and_light_fields_name_their_entity():
    model, data = _compiled(MOCAP)
    assert _meanings(model, data, "mocap_pos") == [("target", "body", c, "m") for c in "xyz"]
    assert _meanings(model, data, "mocap_quat")[0] == ("target", "body", "qw", "unitless")
    assert _meanings(model, data, "cam_xpos")[0] == ("eye", "camera", "x", "m")
    assert _meanings(model, data, "light_xdir")[2] == ("lamp", "light", "z", "unitless")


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


def test_free_joint_qvel_is_linear_world_then_angular_body():
    model, data = _compiled(FREE_BODY)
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


def test_cvel_is_rotation_first_and_cfrc_ext_torque_first():
    model, data = _compiled(FREE_BODY)
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "b")
    data.qvel[6] = 0.7  # slide along y: pure translation of b relative to a
    data.xfrc_applied[b] = [0, 0, 5.0, 0, 0, 0]  # xfrc_applied is force first
    mujoco.mj_forward(model, data)
    mujoco.mj_rnePostConstraint(model, data)
    np.testing.assert_allclose(data.cvel[b, :3], 0, atol=1e-15)
    np.testing.assert_allclose(data.cvel[b, 3:], [0, 0.7, 0], atol=1e-15)
    np.testing.assert_allclose(data.cfrc_ext[b, 3:], [0, 0, 5.0], atol=1e-12)


def test_cinert_layout():
    model, data = _compiled(FREE_BODY)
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
