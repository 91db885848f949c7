"""The geoms of a model at one state, as a binary glTF (GLB) scene sized for a web page, through
trimesh.

Each visible geom becomes one node at its world pose (``data.geom_xpos``/``geom_xmat``, so call
``mj_forward`` first) that references a *shape*, with a PBR material of its colour (converted
from the display values MuJoCo draws to glTF's linear colour space): the geom's rgba, or its
material's rgba when it has a material, times the mean colour of the material's texture (textures
themselves are not exported: a checkered floor becomes its average grey-green). Shapes:

* box, sphere, ellipsoid, cylinder: one unit trimesh primitive each, scaled to the geom's
  ``size`` by its node's transform, so every sphere of the model shares one stored sphere;
* capsule: a trimesh capsule per distinct (radius, half-length), which no scale maps onto another;
* mesh: the compiled vertices and faces (``model.mesh_vert``/``mesh_face``, which MuJoCo stores in
  the geom's frame), stored once however many geoms use the mesh. When the meshes drawn hold more
  than ``face_budget`` triangles together they are decimated to share that budget
  (`mjinspect.render.meshes`); ``GlbExport`` says how many triangles there were and are;
* plane: a finite quad. A plane's ``size`` gives its half-extents, 0 meaning infinite; the quad is
  clipped to ``plane_scale`` × the radius of the other geoms around their centre, so that a viewer
  that frames the whole scene does not shrink the robot to a dot on a 40 m floor.

Geoms of one shape and one colour are one glTF mesh that several nodes instance; geoms of one
shape in other colours are meshes of their own whose vertex and index data the file holds once
(trimesh's exporter stores identical buffers once). Normals are not stored: glTF viewers then
shade flat, which is what MuJoCo's meshes look like too, and a third of the bytes is saved.

The file carries the model's names, so that a page can tie the view to its tables: each body with
a drawn geom is a node named by the body's label (`mjinspect.introspect.labels.Labels`: its name,
or ``body 4 (child of …)``) at the body's pose, whose children are its geoms' nodes, each named by
the geom's label. Every material belongs to one body and is named by that body's label (a body
whose geoms have several colours has one material per colour, all of that name), so a viewer that
exposes only materials (model-viewer) finds a body's geoms by name. The nodes' ``extras`` say what
else sits on or acts on the body: ``{"body": id, "joints": [...], "sites": [...], "actuators":
[...]}`` (the joints that move it, its sites, the actuators whose transmission targets one of its
joints or sites or the body itself), and a geom node's ``{"geom": id, "body": id}``. Names are JSON
strings, stored as the model writes them: a page must escape them where it shows them.

Skipped (and counted in ``GlbExport.skipped``): geoms with alpha 0, geoms in a group that
``mjvOption`` hides by default (groups 3-5: MuJoCo's collision-only convention), and heightfield and
SDF geoms, which have no simple mesh here.

glTF is Y-up and MuJoCo Z-up: the scene is rotated by -90° about x, so up stays up in the viewer.
"""

from __future__ import annotations

import io
import json
import re
import struct
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from mjinspect.introspect.labels import Labels, trn_obj
from mjinspect.render.images import framing
from mjinspect.render.meshes import face_targets, simplify

_G = mujoco.mjtGeom
# (x, y, z) in MuJoCo's Z-up frame → glTF's Y-up frame: (x, z, -y)
_Z_UP_TO_Y_UP = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)


FACE_BUDGET = 24_000
"""Triangles the meshes of a model keep together (about 19 bytes each in the file)."""


@dataclass(frozen=True)
class GlbExport:
    """A GLB file's bytes and what went into it."""

    data: bytes
    exported: int  # geoms written
    skipped: dict[str, int]  # reason -> number of geoms
    faces_before: int = 0  # triangles of the stored shapes at the model's own resolution
    faces_after: int = 0  # triangles the file stores (each shape once)
    shapes: int = 0  # shapes stored (geoms of one shape share it)
    simplified: int = 0  # meshes decimated to fit the face budget


@dataclass
class _Shape:
    """A shape stored once, and its triangles at the model's own resolution."""

    mesh: trimesh.Trimesh
    faces_before: int
    simplified: bool = False


