"""Models people actually write: nested defaults, include, replicate, meshes and textures in their
directories, heightfields, deep ball joints, pulleys, sensors of every family, keyframes, unnamed
everything, and hundreds of bodies."""

from __future__ import annotations

import json
import time

import mujoco
from typer.testing import CliRunner

from mjinspect.cli import app
from mjinspect.introspect.model import model_report
from mjinspect.introspect.targets import load

TET = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"

MAIN = """<mujoco model="foreign">
  <compiler angle="radian" meshdir="meshes" texturedir="textures" autolimits="true"/>
  <option timestep="0.002" cone="elliptic"/>
  <asset>
    <mesh name="tet" file="tet.obj" scale="0.1 0.1 0.1"/>
    <hfield name="terrain" nrow="3" ncol="3" elevation="0 1 0 1 0 1 0 1 0" size="2 2 0.2 0.1"/>
    <texture name="skin" type="2d" file="skin.png"/>
    <material name="skinmat" texture="skin"/>
  </asset>
  <default>
    <default class="outer"><geom rgba="1 0 0 1"/>
      <default class="inner"><geom rgba="0 1 0 1" size="0.05"/><joint damping="2"/></default>
    </default>
  </default>
  <worldbody>
    <geom type="hfield" hfield="terrain"/>
    <site name="anchor" pos="0 0 3"/>
    <include file="parts/arms.xml"/>
    <body name="pulley_body"><joint name="lift" type="slide" axis="0 0 1" range="-1 1"/><geom size="0.1" material="skinmat"/>
      <site name="s1"/><site name="s2" pos="0.1 0 0"/></body>
    <body name="floater" pos="1 1 1"><freejoint/><geom type="ellipsoid" size="0.1 0.2 0.3"/>
      <camera name="cam"/><site name="imu"/></body>
  </worldbody>
  <tendon>
    <spatial name="rope" range="0 5"><site site="anchor"/><site site="s1"/><pulley divisor="2"/><site site="anchor"/><site site="s2"/></spatial>
  </tendon>
  <equality><weld body1="pulley_body"/><joint joint1="lift" active="false"/></equality>
  <actuator><motor joint="lift" gear="5"/><motor tendon="rope"/></actuator>
  <sensor>
    <touch site="s1"/><accelerometer site="imu"/><velocimeter site="imu"/><gyro site="imu"/>
    <force site="s1"/><torque site="s1"/><magnetometer site="imu"/><rangefinder site="imu"/>
    <jointpos joint="lift"/><jointvel joint="lift"/><tendonpos tendon="rope"/><tendonvel tendon="rope"/>
    <actuatorpos actuator="rope_act"/><actuatorvel actuator="rope_act"/><actuatorfrc actuator="rope_act"/>
    <jointactuatorfrc joint="lift"/><ballquat joint="shoulder_0"/><ballangvel joint="shoulder_0"/>
    <jointlimitpos joint="lift"/><tendonlimitpos tendon="rope"/>
    <framepos objtype="body" objname="floater"/><framequat objtype="body" objname="floater"/>
    <framexaxis objtype="body" objname="floater"/><framelinvel objtype="site" objname="imu"/>
    <frameangvel objtype="site" objname="imu"/><framelinacc objtype="site" objname="imu"/>
    <frameangacc objtype="site" objname="imu"/><subtreecom body="floater"/><subtreelinvel body="floater"/>
    <subtreeangmom body="floater"/><clock/><e_potential/><e_kinetic/>
    <user dim="2" needstage="acc" datatype="real"/>
  </sensor>
  <keyframe><key name="home" time="0"/><key name="later" time="1"/></keyframe>
</mujoco>
"""

ARMS = """<mujoco><replicate count="3" offset="0.3 0 0" sep="_">
  <body name="upper" pos="0 0 1" childclass="inner"><joint name="hip" type="hinge" axis="0 0 1" range="-1 1"/>
    <geom type="sphere"/>
    <body pos="0 0 0.2"><joint name="shoulder" type="ball"/><geom type="mesh" mesh="tet"/>
      <body pos="0 0 0.2"><joint type="ball"/><geom type="box" size="0.02 0.02 0.02"/><site/></body>
    </body>
  </body></replicate></mujoco>
"""


