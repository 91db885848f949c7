"""Tests of mjinspect.render.glb and mjinspect.render.meshes: the geoms of a model as a GLB scene
sized for the web, checked against MuJoCo.

Read back with trimesh; positions are compared with ``data.geom_xpos``/``geom_xmat`` and the mesh
with ``model.mesh_vert``; a simplified mesh with the bounds of the whole one; shared shapes with the
file's own glTF tree. (Hidden groups, alpha 0 and plane clipping: test_site.py.)
"""

from __future__ import annotations

import io
import json
import struct

import mujoco
import numpy as np
import pytest
import trimesh
from PIL import Image

from mjinspect.render.glb import export_glb, narrow_indices, read_glb
from mjinspect.render.meshes import face_targets, simplify

TET = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"

SCENE = """<mujoco model="glb">
  <compiler meshdir="meshes" texturedir="textures"/>
  <asset>
    <mesh name="tet" file="tet.obj" scale="0.2 0.2 0.2"/>
    <hfield name="terrain" nrow="2" ncol="2" size="1 1 0.1 0.1"/>
    <texture name="checker" type="2d" file="checker.png"/>
    <material name="checkered" texture="checker" rgba="1 0.5 0 1"/>
  </asset>
  <worldbody>
    <geom name="ground" type="hfield" hfield="terrain"/>
    <body name="box_body" pos="0.3 0.2 1" euler="30 0 0">
      <freejoint/><geom name="box" type="box" size="0.1 0.05 0.02" rgba="1 0.5 0 1"/>
    </body>
    <body name="tet_body" pos="-0.3 0 0.5" euler="0 0 90">
      <geom name="tet" type="mesh" mesh="tet" material="checkered"/>
    </body>
    <geom name="glass" type="sphere" pos="0 1 1" size="0.1" rgba="0 0 1 0.5"/>
  </worldbody>
</mujoco>"""