def _plane_halves(
    model: mujoco.MjModel, g: int, plane_half: float
) -> tuple[np.ndarray, np.ndarray]:
    """(half-extents of the plane, half-extents of its exported quad); inf for an infinite side."""
    size = np.asarray(model.geom_size[g][:2], dtype=float)
    full = np.where(size > 0, size, np.inf)
    return full, np.minimum(full, plane_half)


def _shape_key(model: mujoco.MjModel, g: int, plane_half: float) -> tuple | None:
    """What identifies the stored shape of geom ``g`` (None: a kind not exported)."""
    kind = int(model.geom_type[g])
    size = tuple(float(x) for x in model.geom_size[g])
    if kind in (_G.mjGEOM_SPHERE, _G.mjGEOM_ELLIPSOID):
        return (int(_G.mjGEOM_SPHERE),)  # one unit sphere, scaled evenly or not
    if kind in (_G.mjGEOM_BOX, _G.mjGEOM_CYLINDER):
        return (kind,)
    if kind == _G.mjGEOM_CAPSULE:
        return (kind, size[0], size[1])
    if kind == _G.mjGEOM_PLANE:
        return (kind, *(float(h) for h in _plane_halves(model, g, plane_half)[1]))
    if kind == _G.mjGEOM_MESH:
        return (kind, int(model.geom_dataid[g]))
    return None


def _scale(model: mujoco.MjModel, g: int) -> np.ndarray:
    """The scale that makes a unit primitive geom ``g``'s shape (ones for the others)."""
    kind = int(model.geom_type[g])
    size = np.asarray(model.geom_size[g], dtype=float)
    if kind == _G.mjGEOM_BOX:
        return size.copy()
    if kind == _G.mjGEOM_SPHERE:
        return np.full(3, size[0])
    if kind == _G.mjGEOM_ELLIPSOID:
        return size.copy()
    if kind == _G.mjGEOM_CYLINDER:
        return np.array([size[0], size[0], size[1]])
    return np.ones(3)


def _shape(model: mujoco.MjModel, key: tuple) -> trimesh.Trimesh:
    """The stored mesh of a shape key (unit primitives: half-size 1, scaled by ``_scale``)."""
    kind = key[0]
    if kind == _G.mjGEOM_BOX:
        return trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    if kind == _G.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    if kind == _G.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=1.0, height=2.0, sections=24)
    if kind == _G.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * key[2], radius=key[1], count=[16, 8])
    if kind == _G.mjGEOM_PLANE:
        hx, hy = key[1], key[2]
        vertices = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]], dtype=float)
        return trimesh.Trimesh(vertices=vertices, faces=[[0, 1, 2], [0, 2, 3]], process=False)
    m = key[1]
    v0, nv = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
    f0, nf = int(model.mesh_faceadr[m]), int(model.mesh_facenum[m])
    return trimesh.Trimesh(
        vertices=np.array(model.mesh_vert[v0 : v0 + nv], dtype=float),
        faces=np.array(model.mesh_face[f0 : f0 + nf], dtype=np.int64),
        process=False,
    )


def _shapes(model: mujoco.MjModel, keys: list[tuple], face_budget: int) -> dict[tuple, _Shape]:
    """Each distinct shape once; the meshes among them decimated to share ``face_budget``."""
    shapes = {}
    for key in dict.fromkeys(keys):
        mesh = _shape(model, key)
        shapes[key] = _Shape(mesh, len(mesh.faces))
    meshes = [k for k in shapes if k[0] == _G.mjGEOM_MESH]
    targets = face_targets([shapes[k].faces_before for k in meshes], face_budget)
    for key, target in zip(meshes, targets, strict=True):
        shape = shapes[key]
        if target < shape.faces_before:
            vertices, faces = simplify(shape.mesh.vertices, shape.mesh.faces, target)
            shape.mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
            shape.simplified = len(faces) < shape.faces_before
    return shapes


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


