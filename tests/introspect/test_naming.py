"""Tests of mjinspect.introspect.labels: labels of named and unnamed elements, and ``trn_obj``.

An element's own name is its label; an unnamed one is labelled by kind, id and where it sits, and
``named`` says which is which (checked against ``mujoco.mj_id2name``).
"""

from __future__ import annotations

import mujoco
import pytest
from conftest import KITCHEN_SINK

from mjinspect.introspect.labels import Labels, trn_obj
from mjinspect.introspect.model import actuator_count, model_report
from mjinspect.introspect.targets import load

_OBJ = mujoco.mjtObj
_TRN = mujoco.mjtTrn

# Almost nothing named: a camera, a light, a site and a geom in the world, a tree of bodies.
UNNAMED = """
<mujoco>
  <asset><material name="red" rgba="1 0 0 1"/></asset>
  <worldbody>
    <camera pos="0 0 5"/><light pos="0 0 3"/><site pos="0 0 1"/><geom type="plane" size="1 1 1"/>
    <body pos="0 0 1">
      <joint/><geom size=".1"/>
      <body name="named_child">
        <joint name="knee"/><geom size=".1" material="red"/>
        <body><geom size=".05"/><site/><camera/><light/>
          <body><joint type="slide"/><geom size=".05"/></body>
        </body>
      </body>
      <body pos="0 .3 0"><geom size=".05"/></body>
    </body>
  </worldbody>
  <tendon><fixed><joint joint="knee" coef="1"/></fixed></tendon>
  <equality><joint joint1="knee"/></equality>
  <actuator><motor joint="knee"/><motor joint="knee" name="named_motor"/><position joint="knee"/></actuator>
  <sensor><jointpos joint="knee"/></sensor>
  <keyframe><key name="home"/><key time="1"/></keyframe>
</mujoco>
"""

KINDS = ("body", "joint", "geom", "site", "camera", "light") + (
    "tendon",
    "actuator",
    "sensor",
    "equality",
    "mesh",
    "material",
)
_COUNTS = {"joint": "njnt", "camera": "ncam", "equality": "neq", "material": "nmat"}


def obj_and_count(model: mujoco.MjModel, kind: str) -> tuple[mujoco.mjtObj, int]:
    """The MuJoCo object type of a kind of element and how many the model has."""
    if kind == "actuator":  # mujoco 3 has no nactuator: nu counts actuators there
        return _OBJ.mjOBJ_ACTUATOR, actuator_count(model)
    return getattr(_OBJ, f"mjOBJ_{kind.upper()}"), getattr(model, _COUNTS.get(kind, f"n{kind}"))


@pytest.fixture(scope="module")
def unnamed():
    return mujoco.MjModel.from_xml_string(UNNAMED)


@pytest.mark.parametrize(
    ("kind", "expected"),
    [
        (
            "body",
            [
                "world",
                "body 1 (child of world)",
                "named_child",
                "body 3 (child of named_child)",
                "body 4 (child of body 3)",
                "body 5 (child of body 1)",
            ],
        ),
        ("joint", ["joint 0 (in body 1)", "knee", "joint 2 (in body 4)"]),
        (
            "geom",
            [
                "geom 0 (in world)",
                "geom 1 (in body 1)",
                "geom 2 (in named_child)",
                "geom 3 (in body 3)",
                "geom 4 (in body 4)",
                "geom 5 (in body 5)",
            ],
        ),
        ("site", ["site 0 (in world)", "site 1 (in body 3)"]),
        ("camera", ["camera 0 (in world)", "camera 1 (in body 3)"]),
        ("light", ["light 0 (in world)", "light 1 (in body 3)"]),
        ("tendon", ["tendon 0"]),
        ("actuator", ["actuator 0 (on knee)", "named_motor", "actuator 2 (on knee)"]),
        ("sensor", ["sensor 0"]),
        ("equality", ["equality 0"]),
        ("material", ["red"]),
    ],
)
def test_labels_of_unnamed_elements_say_what_and_where(unnamed, kind, expected):
    obj, count = obj_and_count(unnamed, kind)
    labels = [getattr(Labels(unnamed), kind)(i) for i in range(count)]
    assert [label for label, _ in labels] == expected
    # named exactly when MuJoCo has a name, and then the label is that name
    for i, (label, named) in enumerate(labels):
        name = mujoco.mj_id2name(unnamed, obj, i)
        assert named == bool(name) and (not named or label == name)


def sink_model():
    return mujoco.MjModel.from_xml_string(KITCHEN_SINK)


def ant_model():
    loaded = load("Ant-v4")
    loaded.close()
    return loaded.model


@pytest.mark.parametrize("make", [sink_model, ant_model])
def test_every_label_is_the_name_when_there_is_one(make):
    model = make()
    labels = Labels(model)
    for kind in KINDS:
        obj, count = obj_and_count(model, kind)
        seen = [getattr(labels, kind)(i) for i in range(count)]
        for i, (label, named) in enumerate(seen):
            name = mujoco.mj_id2name(model, obj, i)
            assert named == bool(name), (kind, i)
            assert label == name if named else label.startswith(f"{kind} {i}"), (kind, i)
        assert len({label for label, _ in seen}) == len(seen), kind  # labels tell them apart


def test_kitchen_sink_labels_in_the_model_report(sink_path):
    m = model_report(load(str(sink_path)).model)
    assert [b.label for b in m.bodies] == [
        "world",
        "base",
        "body 2 (child of base)",
        "slider",
        "tip",
    ]
    assert [b.named for b in m.bodies] == [True, True, False, True, True]
    assert [j.label for j in m.joints] == ["root", "joint 1 (in body 2)", "slide_x", "elbow"]
    assert not m.actuators[1].named and m.actuators[1].label == "actuator 1 (on slide_x)"
    assert m.sensors[1].label == "sensor 1" and not m.sensors[1].named