# MuJoCo's z is glTF's y: (x, y, z) → (x, z, -y)
TO_Y_UP = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("glb")
    (root / "meshes").mkdir()
    (root / "meshes" / "tet.obj").write_text(TET)
    (root / "textures").mkdir()
    checker = Image.new("RGB", (2, 2))
    checker.putdata([(255, 255, 255), (0, 0, 0), (0, 0, 0), (255, 255, 255)])  # mean grey 0.5
    checker.save(root / "textures" / "checker.png")
    (root / "scene.xml").write_text(SCENE)
    model = mujoco.MjModel.from_xml_path(str(root / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    out = export_glb(model, data)
    return model, data, out, trimesh.load(io.BytesIO(out.data), file_type="glb")


def geom_id(model, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


def world_mesh(scene: trimesh.Scene, node: str) -> trimesh.Trimesh:
    """The geometry a node draws, moved to where the node puts it (the glTF frame)."""
    transform, name = scene.graph[node]
    return scene.geometry[name].copy().apply_transform(transform)


def material(scene: trimesh.Scene, node: str):
    return scene.geometry[scene.graph[node][1]].visual.material


def test_every_geom_is_exported_or_counted_as_skipped(exported):
    model, _, out, scene = exported
    assert out.skipped == {"mjGEOM_HFIELD not exported": 1}
    assert out.exported == model.ngeom - 1 == len(scene.graph.nodes_geometry)
    assert set(scene.graph.nodes_geometry) == {"box", "tet", "glass"}  # named by the geoms
    # three shapes (box, tetrahedron, sphere), none simplified: 12 + 4 + 320 triangles
    assert (out.shapes, out.simplified) == (3, 0)
    assert out.faces_before == out.faces_after == 12 + 4 + 320


def test_a_mesh_geom_is_its_compiled_vertices_at_its_world_pose(exported):
    model, data, _, scene = exported
    g = geom_id(model, "tet")
    mesh = int(model.geom_dataid[g])
    start, count = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    local = model.mesh_vert[start : start + count]
    world = local @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
    got = world_mesh(scene, "tet")
    assert len(got.faces) == model.mesh_facenum[mesh] == 4
    np.testing.assert_allclose(
        np.sort(got.vertices, axis=0), np.sort(world @ TO_Y_UP.T, axis=0), atol=1e-6
    )


def test_a_primitive_sits_at_its_geom_pose_in_y_up(exported):
    model, data, _, scene = exported
    g = geom_id(model, "box")
    box = world_mesh(scene, "box")
    np.testing.assert_allclose(box.centroid, TO_Y_UP @ data.geom_xpos[g], atol=1e-6)
    # the box's long axis (x, half-size 0.1) keeps its direction from geom_xmat
    corners = (box.vertices - box.centroid) @ TO_Y_UP  # back to MuJoCo's frame
    along = corners @ data.geom_xmat[g].reshape(3, 3)  # in the geom frame
    np.testing.assert_allclose(np.abs(along).max(axis=0), model.geom_size[g], atol=1e-6)


@pytest.mark.parametrize(
    ("name", "colour", "mode"),
    [
        ("box", [255, 55, 0, 255], "OPAQUE"),  # rgba (1, 0.5, 0) in linear light
        ("tet", [55, 13, 0, 255], "OPAQUE"),  # material rgba × the texture's mean grey 0.5
        ("glass", [0, 0, 255, 128], "BLEND"),
    ],
)
def test_colours_are_linear_and_take_the_materials_texture(exported, name, colour, mode):
    model, _, _, scene = exported
    got = material(scene, name)
    assert list(got.baseColorFactor) == colour
    assert got.alphaMode == mode


# --------------------------------------------------------------------------- shared shapes


def _ellipsoid_obj(subdivisions: int) -> str:
    """An OBJ of a fine ellipsoid (0.3 × 0.1 × 0.05 m half-axes): 20 × 4**subdivisions faces."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    mesh.apply_scale([0.3, 0.1, 0.05])
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    return "\n".join(lines) + "\n"


SHARED = """<mujoco model="shared">
  <compiler meshdir="."/>
  <asset><mesh name="egg" file="egg.obj"/></asset>
  <worldbody>
    <body name="a" pos="0 0 1"><freejoint/>
      <geom name="egg1" type="mesh" mesh="egg" rgba="1 0 0 1"/>
      <geom name="egg2" type="mesh" mesh="egg" rgba="1 0 0 1" pos="0.5 0 0" euler="0 0 90"/>
      <geom name="egg3" type="mesh" mesh="egg" rgba="0 0 1 1" pos="-0.5 0 0"/>
      <geom name="s1" type="sphere" size="0.05" pos="0 0.5 0" rgba="0 1 0 1"/>
      <geom name="s2" type="sphere" size="0.2" pos="0 -0.5 0" rgba="0 1 0 1"/>
      <geom name="s3" type="ellipsoid" size="0.1 0.2 0.3" pos="0 0 0.5" rgba="0 1 0 1"/>
    </body>
  </worldbody>
</mujoco>"""


@pytest.fixture(scope="module")
def shared(tmp_path_factory):
    root = tmp_path_factory.mktemp("shared")
    (root / "egg.obj").write_text(_ellipsoid_obj(4))  # 5120 triangles
    (root / "shared.xml").write_text(SHARED)
    model = mujoco.MjModel.from_xml_path(str(root / "shared.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _positions(tree: dict, node: str) -> int:
    """The bufferView of the POSITION data of the mesh a glTF node draws."""
    index = next(i for i, n in enumerate(tree["nodes"]) if n.get("name") == node)
    mesh = tree["meshes"][tree["nodes"][index]["mesh"]]
    return tree["accessors"][mesh["primitives"][0]["attributes"]["POSITION"]]["bufferView"]


def test_geoms_of_one_mesh_store_it_once(shared):
    model, data = shared
    out = export_glb(model, data)
    tree, binary = read_glb(out.data)
    views = {n: _positions(tree, n) for n in ("egg1", "egg2", "egg3")}
    # one vertex buffer for the three eggs, red or blue; one mesh for the two red ones
    assert len(set(views.values())) == 1
    assert len(tree["meshes"]) == 3  # red egg, blue egg, green sphere
    spheres = {_positions(tree, n) for n in ("s1", "s2", "s3")}
    assert len(spheres) == 1  # one unit sphere, scaled by each node
    assert (out.exported, out.shapes) == (6, 2)
    mesh = int(model.geom_dataid[geom_id(model, "egg1")])
    egg_bytes = int(model.mesh_vertnum[mesh]) * 12 + int(model.mesh_facenum[mesh]) * 3 * 2
    assert len(binary) < 1.2 * egg_bytes  # the egg once (16-bit indices), and a small sphere


def test_scaled_spheres_have_their_geom_sizes(shared):
    model, data = shared
    scene = trimesh.load(io.BytesIO(export_glb(model, data).data), file_type="glb")
    for name in ("s1", "s2", "s3"):
        g = geom_id(model, name)
        got = world_mesh(scene, name)
        extent = TO_Y_UP.T @ (got.bounds[1] - got.bounds[0])  # back to MuJoCo's axes
        size = model.geom_size[g] if name == "s3" else np.full(3, model.geom_size[g][0])
        np.testing.assert_allclose(np.abs(extent), 2 * size, rtol=0.02)


def test_meshes_over_the_budget_are_decimated_and_keep_their_bounds(shared):
    model, data = shared
    whole = export_glb(model, data)
    small = export_glb(model, data, face_budget=600)
    mesh = int(model.geom_dataid[geom_id(model, "egg1")])
    assert whole.simplified == 0 and whole.faces_after == whole.faces_before
    assert small.faces_before == whole.faces_before == int(model.mesh_facenum[mesh]) + 320
    assert small.simplified == 1
    assert 500 <= small.faces_after - 320 <= 600  # the egg's share; the sphere is no mesh
    assert len(small.data) < len(whole.data) / 4
    scene_whole = trimesh.load(io.BytesIO(whole.data), file_type="glb")
    scene_small = trimesh.load(io.BytesIO(small.data), file_type="glb")
    np.testing.assert_allclose(scene_small.bounds, scene_whole.bounds, atol=0.02 * 0.6)
    for name in ("egg1", "egg2", "egg3"):
        a, b = world_mesh(scene_whole, name).bounds, world_mesh(scene_small, name).bounds
        np.testing.assert_allclose(b, a, atol=0.03 * 0.6)  # within 3 % of the egg's length


def test_indices_are_16_bit_and_read_back_the_same(shared):
    model, data = shared
    out = export_glb(model, data)
    tree, _ = read_glb(out.data)
    kinds = {
        tree["accessors"][p["indices"]]["componentType"]
        for m in tree["meshes"]
        for p in m["primitives"]
    }
    assert kinds == {5123}
    wide = trimesh.Scene()
    wide.add_geometry(trimesh.creation.icosphere(subdivisions=1), geom_name="ball")
    raw = wide.export(file_type="glb")
    narrow = narrow_indices(raw)
    assert len(narrow) < len(raw)
    a = trimesh.load(io.BytesIO(raw), file_type="glb").geometry["ball"]
    b = trimesh.load(io.BytesIO(narrow), file_type="glb").geometry["ball"]
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(a.vertices, b.vertices)


def test_read_glb_reads_the_container_and_refuses_other_bytes():
    tree = {"asset": {"version": "2.0"}}
    content = json.dumps(tree).encode()
    content += b" " * (-len(content) % 4)
    binary = b"\x01\x02\x03\x04"
    head = struct.pack("<II", len(content), 0x4E4F534A) + content
    full = head + struct.pack("<II", len(binary), 0x004E4942) + binary
    glb = struct.pack("<III", 0x46546C67, 2, 12 + len(full)) + full
    assert read_glb(glb) == (tree, binary)
    no_bin = struct.pack("<III", 0x46546C67, 2, 12 + len(head)) + head
    assert read_glb(no_bin) == (tree, b"")
    with pytest.raises(ValueError, match="magic"):
        read_glb(b"PK\x03\x04" + glb[4:])
    with pytest.raises(ValueError, match="magic"):
        read_glb(b"glTF")
    with pytest.raises(ValueError, match="JSON"):
        read_glb(glb[:16] + b"BIN\0" + glb[20:])


@pytest.mark.parametrize(
    ("counts", "budget", "expected"),
    [
        ([100, 200], 1000, [100, 200]),  # within the budget: kept whole
        ([1000, 3000], 2000, [500, 1500]),  # the same fraction of each
        ([10, 1000, 3000], 2010, [10, 500, 1500]),  # a mesh at the floor keeps all it has
        ([100, 100_000], 1000, [100, 900]),  # below the floor: whole; the rest of the budget
        ([2000, 100_000], 1000, [500, 500]),  # held at the floor, though the budget is spent
    ],
)
def test_face_targets_share_the_budget(counts, budget, expected):
    assert face_targets(counts, budget) == expected


def test_simplify_keeps_a_small_mesh_and_decimates_a_large_one():
    ball = trimesh.creation.icosphere(subdivisions=4)  # 5120 faces
    v, f = simplify(ball.vertices, ball.faces, 10_000)
    assert f is ball.faces
    v, f = simplify(ball.vertices, ball.faces, 500)
    assert 400 <= len(f) <= 500
    assert trimesh.Trimesh(v, f).is_watertight
    np.testing.assert_allclose(v.min(axis=0), -1, atol=0.05)
    np.testing.assert_allclose(v.max(axis=0), 1, atol=0.05)


# --------------------------------------------------------------------------- the model's names

NAMED = """<mujoco model="named">
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="&lt;b&gt;&quot;arm&quot;" pos="0 0 1">
      <joint name="shoulder" type="hinge" axis="0 1 0"/>
      <geom name="upper" type="capsule" size="0.05 0.2" rgba="1 0 0 1"/>
      <geom name="elbow" type="sphere" size="0.06" pos="0 0 -0.2" rgba="0 0 1 1"/>
      <site name="tip" pos="0 0 -0.3"/>
      <body pos="0 0 -0.4">
        <joint name="wrist" type="slide" axis="1 0 0"/>
        <geom type="box" size="0.05 0.05 0.05" rgba="0 1 0 1"/>
      </body>
    </body>
  </worldbody>
  <tendon><fixed name="both"><joint joint="shoulder" coef="1"/><joint joint="wrist" coef="1"/></fixed></tendon>
  <actuator>
    <motor name="m_shoulder" joint="shoulder"/>
    <motor name="m_tip" site="tip" gear="0 0 1 0 0 0"/>
    <motor joint="wrist"/>
    <motor name="m_tendon" tendon="both"/>
  </actuator>
</mujoco>"""


def test_nodes_and_materials_carry_the_models_names():
    model = mujoco.MjModel.from_xml_string(NAMED)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    tree, _ = read_glb(export_glb(model, data).data)
    nodes = {n["name"]: n for n in tree["nodes"]}
    arm = '<b>"arm"'  # stored as the model writes it, escaped only where a page shows it
    assert sorted(nodes) == sorted(
        [
            "world",
            "floor",
            arm,
            "upper",
            "elbow",
            'body 2 (child of <b>"arm")',
            "geom 3 (in body 2)",
        ]
    )
    assert nodes[arm]["extras"] == {
        "body": 1,
        "joints": ["shoulder"],
        "sites": ["tip"],
        "actuators": ["m_shoulder", "m_tip"],  # the tendon's actuator belongs to no body
    }
    assert nodes['body 2 (child of <b>"arm")']["extras"]["actuators"] == ["actuator 2 (on wrist)"]
    # a body's geoms are its node's children, each naming its geom and body
    children = [tree["nodes"][i]["name"] for i in nodes[arm]["children"]]
    assert sorted(c for c in children if c in ("upper", "elbow")) == ["elbow", "upper"]
    assert nodes["elbow"]["extras"] == {"geom": 2, "body": 1}
    # one material per body and colour, named by the body: the arm's red and blue, both its own
    names = sorted(m["name"] for m in tree["materials"])
    assert names == sorted(["world", arm, arm, 'body 2 (child of <b>"arm")'])