def _rgba(model: mujoco.MjModel, g: int, means: dict[int, np.ndarray]) -> np.ndarray:
    """The geom's rgba, or its material's, times the mean colour of the material's texture
    (``means``: texture id → mean, filled as textures are first met)."""
    mat = int(model.geom_matid[g])
    if mat < 0:
        return np.clip(np.asarray(model.geom_rgba[g], dtype=float), 0.0, 1.0)
    rgba = np.array(model.mat_rgba[mat], dtype=float)
    tex = int(model.mat_texid[mat, int(mujoco.mjtTextureRole.mjTEXROLE_RGB)])
    if tex >= 0:
        if tex not in means:
            means[tex] = _texture_mean(model, tex)
        rgba[:3] *= means[tex]
    return np.clip(rgba, 0.0, 1.0)


def _material(rgba: np.ndarray, body: int) -> trimesh.visual.material.PBRMaterial:
    """A material of body ``body`` (named by its id, renamed to its label in the file)."""
    colour = np.concatenate([_srgb_to_linear(rgba[:3]), rgba[3:]])
    return trimesh.visual.material.PBRMaterial(
        name=f"body-{body}",
        baseColorFactor=np.round(colour * 255).astype(np.uint8),
        metallicFactor=0.0,
        roughnessFactor=0.75,
        doubleSided=True,
        alphaMode="BLEND" if rgba[3] < 1 else "OPAQUE",
    )


def _body_pose(data: mujoco.MjData, b: int) -> np.ndarray:
    """The body's world pose (4 x 4)."""
    pose = np.eye(4)
    pose[:3, :3] = np.asarray(data.xmat[b], dtype=float).reshape(3, 3)
    pose[:3, 3] = data.xpos[b]
    return pose


def _pose(
    model: mujoco.MjModel, data: mujoco.MjData, g: int, centre: np.ndarray, plane_half: float
) -> np.ndarray:
    """The geom's world pose (4 x 4); a plane's clipped quad slid under the model."""
    pose = np.eye(4)
    pose[:3, :3] = np.asarray(data.geom_xmat[g], dtype=float).reshape(3, 3)
    pose[:3, 3] = data.geom_xpos[g]
    if int(model.geom_type[g]) == _G.mjGEOM_PLANE:
        # Slide a clipped quad under the model, staying inside the plane's own extent.
        full, quad = _plane_halves(model, g, plane_half)
        local = (pose[:3, :3].T @ (centre - pose[:3, 3]))[:2]
        shift = np.clip(local, -(full - quad), full - quad)
        pose[:3, 3] += pose[:3, :3] @ np.array([shift[0], shift[1], 0.0])
    return pose


_UINT32, _UINT16 = 5125, 5123  # glTF componentType


_MAGIC, _JSON_CHUNK, _BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942  # "glTF", "JSON", "BIN\0"


def read_glb(glb: bytes) -> tuple[dict, bytes]:
    """The JSON tree and the binary buffer of a GLB file (binary glTF 2.0).

    The container is a 12-byte header (magic ``glTF``, version, length), a JSON chunk (the glTF
    document: nodes, meshes, materials, accessors, buffer views) and, optionally, a binary chunk
    that the buffer views index into; ``b""`` when there is none.

    Raises:
        ValueError: ``glb`` does not start with the GLB magic and a JSON chunk.
    """
    if len(glb) < 20 or struct.unpack_from("<I", glb, 0)[0] != _MAGIC:
        raise ValueError("not a GLB file: it does not start with the magic 'glTF'")
    if struct.unpack_from("<I", glb, 16)[0] != _JSON_CHUNK:
        raise ValueError("not a GLB file: its first chunk is not JSON")
    (json_len,) = struct.unpack_from("<I", glb, 12)
    tree = json.loads(glb[20 : 20 + json_len])
    start = 20 + json_len
    if len(glb) < start + 8:
        return tree, b""
    (bin_len,) = struct.unpack_from("<I", glb, start)
    return tree, glb[start + 8 : start + 8 + bin_len]


def _pad(data: bytes, fill: bytes) -> bytes:
    return data + fill * (-len(data) % 4)


