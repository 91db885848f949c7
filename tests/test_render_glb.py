"""Tests of mjinspect.render.glb: the geoms of a model as a GLB scene, checked against MuJoCo.

Read back with trimesh; positions are compared with ``data.geom_xpos``/``geom_xmat`` and the mesh
with ``model.mesh_vert``. (Hidden groups, alpha 0 and plane clipping: test_site.py.)
"""

from __future__ import annotations

import io

import mujoco
import numpy as np
import pytest
import trimesh
from PIL import Image

from mjinspect.render.glb import export_glb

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


def test_every_geom_is_exported_or_counted_as_skipped(exported):
    model, _, out, scene = exported
    assert out.skipped == {"mjGEOM_HFIELD not exported": 1}
    assert out.exported == model.ngeom - 1 == len(scene.geometry)
    assert set(scene.geometry) == {f"geom_{geom_id(model, n)}" for n in ("box", "tet", "glass")}


def test_a_mesh_geom_is_its_compiled_vertices_at_its_world_pose(exported):
    model, data, _, scene = exported
    g = geom_id(model, "tet")
    mesh = int(model.geom_dataid[g])
    start, count = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    local = model.mesh_vert[start : start + count]
    world = local @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
    got = scene.geometry[f"geom_{g}"]
    assert len(got.faces) == model.mesh_facenum[mesh] == 4
    np.testing.assert_allclose(
        np.sort(got.vertices, axis=0), np.sort(world @ TO_Y_UP.T, axis=0), atol=1e-6
    )


def test_a_primitive_sits_at_its_geom_pose_in_y_up(exported):
    model, data, _, scene = exported
    g = geom_id(model, "box")
    box = scene.geometry[f"geom_{g}"]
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
    material = scene.geometry[f"geom_{geom_id(model, name)}"].visual.material
    assert list(material.baseColorFactor) == colour
    assert material.alphaMode == mode
