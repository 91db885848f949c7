"""The ``MjData`` field catalogue: which arrays hold numbers per entity, and what each number is.

`catalogue` lists the float ``MjData`` arrays of a model whose first dimension is a model size
that indexes entities (``nq``, ``nv``, ``nbody``, ``njnt``, ``ngeom``, ``nsite``, ``ntendon``,
``nu``, ``na``, ``nsensordata``, ``nmocap`` …); the list of fields and their sizes is MuJoCo's own,
``mujoco.introspect``. `Semantics` says what one element of such an array is, from the live model:
the entity (joint, body, geom, site, camera, light, tendon, actuator, sensor), the component
(``x``, ``qw``, ``torque_x``, ``angular velocity`` …) and the physical unit.

MuJoCo facts the component names rest on (checked in ``tests/test_observation_fields.py``):
free-joint ``qpos`` is x, y, z, qw, qx, qy, qz; free-joint ``qvel`` is linear (world frame) then
angular (body frame); spatial vectors ``cvel``/``cacc``/``cfrc_int``/``cfrc_ext`` are rotation
first (ang/torque, then lin/force) while ``xfrc_applied`` is force first; ``cinert`` is I_xx, I_yy,
I_zz, I_xy, I_xz, I_yz, mass·com x, y, z, mass, about the subtree's centre of mass.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mjinspect.introspect.labels import Labels

__all__ = [
    "FIELD_SIZES",
    "entity_kind",
    "random_state",
    "VECTOR_FIELDS",
    "Field",
    "Meaning",
    "Semantics",
    "catalogue",
    "flat",
]

# Model sizes whose entries are entities mjinspect can name; "nactuator" is MuJoCo's alias of nu.
_ENTITY_SIZES = (
    "nq",
    "nv",
    "nbody",
    "njnt",
    "ngeom",
    "nsite",
    "ncam",
    "nlight",
    "ntendon",
    "nu",
    "nactuator",
    "nout",
    "na",
    "nsensordata",
    "nmocap",
    "nuserdata",
)

_XYZ = ("x", "y", "z")
_QUAT = ("qw", "qx", "qy", "qz")
_MAT = tuple(f"r{i}{j}" for i in range(3) for j in range(3))
_MOTION = ("ang_x", "ang_y", "ang_z", "lin_x", "lin_y", "lin_z")
_FORCE = ("torque_x", "torque_y", "torque_z", "force_x", "force_y", "force_z")
_INERTIA = ("I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz", "mcom_x", "mcom_y", "mcom_z", "mass")
_INERTIA_UNITS = ("kg·m²",) * 6 + ("kg·m",) * 3 + ("kg",)

# Fields with several numbers per entity: their components (MuJoCo's order) and units. Public:
# ``render.explain`` names a flat element by it (``cfrc_ext[1].torque_x``).
VECTOR_FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    **{
        f: (_XYZ, ("m",) * 3)
        for f in (
            "xpos",
            "xipos",
            "subtree_com",
            "xanchor",
            "geom_xpos",
            "site_xpos",
            "cam_xpos",
            "light_xpos",
            "mocap_pos",
        )
    },
    **{f: (_XYZ, ("unitless",) * 3) for f in ("xaxis", "light_xdir")},
    **{
        f: (_QUAT, ("unitless",) * 4)
        for f in ("xquat", "xiquat", "geom_xquat", "site_xquat", "mocap_quat")
    },
    **{
        f: (_MAT, ("unitless",) * 9)
        for f in ("xmat", "ximat", "geom_xmat", "site_xmat", "cam_xmat")
    },
    "cvel": (_MOTION, ("rad/s",) * 3 + ("m/s",) * 3),
    "cacc": (_MOTION, ("rad/s²",) * 3 + ("m/s²",) * 3),
    "cfrc_int": (_FORCE, ("N·m",) * 3 + ("N",) * 3),
    "cfrc_ext": (_FORCE, ("N·m",) * 3 + ("N",) * 3),
    "xfrc_applied": (_FORCE[3:] + _FORCE[:3], ("N",) * 3 + ("N·m",) * 3),
    "cinert": (_INERTIA, _INERTIA_UNITS),
    "crb": (_INERTIA, _INERTIA_UNITS),
    "subtree_linvel": (_XYZ, ("m/s",) * 3),
    "subtree_angmom": (_XYZ, ("kg·m²/s",) * 3),
    "cdof": (_MOTION, ("-",) * 6),
    "cdof_dot": (_MOTION, ("-",) * 6),
}

# Per-dof fields: which physical quantity the dof's number is.
_DOF_KIND = {
    "qvel": "velocity",
    "qacc": "acceleration",
    "qacc_smooth": "acceleration",
    "qacc_warmstart": "acceleration",
}

# Sensor units that do not depend on the sensed object (mjtSensor name without mjSENS_).
_SENSOR_UNITS = {
    "touch": "N",
    "accelerometer": "m/s²",
    "velocimeter": "m/s",
    "gyro": "rad/s",
    "force": "N",
    "torque": "N·m",
    "rangefinder": "m",
    "framepos": "m",
    "framequat": "unitless",
    "framexaxis": "unitless",
    "frameyaxis": "unitless",
    "framezaxis": "unitless",
    "framelinvel": "m/s",
    "frameangvel": "rad/s",
    "framelinacc": "m/s²",
    "frameangacc": "rad/s²",
    "subtreecom": "m",
    "subtreelinvel": "m/s",
    "subtreeangmom": "kg·m²/s",
    "ballquat": "unitless",
    "ballangvel": "rad/s",
    "geomdist": "m",
    "geomfromto": "m",
    "geomnormal": "unitless",
    "clock": "s",
    "e_potential": "J",
    "e_kinetic": "J",
}
# Sensors on a joint, tendon or actuator: the quantity, whose unit follows the object.
_SENSOR_QUANTITY = {
    "jointpos": "position",
    "jointvel": "velocity",
    "jointactfrc": "force",
    "jointlimitpos": "position",
    "jointlimitvel": "velocity",
    "jointlimitfrc": "force",
    "tendonpos": "position",
    "tendonvel": "velocity",
    "tendonactfrc": "force",
    "tendonlimitpos": "position",
    "tendonlimitvel": "velocity",
    "tendonlimitfrc": "force",
    "actuatorpos": "position",
    "actuatorvel": "velocity",
    "actuatorfrc": "force",
}
_ACTUATOR_QUANTITY = {
    "actuator_length": "position",
    "actuator_velocity": "velocity",
    "actuator_force": "force",
}
# Sizes whose row r is entity r of one kind, with nothing more to work out; the kind is also the
# name of the `Labels` method that labels it.
_ONE_ENTITY_PER_ROW = {
    "njnt": "joint",
    "ngeom": "geom",
    "nsite": "site",
    "ncam": "camera",
    "nlight": "light",
}
# The kind of entity each row of a field of that size belongs to (`entity_kind`).
_KIND_OF_SIZE = {
    **_ONE_ENTITY_PER_ROW,
    "nq": "joint",
    "nv": "joint",
    "nbody": "body",
    "nmocap": "body",
    "ntendon": "tendon",
    "nu": "actuator",
    "nactuator": "actuator",
    "nsensordata": "sensor",
}
# What a hinge's or a slide's one number is called, per quantity.
_HINGE_COMPONENT = {
    "velocity": "angular velocity",
    "acceleration": "angular acceleration",
    "force": "torque",
}
_SLIDE_COMPONENT = {"velocity": "velocity", "acceleration": "acceleration", "force": "force"}
_ROTATIONAL = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s²", "force": "N·m"}
_TRANSLATIONAL = {"position": "m", "velocity": "m/s", "acceleration": "m/s²", "force": "N"}


@dataclass(frozen=True)
class Field:
    """One probed ``MjData`` array: ``count`` entities of ``width`` numbers, C order."""

    name: str
    size: str  # MuJoCo's size name of the first dimension
    width: int
    count: int


def _introspected_fields() -> dict[str, tuple[str, int]]:
    """MjData array name -> (size name of its first dimension, numbers per entity), from MuJoCo."""
    try:
        from mujoco.introspect import mjxmacro
    except ImportError:  # older mujoco: no introspection tables, so no fields to probe by name
        return {}
    out: dict[str, tuple[str, int]] = {}
    for name, (size, width) in mjxmacro.MJDATA.items():
        if size in _ENTITY_SIZES and width.isdigit():
            out[name] = (size, int(width))
    return out


# Public: ``render.explain`` needs each field's numbers per entity to turn a flat element into
# an entity index, and a row does not carry it.
FIELD_SIZES = _introspected_fields()


def entity_kind(field: str) -> str | None:
    """The kind of entity (body, joint, site, sensor …) an element of ``MjData.<field>`` belongs
    to, as `Semantics` names it; None for a field without entities or not in the catalogue."""
    size = FIELD_SIZES.get(field, (None, 0))[0]
    return _KIND_OF_SIZE.get(size) if size is not None else None


def catalogue(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[Field, ...]:
    """The float ``MjData`` arrays of this model that hold numbers per entity, in MuJoCo's order.

    Args:
        model: the compiled model, whose sizes say how many entities each field has.
        data: its ``MjData``; an array this model has no entities for, or one that is not
            float64 and C-contiguous, is left out.

    Returns:
        One `Field` per array that probing can write into element by element.
    """
    fields = []
    for name, (size, width) in FIELD_SIZES.items():
        count = int(getattr(model, "nu" if size == "nactuator" else size, 0))
        array = getattr(data, name, None)
        if count == 0 or not isinstance(array, np.ndarray) or array.dtype != np.float64:
            continue
        if array.size != count * width or not array.flags.c_contiguous:
            continue
        fields.append(Field(name, size, width, count))
    return tuple(fields)


def flat(data: mujoco.MjData, name: str) -> np.ndarray:
    """A flat, writable view of ``data.<name>``: writing into it writes into ``MjData``.

    Args:
        data: the ``MjData``.
        name: a field of the `catalogue`.

    Returns:
        ``data.<name>`` reshaped to 1-D, indexed by a row's ``element``.
    """
    return getattr(data, name).reshape(-1)


@dataclass(frozen=True)
class Meaning:
    """What one element of an ``MjData`` field is; ``entity`` is a label from `Labels`."""

    entity: str | None
    entity_type: str | None
    component: str
    unit: str


class Semantics:
    """What one element of a probed field is: entity, component and unit, from the live model."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.labels = Labels(model)
        self.qpos_joint = np.full(model.nq, -1, dtype=int)
        for j in range(model.njnt):
            adr = int(model.jnt_qposadr[j])
            self.qpos_joint[adr : adr + _qpos_width(int(model.jnt_type[j]))] = j

    def of(self, field: Field, element: int) -> Meaning:
        """The entity, component and unit of one element of a field.

        Args:
            field: a field of this model's `catalogue`.
            element: the flat, row-major index into ``data.<field.name>``.

        Returns:
            Its `Meaning`; ``entity`` and ``entity_type`` are None for ``userdata``.
        """
        m = self.model
        row, col = divmod(element, field.width)
        size = field.size
        if field.name == "qpos":
            return self._qpos(element)
        if size == "nv":
            return self._dof(field, row, col)
        if size == "nsensordata":
            return self._sensor(element)
        if field.name in VECTOR_FIELDS:
            components, units = VECTOR_FIELDS[field.name]
            component, unit = components[col], units[col]
        elif field.width == 1:
            component, unit = field.name.split("_")[-1], "-"
        else:
            component, unit = f"c{col}", "-"
        if size in ("nbody", "nmocap"):
            body = row if size == "nbody" else int(np.flatnonzero(m.body_mocapid == row)[0])
            return Meaning(self.labels.body(body)[0], "body", component, unit)
        if size in _ONE_ENTITY_PER_ROW:
            kind = _ONE_ENTITY_PER_ROW[size]
            return Meaning(getattr(self.labels, kind)(row)[0], kind, component, unit)
        if size == "ntendon":
            quantity = {"ten_length": "position", "ten_velocity": "velocity"}.get(field.name)
            unit = self._tendon_unit(row, quantity) if quantity else "-"
            return Meaning(self.labels.tendon(row)[0], "tendon", field.name[4:], unit)
        if size in ("nu", "nactuator", "nout", "na"):
            return self._actuator(field, row)
        return Meaning(None, None, "value", "-")  # userdata: no entity

    def _qpos(self, q: int) -> Meaning:
        m = self.model
        j = int(self.qpos_joint[q])
        label = self.labels.joint(j)[0]
        jtype = int(m.jnt_type[j])
        k = q - int(m.jnt_qposadr[j])
        if jtype == mujoco.mjtJoint.mjJNT_FREE:
            return Meaning(label, "joint", (_XYZ + _QUAT)[k], "m" if k < 3 else "unitless")
        if jtype == mujoco.mjtJoint.mjJNT_BALL:
            return Meaning(label, "joint", _QUAT[k], "unitless")
        if jtype == mujoco.mjtJoint.mjJNT_HINGE:
            return Meaning(label, "joint", "angle", "rad")
        return Meaning(label, "joint", "position", "m")

    def _dof(self, field: Field, d: int, col: int) -> Meaning:
        m = self.model
        j = int(m.dof_jntid[d])
        label = self.labels.joint(j)[0]
        if field.width > 1:  # cdof, cdof_dot: a spatial motion vector per dof
            components, units = VECTOR_FIELDS.get(field.name, (_MOTION, ("-",) * 6))
            return Meaning(label, "joint", components[col], units[col])
        kind = _DOF_KIND.get(field.name, "force" if field.name.startswith("qfrc_") else None)
        jtype = int(m.jnt_type[j])
        k = d - int(m.jnt_dofadr[j])
        rotational = jtype == mujoco.mjtJoint.mjJNT_BALL or (
            jtype == mujoco.mjtJoint.mjJNT_FREE and k >= 3
        )
        if jtype in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
            prefix = ("torque" if rotational else "force") if kind == "force" else None
            component = f"{prefix or ('ang' if rotational else 'lin')}_{'xyz'[k % 3]}"
        else:
            rotational = jtype == mujoco.mjtJoint.mjJNT_HINGE
            names = _HINGE_COMPONENT if rotational else _SLIDE_COMPONENT
            component = names.get(kind or "", field.name)
        if kind is None:
            return Meaning(label, "joint", component, "-")
        unit = (_ROTATIONAL if rotational else _TRANSLATIONAL)[kind]
        return Meaning(label, "joint", component, unit)

    def _joint_unit(self, j: int, quantity: str) -> str:
        jtype = int(self.model.jnt_type[j])
        if jtype == mujoco.mjtJoint.mjJNT_HINGE:
            return _ROTATIONAL[quantity]
        if jtype == mujoco.mjtJoint.mjJNT_SLIDE:
            return _TRANSLATIONAL[quantity]
        return "-"

    def _tendon_unit(self, t: int, quantity: str) -> str:
        m = self.model
        adr, num = int(m.tendon_adr[t]), int(m.tendon_num[t])
        types = m.wrap_type[adr : adr + num]
        if not np.all(types == mujoco.mjtWrap.mjWRAP_JOINT):
            return _TRANSLATIONAL[quantity]  # a spatial tendon: a length in metres
        units = {self._joint_unit(int(j), quantity) for j in m.wrap_objid[adr : adr + num]}
        return units.pop() if len(units) == 1 else "-"

    def _actuator_unit(self, a: int, quantity: str) -> str:
        m = self.model
        trn = int(m.actuator_trntype[a])
        target = int(m.actuator_trnid[a, 0])
        if trn in (mujoco.mjtTrn.mjTRN_JOINT, mujoco.mjtTrn.mjTRN_JOINTINPARENT):
            return self._joint_unit(target, quantity)
        if trn == mujoco.mjtTrn.mjTRN_TENDON:
            return self._tendon_unit(target, quantity)
        return "-"

    def _actuator(self, field: Field, row: int) -> Meaning:
        m = self.model
        if field.size in ("na", "nout"):
            adr, num = (
                (m.actuator_actadr, m.actuator_actnum)
                if field.size == "na"
                else (m.actuator_outadr, m.actuator_outnum)
            )
            a = int(np.flatnonzero((adr <= row) & (row < adr + num))[0])
        else:
            a = row
        quantity = _ACTUATOR_QUANTITY.get(field.name)
        unit = self._actuator_unit(a, quantity) if quantity else "-"
        component = field.name.removeprefix("actuator_")
        return Meaning(self.labels.actuator(a)[0], "actuator", component, unit)

    def _sensor(self, i: int) -> Meaning:
        m = self.model
        s = int(np.flatnonzero((m.sensor_adr <= i) & (i < m.sensor_adr + m.sensor_dim))[0])
        k = i - int(m.sensor_adr[s])
        dim = int(m.sensor_dim[s])
        kind = mujoco.mjtSensor(int(m.sensor_type[s])).name.removeprefix("mjSENS_").lower()
        if kind in ("framequat", "ballquat"):
            component = _QUAT[k]
        elif dim == 3:
            component = _XYZ[k]
        elif dim == 1:
            component = kind
        else:
            component = f"{kind}_{k}"
        unit = _SENSOR_UNITS.get(kind, "-")
        quantity = _SENSOR_QUANTITY.get(kind)
        if quantity is not None:
            obj = int(m.sensor_objid[s])
            if kind.startswith("joint"):
                unit = self._joint_unit(obj, quantity)
            elif kind.startswith("tendon"):
                unit = self._tendon_unit(obj, quantity)
            else:
                unit = self._actuator_unit(obj, quantity)
        return Meaning(self.labels.sensor(s)[0], "sensor", component, unit)