def write_glb(tree: dict, binary: bytes) -> bytes:
    """A GLB file of a glTF JSON tree and its binary buffer (the inverse of `read_glb`)."""
    content = _pad(json.dumps(tree, separators=(",", ":")).encode(), b" ")
    chunks = struct.pack("<II", len(content), _JSON_CHUNK) + content
    if binary:
        binary = _pad(binary, b"\0")
        chunks += struct.pack("<II", len(binary), _BIN_CHUNK) + binary
    return struct.pack("<III", _MAGIC, 2, 12 + len(chunks)) + chunks


def body_elements(model: mujoco.MjModel) -> list[dict[str, list[str]]]:
    """Per body: the labels of the joints that move it, its sites, and the actuators whose
    transmission targets the body, one of its joints or one of its sites (tendon and
    slider-crank actuators, whose target spans several bodies, belong to none)."""
    labels = Labels(model)
    out: list[dict[str, list[str]]] = [
        {"joints": [], "sites": [], "actuators": []} for _ in range(model.nbody)
    ]
    for j in range(model.njnt):
        out[int(model.jnt_bodyid[j])]["joints"].append(labels.joint(j)[0])
    for s in range(model.nsite):
        out[int(model.site_bodyid[s])]["sites"].append(labels.site(s)[0])
    body_of = {
        mujoco.mjtObj.mjOBJ_JOINT: model.jnt_bodyid,
        mujoco.mjtObj.mjOBJ_SITE: model.site_bodyid,
        mujoco.mjtObj.mjOBJ_BODY: np.arange(model.nbody),
    }
    for a in range(model.nu):
        trn_id, ref_id = (int(v) for v in model.actuator_trnid[a])
        obj = trn_obj(int(model.actuator_trntype[a]), ref_id)
        if obj in body_of and trn_id >= 0:
            out[int(body_of[obj][trn_id])]["actuators"].append(labels.actuator(a)[0])
    return out


_INTERNAL = re.compile(r"(body|geom)-(\d+)")


def label_names(glb: bytes, model: mujoco.MjModel) -> bytes:
    """``glb`` (as `export_glb` builds it, its nodes and materials named ``body-N``/``geom-N``)
    with those names replaced by the model's labels and the ``extras`` the module doc describes."""
    tree, binary = read_glb(glb)
    labels = Labels(model)
    elements = body_elements(model)
    for node in tree.get("nodes", []):
        if "matrix" in node:
            # float32's 7 significant digits, the vertices' own precision: half the JSON's bytes
            node["matrix"] = [float(f"{x:.7g}") for x in node["matrix"]]
    for mesh in tree.get("meshes", []):
        if mesh.get("extras") == {}:
            del mesh["extras"]
    for item in [*tree.get("nodes", []), *tree.get("materials", [])]:
        found = _INTERNAL.fullmatch(str(item.get("name", "")))
        if found is None:
            continue
        kind, i = found.group(1), int(found.group(2))
        if kind == "body":
            item["name"] = labels.body(i)[0]
            if "pbrMetallicRoughness" not in item:  # a node, not a material
                item["extras"] = {"body": i, **elements[i]}
        else:
            item["name"] = labels.geom(i)[0]
            item["extras"] = {"geom": i, "body": int(model.geom_bodyid[i])}
    return write_glb(tree, binary)