def test_ants_lower_legs_are_unnamed_children_of_their_aux_bodies():
    model = ant_model()
    labels = Labels(model)
    unnamed = [labels.body(i)[0] for i in range(model.nbody) if not labels.body(i)[1]]
    assert unnamed == [
        "body 4 (child of aux_1)",
        "body 7 (child of aux_2)",
        "body 10 (child of aux_3)",
        "body 13 (child of aux_4)",
    ]
    for i in (4, 7, 10, 13):
        parent = mujoco.mj_id2name(model, _OBJ.mjOBJ_BODY, int(model.body_parentid[i]))
        assert labels.body(i)[0] == f"body {i} (child of {parent})"


def test_labels_stay_short_in_a_deep_unnamed_chain():
    depth = 30
    chain = '<body pos="0 0 .1"><joint/><geom size=".01"/>' * depth + "</body>" * depth
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{chain}</worldbody></mujoco>")
    labels = Labels(model)
    assert labels.body(depth)[0] == f"body {depth} (child of body {depth - 1})"
    assert labels.joint(depth - 1)[0] == f"joint {depth - 1} (in body {depth})"
    assert max(len(labels.body(i)[0]) for i in range(model.nbody)) < 30


@pytest.mark.parametrize(
    ("obj", "i", "expected"),
    [
        (None, 0, ("-", False)),
        (_OBJ.mjOBJ_BODY, -1, ("-", False)),
        (_OBJ.mjOBJ_XBODY, 3, ("body 3 (child of named_child)", False)),
        (_OBJ.mjOBJ_JOINT, 1, ("knee", True)),
        (_OBJ.mjOBJ_KEY, 0, ("home", True)),  # a kind without its own method: the generic label
        (_OBJ.mjOBJ_KEY, 1, ("key 1", False)),
    ],
)
def test_object_labels_any_type_by_mujoco_object(unnamed, obj, i, expected):
    assert Labels(unnamed).object(obj, i) == expected


# One actuator of each transmission; trn_obj names the object type actuator_trnid[i, 0] is in.
TRANSMISSIONS = """<mujoco><worldbody>
  <body name="arm"><joint name="hinge"/><geom size=".1"/><site name="crank" pos="0 0 .1"/>
    <body name="ball_body" pos="0 0 1"><joint name="ball" type="ball"/><geom size=".1"/><site name="slider"/></body>
  </body></worldbody>
  <tendon><fixed name="tend"><joint joint="hinge" coef="1"/></fixed></tendon>
  <actuator>
    <motor joint="hinge"/>
    <general jointinparent="ball"/>
    <general cranksite="crank" slidersite="slider" cranklength="0.5"/>
    <motor tendon="tend"/>
    <general site="slider" refsite="crank"/>
    <adhesion body="arm" ctrlrange="0 1"/>
  </actuator></mujoco>"""


@pytest.mark.parametrize(
    ("index", "trntype", "obj", "target"),
    [
        (0, _TRN.mjTRN_JOINT, _OBJ.mjOBJ_JOINT, "hinge"),
        (1, _TRN.mjTRN_JOINTINPARENT, _OBJ.mjOBJ_JOINT, "ball"),
        (2, _TRN.mjTRN_SLIDERCRANK, _OBJ.mjOBJ_SITE, "crank"),
        (3, _TRN.mjTRN_TENDON, _OBJ.mjOBJ_TENDON, "tend"),
        (4, _TRN.mjTRN_SITE, _OBJ.mjOBJ_SITE, "slider"),
        (5, _TRN.mjTRN_BODY, _OBJ.mjOBJ_BODY, "arm"),
    ],
)
def test_trn_obj_names_the_object_each_transmission_drives(index, trntype, obj, target):
    model = mujoco.MjModel.from_xml_string(TRANSMISSIONS)
    assert int(model.actuator_trntype[index]) == int(trntype)
    assert trn_obj(int(trntype)) == obj
    assert mujoco.mj_id2name(model, obj, int(model.actuator_trnid[index, 0])) == target
    assert Labels(model).actuator(index) == (f"actuator {index} (on {target})", False)


def test_trn_obj_of_an_undefined_transmission_is_none():
    assert trn_obj(int(_TRN.mjTRN_UNDEFINED)) is None


needs_so3 = pytest.mark.skipif(
    not hasattr(_TRN, "mjTRN_SO3"), reason="orientation actuators are new in mujoco 4"
)


@needs_so3
def test_an_orientation_actuator_is_labelled_by_its_joint():
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint name="ball" type="ball"/><geom size=".1"/></body>'
        '</worldbody><actuator><orientation joint="ball" kp="1"/></actuator></mujoco>'
    )
    assert int(model.actuator_trntype[0]) == int(_TRN.mjTRN_SO3)
    assert trn_obj(int(_TRN.mjTRN_SO3)) == _OBJ.mjOBJ_JOINT
    assert Labels(model).actuator(0) == ("actuator 0 (on ball)", False)


@needs_so3
def test_an_orientation_actuator_on_a_site_is_labelled_by_its_site():
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><site name="base"/><body><joint type="ball"/><geom size=".1"/>'
        '<site name="tip"/></body></worldbody>'
        '<actuator><orientation site="tip" refsite="base" kp="1"/></actuator></mujoco>'
    )
    assert int(model.actuator_trntype[0]) == int(_TRN.mjTRN_SO3)
    assert trn_obj(int(_TRN.mjTRN_SO3), int(model.actuator_trnid[0, 1])) == _OBJ.mjOBJ_SITE
    assert Labels(model).actuator(0) == ("actuator 0 (on tip)", False)