def write_foreign(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tet.obj").write_text(TET)
    (tmp_path / "textures").mkdir()
    # a 2×2 PNG written with MuJoCo-independent bytes (Pillow ships with mujoco's deps)
    from PIL import Image

    Image.new("RGB", (2, 2), (200, 120, 40)).save(tmp_path / "textures" / "skin.png")
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "arms.xml").write_text(ARMS)
    main = MAIN.replace('<motor tendon="rope"/>', '<motor name="rope_act" tendon="rope"/>')
    (tmp_path / "foreign.xml").write_text(main)
    return tmp_path / "foreign.xml"


def test_foreign_model_tables(tmp_path):
    loaded = load(str(write_foreign(tmp_path)))
    m = model_report(loaded.model)
    raw = loaded.model
    # replicate made three arms, each with a hinge and two ball joints deep in the tree
    assert [j.type for j in m.joints].count("ball") == 6
    assert [j.label for j in m.joints][:2] == ["hip_0", "shoulder_0"]
    deep = m.joints[2]
    assert not deep.named and deep.type == "ball" and deep.label.startswith("joint 2 (in body ")
    assert m.bodies[deep.body].depth == 3
    assert deep.damping == (2.0, 2.0, 2.0)  # from the nested default class
    assert {g.type for b in m.bodies for g in b.geoms} >= {
        "hfield",
        "mesh",
        "sphere",
        "box",
        "ellipsoid",
    }
    assert any(g.material == "skinmat" for b in m.bodies for g in b.geoms)
    rope = m.tendons[0]
    assert [e.type for e in rope.path] == ["site", "site", "pulley", "site", "site"]
    # every sensor, in sensordata order, with consistent addresses
    assert len(m.sensors) == raw.nsensor >= 34  # replicate may copy sensors too
    adr = 0
    for s in m.sensors:
        assert s.adr == adr
        adr += s.dim
    assert adr == raw.nsensordata
    types = {s.type for s in m.sensors}
    assert {
        "touch",
        "rangefinder",
        "ballquat",
        "framelinacc",
        "subtreeangmom",
        "clock",
        "user",
        "e_potential",
        "tendonlimitpos",
        "jointactfrc",
    } <= types
    assert [(e.type, e.active) for e in m.equalities] == [("weld", True), ("joint", False)]
    assert m.counts.nkey == 2 and m.counts.nmesh == 1
    assert [b.named for b in m.bodies].count(False) == 6


def test_foreign_model_every_format(tmp_path):
    path = write_foreign(tmp_path)
    runner = CliRunner()
    for fmt in ("json", "markdown", "rich"):
        result = runner.invoke(app, ["describe", str(path), "-f", fmt])
        assert result.exit_code == 0, result.output
    data = json.loads(runner.invoke(app, ["describe", str(path), "-f", "json"]).stdout)
    assert data["model"]["counts"]["nbody"] == 12


def generated_model(n_bodies: int) -> str:
    """A binary tree of unnamed bodies with hinge joints, one actuator per 10 joints."""

    def body(i: int) -> str:
        if i >= n_bodies:
            return ""
        axis = "0 1 0" if i % 2 else "0 0 1"
        return (
            f'<body pos="0.1 0 0"><joint type="hinge" axis="{axis}"/>'
            f'<geom type="capsule" size="0.01" fromto="0 0 0 0.1 0 0"/>{body(2 * i + 1)}{body(2 * i + 2)}</body>'
        )

    motors = "".join(f'<motor joint="j{i}" gear="{i}"/>' for i in range(0, n_bodies, 10))
    xml = f"<mujoco><worldbody>{body(0)}</worldbody><actuator>{motors}</actuator></mujoco>"
    # name every tenth joint so the motors can refer to it
    out = []
    for k, part in enumerate(xml.split('<joint type="hinge"')):
        out.append(part)
        out.append(f'<joint name="j{k}" type="hinge"' if k % 10 == 0 else '<joint type="hinge"')
    return "".join(out[:-1])


def test_five_hundred_bodies(tmp_path):
    path = tmp_path / "big.xml"
    path.write_text(generated_model(500))
    t0 = time.perf_counter()
    m = model_report(load(str(path)).model)
    elapsed = time.perf_counter() - t0
    assert m.counts.nbody == 501 and len(m.joints) == 500 and len(m.actuators) == 50
    assert max(b.depth for b in m.bodies) == 9
    # labels stay short however deep the unnamed chain goes
    assert max(len(b.label) for b in m.bodies) < 40
    assert [a.gear[0] for a in m.actuators[:3]] == [0, 10, 20]
    assert elapsed < 10  # generous: a correctness guard against quadratic blow-ups, not a benchmark
    assert mujoco.mj_name2id(load(str(path)).model, mujoco.mjtObj.mjOBJ_JOINT, "j10") == 10