def narrow_indices(glb: bytes) -> bytes:
    """``glb`` with its triangle indices stored as 16-bit integers where every index fits.

    trimesh writes indices as 32-bit integers, 12 of the about 19 bytes a triangle takes; glTF
    allows 16-bit ones (``componentType`` 5123), which every viewer reads, for any mesh of fewer
    than 65,536 vertices. Buffer views that anything but 32-bit index accessors read are kept.
    """
    tree, binary = read_glb(glb)
    views = tree.get("bufferViews", [])
    accessors = tree.get("accessors", [])
    indices: dict[int, list[dict]] = {}
    others: set[int] = {int(i["bufferView"]) for i in tree.get("images", []) if "bufferView" in i}
    for acc in accessors:
        if "bufferView" not in acc:
            continue
        view = int(acc["bufferView"])
        if acc.get("componentType") == _UINT32 and acc.get("type") == "SCALAR":
            indices.setdefault(view, []).append(acc)
        else:
            others.add(view)
    out, offset = [], 0
    for i, view in enumerate(views):
        start = int(view.get("byteOffset", 0))
        data = binary[start : start + int(view["byteLength"])]
        if i in indices and i not in others and all(not a.get("byteOffset") for a in indices[i]):
            values = np.frombuffer(data[: len(data) // 4 * 4], dtype="<u4")
            if values.size and int(values.max()) < 2**16:
                data = values.astype("<u2").tobytes()
                for acc in indices[i]:
                    acc["componentType"] = _UINT16
        view["byteOffset"], view["byteLength"] = offset, len(data)
        data = _pad(data, b"\0")
        out.append(data)
        offset += len(data)
    buffer = b"".join(out)
    if tree.get("buffers"):
        tree["buffers"][0]["byteLength"] = len(buffer)
    return write_glb(tree, buffer)


def export_glb(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    *,
    plane_scale: float = 1.5,
    face_budget: int = FACE_BUDGET,
) -> GlbExport:
    """The visible geoms at the state in ``data`` as GLB bytes.

    Args:
        model: the compiled model.
        data: its data after ``mj_forward`` (world poses of the geoms are read from it).
        plane_scale: half-size of a plane's quad, in radii of the other geoms (see module doc).
        face_budget: triangles the model's meshes keep together; more are decimated.

    Returns:
        ``GlbExport`` with the file bytes, the number of geoms written and the skipped ones, and
        the triangles before and after simplification.
    """
    groups = np.asarray(mujoco.MjvOption().geomgroup, dtype=bool)
    centre, radius = framing(model, data)
    plane_half = plane_scale * radius
    skipped: dict[str, int] = {}
    means: dict[int, np.ndarray] = {}
    drawn: list[tuple[int, tuple, np.ndarray]] = []
    for g in range(model.ngeom):
        group = int(model.geom_group[g])
        rgba = _rgba(model, g, means)
        key = None
        if not (0 <= group < len(groups) and groups[group]):
            reason = f"group {group} hidden by default"
        elif rgba[3] <= 0:
            reason = "transparent (alpha 0)"
        else:
            key = _shape_key(model, g, plane_half)
            reason = "" if key is not None else f"{_G(int(model.geom_type[g])).name} not exported"
        if key is None:
            skipped[reason] = skipped.get(reason, 0) + 1
            continue
        drawn.append((g, key, rgba))
    shapes = _shapes(model, [key for _, key, _ in drawn], face_budget)
    names = {key: f"shape_{i}" for i, key in enumerate(shapes)}
    scene = trimesh.Scene()
    for g, key, rgba in drawn:
        b = int(model.geom_bodyid[g])
        name = f"{names[key]}_{bytes(np.round(rgba * 255).astype(np.uint8)).hex()}_body{b}"
        if name not in scene.geometry:
            # a copy per colour and body; the exporter stores identical vertex and index data once
            mesh = trimesh.Trimesh(
                vertices=shapes[key].mesh.vertices, faces=shapes[key].mesh.faces, process=False
            )
            mesh.visual = trimesh.visual.TextureVisuals(material=_material(rgba, b))
            scene.geometry[name] = mesh
        if f"body-{b}" not in scene.graph.nodes:
            body_pose = _Z_UP_TO_Y_UP @ _body_pose(data, b)
            scene.graph.update(
                frame_from=scene.graph.base_frame, frame_to=f"body-{b}", matrix=body_pose
            )
        transform = np.linalg.inv(_body_pose(data, b)) @ _pose(model, data, g, centre, plane_half)
        transform[:3, :3] = transform[:3, :3] * _scale(model, g)
        scene.graph.update(
            frame_from=f"body-{b}",
            frame_to=f"geom-{g}",
            matrix=transform,
            geometry=name,
            geometry_flags={"visible": True},
        )
    buf = io.BytesIO()
    scene.export(file_obj=buf, file_type="glb", include_normals=False)
    return GlbExport(
        data=label_names(narrow_indices(buf.getvalue()), model),
        exported=len(drawn),
        skipped=skipped,
        faces_before=sum(s.faces_before for s in shapes.values()),
        faces_after=sum(len(s.mesh.faces) for s in shapes.values()),
        shapes=len(shapes),
        simplified=sum(s.simplified for s in shapes.values()),
    )
