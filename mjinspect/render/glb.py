"""The geoms of a model at one state, as a binary glTF (GLB) scene, through trimesh.

Each visible geom becomes one mesh at its world pose (``data.geom_xpos``/``geom_xmat``, so call
``mj_forward`` first) with a PBR material of its colour (converted from the display values MuJoCo
draws to glTF's linear colour space): the geom's rgba, or its material's rgba
when it has a material, times the mean colour of the material's texture (textures themselves are
not exported: a checkered floor becomes its average grey-green). Shapes:

* box, sphere, capsule, cylinder, ellipsoid: trimesh primitives of the geom's ``size``;
* mesh: the compiled vertices and faces (``model.mesh_vert``/``mesh_face``), which MuJoCo stores in
  the geom's frame;
* plane: a finite quad. A plane's ``size`` gives its half-extents, 0 meaning infinite; the quad is
  clipped to ``plane_scale`` × the radius of the other geoms around their centre, so that a viewer
  that frames the whole scene does not shrink the robot to a dot on a 40 m floor.

Skipped (and counted in ``GlbExport.skipped``): geoms with alpha 0, geoms in a group that
``mjvOption`` hides by default (groups 3-5: MuJoCo's collision-only convention), and heightfield and
SDF geoms, which have no simple mesh here.

glTF is Y-up and MuJoCo Z-up: the scene is rotated by -90° about x, so up stays up in the viewer.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from mjinspect.render.images import framing

_G = mujoco.mjtGeom
# (x, y, z) in MuJoCo's Z-up frame → glTF's Y-up frame: (x, z, -y)
_Z_UP_TO_Y_UP = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


@dataclass(frozen=True)
class GlbExport:
    """A GLB file's bytes and what went into it."""

    data: bytes
    exported: int  # geoms written
    skipped: dict[str, int]  # reason -> number of geoms


def _plane_halves(
    model: mujoco.MjModel, g: int, plane_half: float
) -> tuple[np.ndarray, np.ndarray]:
    """(half-extents of the plane, half-extents of its exported quad); inf for an infinite side."""
    size = np.asarray(model.geom_size[g][:2], dtype=float)
    full = np.where(size > 0, size, np.inf)
    return full, np.minimum(full, plane_half)


def _primitive(model: mujoco.MjModel, g: int, plane_half: float) -> trimesh.Trimesh | None:
    kind = int(model.geom_type[g])
    size = np.asarray(model.geom_size[g], dtype=float)
    if kind == _G.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size)
    if kind == _G.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == _G.mjGEOM_ELLIPSOID:
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        mesh.apply_scale(size)
        return mesh
    if kind == _G.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[16, 8])
    if kind == _G.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
    if kind == _G.mjGEOM_PLANE:
        hx, hy = _plane_halves(model, g, plane_half)[1]
        vertices = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]], dtype=float)
        return trimesh.Trimesh(vertices=vertices, faces=[[0, 1, 2], [0, 2, 3]], process=False)
    if kind == _G.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        v0, nv = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
        f0, nf = int(model.mesh_faceadr[m]), int(model.mesh_facenum[m])
        return trimesh.Trimesh(
            vertices=np.array(model.mesh_vert[v0 : v0 + nv], dtype=float),
            faces=np.array(model.mesh_face[f0 : f0 + nf], dtype=np.int64),
            process=False,
        )
    return None


def _texture_mean(model: mujoco.MjModel, tex: int) -> np.ndarray:
    """Mean RGB (0-1) of a texture's pixels."""
    n = int(model.tex_width[tex]) * int(model.tex_height[tex])
    channels = int(model.tex_nchannel[tex])
    adr = int(model.tex_adr[tex])
    pixels = np.asarray(model.tex_data[adr : adr + n * channels], dtype=float).reshape(n, channels)
    rgb = pixels[:, :3] if channels >= 3 else np.repeat(pixels[:, :1], 3, axis=1)
    return rgb.mean(axis=0) / 255.0


def _srgb_to_linear(rgb: np.ndarray) -> np.ndarray:
    """MuJoCo draws rgba as display (sRGB) values; glTF's baseColorFactor is linear."""
    return np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)


def _rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    """The geom's rgba, or its material's, times the mean colour of the material's texture."""
    mat = int(model.geom_matid[g])
    if mat < 0:
        return np.clip(np.asarray(model.geom_rgba[g], dtype=float), 0.0, 1.0)
    rgba = np.array(model.mat_rgba[mat], dtype=float)
    tex = int(model.mat_texid[mat, int(mujoco.mjtTextureRole.mjTEXROLE_RGB)])
    if tex >= 0:
        rgba[:3] *= _texture_mean(model, tex)
    return np.clip(rgba, 0.0, 1.0)


def export_glb(
    model: mujoco.MjModel, data: mujoco.MjData, *, plane_scale: float = 1.5
) -> GlbExport:
    """The visible geoms at the state in ``data`` as GLB bytes.

    Args:
        model: the compiled model.
        data: its data after ``mj_forward`` (world poses of the geoms are read from it).
        plane_scale: half-size of a plane's quad, in radii of the other geoms (see module doc).

    Returns:
        ``GlbExport`` with the file bytes, the number of geoms written and the skipped ones.
    """
    groups = np.asarray(mujoco.MjvOption().geomgroup, dtype=bool)
    centre, radius = framing(model, data)
    plane_half = plane_scale * radius
    scene = trimesh.Scene()
    skipped: dict[str, int] = {}
    exported = 0
    for g in range(model.ngeom):
        group = int(model.geom_group[g])
        rgba = _rgba(model, g)
        if not (0 <= group < len(groups) and groups[group]):
            reason = f"group {group} hidden by default"
        elif rgba[3] <= 0:
            reason = "transparent (alpha 0)"
        else:
            mesh = _primitive(model, g, plane_half)
            reason = "" if mesh is not None else f"{_G(int(model.geom_type[g])).name} not exported"
        if reason:
            skipped[reason] = skipped.get(reason, 0) + 1
            continue
        pose = np.eye(4)
        pose[:3, :3] = np.asarray(data.geom_xmat[g], dtype=float).reshape(3, 3)
        pose[:3, 3] = data.geom_xpos[g]
        if int(model.geom_type[g]) == _G.mjGEOM_PLANE:
            # Slide a clipped quad under the model, staying inside the plane's own extent.
            full, quad = _plane_halves(model, g, plane_half)
            local = (pose[:3, :3].T @ (centre - pose[:3, 3]))[:2]
            shift = np.clip(local, -(full - quad), full - quad)
            pose[:3, 3] += pose[:3, :3] @ np.array([shift[0], shift[1], 0.0])
        mesh.apply_transform(_Z_UP_TO_Y_UP @ pose)
        colour = np.concatenate([_srgb_to_linear(rgba[:3]), rgba[3:]])
        mesh.visual = trimesh.visual.TextureVisuals(
            material=trimesh.visual.material.PBRMaterial(
                baseColorFactor=np.round(colour * 255).astype(np.uint8),
                metallicFactor=0.0,
                roughnessFactor=0.75,
                doubleSided=True,
                alphaMode="BLEND" if rgba[3] < 1 else "OPAQUE",
            )
        )
        scene.add_geometry(mesh, node_name=f"geom_{g}", geom_name=f"geom_{g}")
        exported += 1
    buf = io.BytesIO()
    scene.export(file_obj=buf, file_type="glb")
    return GlbExport(data=buf.getvalue(), exported=exported, skipped=skipped)