def _qpos_width(jtype: int) -> int:
    return {int(mujoco.mjtJoint.mjJNT_FREE): 7, int(mujoco.mjtJoint.mjJNT_BALL): 4}.get(jtype, 1)


def random_state(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    rng: np.random.Generator,
    *,
    overwrite: Sequence[str],
) -> None:
    """A random, physically consistent state; then ``overwrite`` fields get random numbers."""
    qpos = model.qpos0.copy()
    for j in range(model.njnt):
        adr = int(model.jnt_qposadr[j])
        jtype = int(model.jnt_type[j])
        if jtype == mujoco.mjtJoint.mjJNT_FREE:
            qpos[adr : adr + 3] += rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            qpos[adr + 3 : adr + 7] = quat / np.linalg.norm(quat)
        elif jtype == mujoco.mjtJoint.mjJNT_BALL:
            quat = rng.normal(size=4)
            qpos[adr : adr + 4] = quat / np.linalg.norm(quat)
        elif model.jnt_limited[j]:
            qpos[adr] = rng.uniform(*model.jnt_range[j])
        elif jtype == mujoco.mjtJoint.mjJNT_HINGE:
            qpos[adr] = rng.uniform(-math.pi, math.pi)
        else:
            qpos[adr] += rng.uniform(-1.0, 1.0)
    data.qpos[:] = qpos
    data.qvel[:] = rng.normal(0.0, 8.0, model.nv)
    low, high = model.actuator_ctrlrange.T
    limited = model.actuator_ctrllimited.astype(bool)
    data.ctrl[:] = np.where(limited, rng.uniform(low, high), rng.normal(0.0, 1.0, model.nu))
    if model.na:
        data.act[:] = rng.uniform(-1.0, 1.0, model.na)
    data.time = float(rng.uniform(0.0, 10.0))
    mujoco.mj_forward(model, data)
    mujoco.mj_rnePostConstraint(model, data)  # cacc, cfrc_int, cfrc_ext
    for name in overwrite:
        array = flat(data, name)
        array[:] = rng.normal(0.0, 1.0, array.size) * 10.0 ** rng.uniform(-2.0, 3.0, array.size)
