"""The observation layout of a Gymnasium MuJoCo env, derived from the live env and verified.

For every index of ``env.unwrapped._get_obs()`` the layout says which ``MjData`` element feeds it
(``field`` and the flat, row-major ``element`` index into that array), the entity it belongs to,
the component, the transform (identity, sin, cos, clip, scale, difference) and the physical unit.
Nothing is typed in per env: the layout is found by probing.

How: Gymnasium's MuJoCo envs (v4, v5 and user subclasses alike) read ``MjData`` arrays inside
``_get_obs()`` without recomputing physics, so writing chosen numbers into ``MjData`` and calling
``_get_obs()`` shows which indices each element feeds and through what function.

1. Screening: every float ``MjData`` array whose first dimension is a model size that indexes
   entities (``nq``, ``nv``, ``nbody``, ``njnt``, ``ngeom``, ``nsite``, ``ntendon``, ``nu``, ``na``,
   ``nsensordata``, ``nmocap`` …; the list of fields and their sizes is MuJoCo's own,
   ``mujoco.introspect``) is filled with spread random values at three magnitudes; a field none of
   whose fillings changes the observation is not read.
2. Dependence: each element of a field that is read is set, alone, to three well-spread values
   (tiny nudges miss already-clipped entries), giving the set of elements each index depends on.
3. Fit: every element of every probed field is set at once, 42 times, to per-element shuffles
   of signed magnitudes from 0.003 to 1e8, and each index is fitted against the elements it
   depends on: one element through identity, clip (bounds read off the clipped values; a bound
   beyond ±1e8 is not seen, so such a clip reads as identity), scale, sin or cos; two elements
   through a difference. Elements that changed nothing alone vary too, so a product whose other
   factor happened to be 0 fits nothing. Anything else — an index that depends on nothing
   probed, on three or more elements, on two in another way, or that changes between two calls
   on the same data — is ``unattributed``, never guessed.

``MjData`` is restored exactly afterwards (``mj_copyData`` from a snapshot). `verify_layout`
rebuilds the observation from ``MjData`` with the layout alone on many random states and compares
it with the env's own ``_get_obs()``; `observation_report` refuses (`LayoutError`) a layout that
does not rebuild it.

MuJoCo facts the component names rest on (checked in ``tests/test_observation.py``): free-joint
``qpos`` is x, y, z, qw, qx, qy, qz; free-joint ``qvel`` is linear (world frame) then angular
(body frame); spatial vectors ``cvel``/``cacc``/``cfrc_int``/``cfrc_ext`` are rotation first
(ang/torque, then lin/force) while ``xfrc_applied`` is force first; ``cinert`` is I_xx, I_yy, I_zz,
I_xy, I_xz, I_yz, mass·com x, y, z, mass, about the subtree's centre of mass.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium
import mujoco
import numpy as np
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from mjinspect.errors import LayoutError
from mjinspect.naming import Labels
from mjinspect.report import Minus, ObservationReport, ObsRow, RolloutStats, Verification

__all__ = [
    "LayoutError",
    "derive_layout",
    "rebuild",
    "verify_layout",
    "mark_dead",
    "observation_report",
]

# --------------------------------------------------------------------------- MuJoCo semantics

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
class _Field:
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


def _catalogue(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[_Field, ...]:
    """The float ``MjData`` arrays of this model that hold numbers per entity, in MuJoCo's order."""
    fields = []
    for name, (size, width) in FIELD_SIZES.items():
        count = int(getattr(model, "nu" if size == "nactuator" else size, 0))
        array = getattr(data, name, None)
        if count == 0 or not isinstance(array, np.ndarray) or array.dtype != np.float64:
            continue
        if array.size != count * width or not array.flags.c_contiguous:
            continue
        fields.append(_Field(name, size, width, count))
    return tuple(fields)


def _flat(data: mujoco.MjData, name: str) -> np.ndarray:
    """A flat, writable view of ``data.<name>``."""
    return getattr(data, name).reshape(-1)


@dataclass(frozen=True)
class _Meaning:
    entity: str | None
    entity_type: str | None
    component: str
    unit: str


class _Semantics:
    """What one element of a probed field is: entity, component and unit, from the live model."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.labels = Labels(model)
        self.qpos_joint = np.full(model.nq, -1, dtype=int)
        for j in range(model.njnt):
            adr = int(model.jnt_qposadr[j])
            self.qpos_joint[adr : adr + _qpos_width(int(model.jnt_type[j]))] = j

    def of(self, field: _Field, element: int) -> _Meaning:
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
            return _Meaning(self.labels.body(body)[0], "body", component, unit)
        if size == "njnt":
            return _Meaning(self.labels.joint(row)[0], "joint", component, unit)
        if size == "ngeom":
            return _Meaning(self.labels.geom(row)[0], "geom", component, unit)
        if size == "nsite":
            return _Meaning(self.labels.site(row)[0], "site", component, unit)
        if size == "ncam":
            return _Meaning(self.labels.camera(row)[0], "camera", component, unit)
        if size == "nlight":
            return _Meaning(self.labels.light(row)[0], "light", component, unit)
        if size == "ntendon":
            quantity = {"ten_length": "position", "ten_velocity": "velocity"}.get(field.name)
            unit = self._tendon_unit(row, quantity) if quantity else "-"
            return _Meaning(self.labels.tendon(row)[0], "tendon", field.name[4:], unit)
        if size in ("nu", "nactuator", "nout", "na"):
            return self._actuator(field, row)
        return _Meaning(None, None, "value", "-")  # userdata: no entity

    def _qpos(self, q: int) -> _Meaning:
        m = self.model
        j = int(self.qpos_joint[q])
        label = self.labels.joint(j)[0]
        jtype = int(m.jnt_type[j])
        k = q - int(m.jnt_qposadr[j])
        if jtype == mujoco.mjtJoint.mjJNT_FREE:
            return _Meaning(label, "joint", (_XYZ + _QUAT)[k], "m" if k < 3 else "unitless")
        if jtype == mujoco.mjtJoint.mjJNT_BALL:
            return _Meaning(label, "joint", _QUAT[k], "unitless")
        if jtype == mujoco.mjtJoint.mjJNT_HINGE:
            return _Meaning(label, "joint", "angle", "rad")
        return _Meaning(label, "joint", "position", "m")

    def _dof(self, field: _Field, d: int, col: int) -> _Meaning:
        m = self.model
        j = int(m.dof_jntid[d])
        label = self.labels.joint(j)[0]
        if field.width > 1:  # cdof, cdof_dot: a spatial motion vector per dof
            components, units = VECTOR_FIELDS.get(field.name, (_MOTION, ("-",) * 6))
            return _Meaning(label, "joint", components[col], units[col])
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
            return _Meaning(label, "joint", component, "-")
        unit = (_ROTATIONAL if rotational else _TRANSLATIONAL)[kind]
        return _Meaning(label, "joint", component, unit)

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

    def _actuator(self, field: _Field, row: int) -> _Meaning:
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
        return _Meaning(self.labels.actuator(a)[0], "actuator", component, unit)

    def _sensor(self, i: int) -> _Meaning:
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
        return _Meaning(self.labels.sensor(s)[0], "sensor", component, unit)


def _qpos_width(jtype: int) -> int:
    return {int(mujoco.mjtJoint.mjJNT_FREE): 7, int(mujoco.mjtJoint.mjJNT_BALL): 4}.get(jtype, 1)


# --------------------------------------------------------------------------- probing

# Signed magnitudes every probed element takes once each (shuffled per element) in the fit.
_MAGNITUDES = np.array(
    [3e-3, 0.04, 0.15, 0.45, 0.8, 1.3, 2.2, 3.7, 6.0, 9.0, 14.0, 22.0, 45.0, 90.0, 230.0, 700.0]
    + [2.5e3, 1e4, 1e5, 1e6, 1e8]
)
_SIGNED = np.concatenate([_MAGNITUDES, -_MAGNITUDES])
_JITTER = 0.07
# Magnitude bands for screening and dependence: small, medium, large.
_BANDS = ((0.1, 0.6), (5.0, 50.0), (300.0, 3000.0))
_PROBE_SEED = 20240611  # the probes are part of the method, not of any experiment


def _mujoco_env(env: gymnasium.Env) -> MujocoEnv:
    unwrapped = getattr(env, "unwrapped", env)
    if not isinstance(unwrapped, MujocoEnv):
        raise LayoutError(
            f"env: expected a Gymnasium MujocoEnv underneath, got {type(unwrapped).__name__}"
        )
    if not callable(getattr(unwrapped, "_get_obs", None)):
        raise LayoutError(f"env: {type(unwrapped).__name__} has no _get_obs() to probe")
    return unwrapped


def _observer(get_obs: Callable[[], object]) -> Callable[[], np.ndarray]:
    def observe() -> np.ndarray:
        obs = np.asarray(get_obs())
        if obs.ndim != 1:
            raise LayoutError(f"_get_obs() returned shape {obs.shape}; expected a 1-D array")
        return obs.astype(np.float64)

    return observe


def _differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Elementwise ``a != b`` where two NaNs count as equal."""
    return (a != b) & ~(np.isnan(a) & np.isnan(b))


def _spread(rng: np.random.Generator, n: int, band: tuple[float, float]) -> np.ndarray:
    return rng.uniform(*band, n) * rng.choice((-1.0, 1.0), n)


def _rtol(dtype: np.dtype) -> float:
    return 16 * float(np.finfo(dtype).eps) if np.issubdtype(dtype, np.floating) else 1e-12


def _close(y: np.ndarray, x: np.ndarray, rtol: float, scale: np.ndarray | None = None) -> bool:
    ref = np.maximum(np.abs(x), np.abs(y)) if scale is None else scale
    return bool(np.all(np.abs(y - x) <= rtol * np.maximum(ref, 1.0)))


@dataclass(frozen=True)
class _Fit:
    transform: str
    clip: tuple[float, float] | None = None
    scale: float | None = None


def _shortest(value: float, fits: Callable[[float], bool]) -> float:
    """The shortest decimal near ``value`` that ``fits`` as well: float32 observations round
    a factor 0.25 or a bound 0.1 to 0.2499999851 or 0.1000000015, which is not what the env says."""
    if not math.isfinite(value):
        return value
    for digits in range(1, 18):
        short = float(f"{value:.{digits}g}")
        if fits(short):
            return short
    return value


def _fit_one(x: np.ndarray, y: np.ndarray, rtol: float) -> _Fit | None:
    """The transform ``y = f(x)`` over the probes ``(K,)``, or None if none of ours fits."""
    if _close(y, x, rtol):
        return _Fit("identity")
    inside = np.abs(y - x) <= rtol * np.maximum(np.abs(x), 1.0)
    if inside.sum() >= 2:
        above, below = ~inside & (x > y), ~inside & (x < y)
        hi = float(y[above].min()) if above.any() else math.inf
        lo = float(y[below].max()) if below.any() else -math.inf
        if lo < hi and _close(y, np.clip(x, lo, hi), rtol):
            lo = _shortest(lo, lambda v: _close(y, np.clip(x, v, hi), rtol))
            hi = _shortest(hi, lambda v: _close(y, np.clip(x, lo, v), rtol))
            return _Fit("clip", clip=(lo, hi))
    ratio = y[x != 0] / x[x != 0]
    if ratio.size:
        values, counts = np.unique(ratio, return_counts=True)
        factor = float(values[np.argmax(counts)])
        if factor != 0 and _close(y, factor * x, rtol):
            return _Fit("scale", scale=_shortest(factor, lambda v: _close(y, v * x, rtol)))
    for name, func in (("sin", np.sin), ("cos", np.cos)):
        if _close(y, func(x), rtol, scale=np.ones_like(x)):
            return _Fit(name)
    return None


def _fit_pair(xa: np.ndarray, xb: np.ndarray, y: np.ndarray, rtol: float) -> int:
    """+1 if ``y = xa - xb``, -1 if ``y = xb - xa``, 0 if neither."""
    scale = np.maximum(np.abs(xa), np.abs(xb))
    if _close(y, xa - xb, rtol, scale=scale):
        return 1
    if _close(y, xb - xa, rtol, scale=scale):
        return -1
    return 0


def _dependence(
    observe: Callable[[], np.ndarray],
    data: mujoco.MjData,
    fields: Sequence[_Field],
    base: np.ndarray,
    rng: np.random.Generator,
) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
    """Which probed elements each observation index depends on.

    Returns:
        ``elements``: the (field number, flat element) pairs that change the observation;
        ``depends``: bool array ``(nobs x len(elements))``;
        ``field_reads``: bool array ``(len(fields) x nobs)``, index read through the field at all.
    """
    field_reads = np.zeros((len(fields), base.size), dtype=bool)
    for fi, field in enumerate(fields):
        array = _flat(data, field.name)
        saved = array.copy()
        for band in _BANDS:
            array[:] = _spread(rng, array.size, band)
            field_reads[fi] |= _differs(observe(), base)
        array[:] = saved
    elements: list[tuple[int, int]] = []
    columns: list[np.ndarray] = []
    for fi in np.flatnonzero(field_reads.any(axis=1)):
        array = _flat(data, fields[fi].name)
        values = [_spread(rng, array.size, band) for band in _BANDS]
        for e in range(array.size):
            saved = array[e]
            column = np.zeros(base.size, dtype=bool)
            for v in values:
                array[e] = v[e]
                column |= _differs(observe(), base)
            array[e] = saved
            if column.any():
                elements.append((int(fi), e))
                columns.append(column)
    depends = np.stack(columns, axis=1) if columns else np.zeros((base.size, 0), dtype=bool)
    return elements, depends, field_reads


def _fit_probes(
    observe: Callable[[], np.ndarray],
    data: mujoco.MjData,
    fields: Sequence[_Field],
    elements: Sequence[tuple[int, int]],
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Set every element of every probed field at once to per-element shuffles of ``_SIGNED``.

    Elements that changed nothing alone vary too, so that an index such as ``qpos[2]·qpos[3]``,
    which shows no dependence on ``qpos[2]`` while ``qpos[3]`` is 0, fits no transform.

    Returns:
        ``x``: ``(len(elements) x K)`` the values ``elements`` took; ``y``: ``(K x nobs)`` the
        observations.
    """
    k = _SIGNED.size
    offsets = np.cumsum([0] + [f.count * f.width for f in fields])
    total = int(offsets[-1])
    order = np.argsort(rng.random((total, k)), axis=1)
    values = _SIGNED[order] * (1.0 + _JITTER * rng.random((total, k)))
    arrays = [_flat(data, f.name) for f in fields]
    saved = [a.copy() for a in arrays]
    ys = []
    for probe in range(k):
        for fi, array in enumerate(arrays):
            array[:] = values[offsets[fi] : offsets[fi + 1], probe]
        ys.append(observe())
    for array, old in zip(arrays, saved, strict=True):
        array[:] = old
    picks = np.array([offsets[fi] + e for fi, e in elements], dtype=int)
    return values[picks], np.stack(ys)


def _unattributed(index: int) -> ObsRow:
    return ObsRow(
        index=index,
        field=None,
        element=None,
        entity=None,
        entity_type=None,
        component=None,
        transform="unattributed",
        unit="-",
        dead=False,
    )


def derive_layout(env: gymnasium.Env) -> tuple[ObsRow, ...]:
    """Where every index of ``env``'s observation comes from, by probing ``MjData``.

    Args:
        env: a Gymnasium env whose ``unwrapped`` is a ``MujocoEnv`` (any version, kwargs, subclass).

    Returns:
        One `ObsRow` per index of ``env.unwrapped._get_obs()``, in index order, ``dead=False``.
        Indices that cannot be tied to one element (or a difference of two) are ``unattributed``.

    Raises:
        LayoutError: ``env`` is not a MujocoEnv, or its ``_get_obs()`` does not return a 1-D array.
    """
    unwrapped = _mujoco_env(env)
    model, data = unwrapped.model, unwrapped.data
    fields = _catalogue(model, data)
    observe = _observer(unwrapped._get_obs)
    rng = np.random.default_rng(_PROBE_SEED)
    snapshot = mujoco.MjData(model)
    mujoco.mj_copyData(snapshot, model, data)
    try:
        with np.errstate(all="ignore"):
            base = observe()
            rtol = _rtol(np.asarray(unwrapped._get_obs()).dtype)
            unstable = _differs(observe(), base)
            elements, depends, field_reads = _dependence(observe, data, fields, base, rng)
            x, y = _fit_probes(observe, data, fields, elements, rng)
    finally:
        mujoco.mj_copyData(data, model, snapshot)

    semantics = _Semantics(model)
    # A field whose filling changed index i although none of its elements did alone: the index
    # depends on that field jointly (a norm, a sum …), so no single element explains it.
    owner = np.zeros((len(elements), len(fields)), dtype=bool)
    owner[np.arange(len(elements)), [fi for fi, _ in elements]] = True
    hidden = (field_reads.T & ~(depends.astype(np.int64) @ owner.astype(np.int64) > 0)).any(axis=1)
    rows = []
    for i in range(base.size):
        picked = np.flatnonzero(depends[i])
        row = None
        if not unstable[i] and not hidden[i] and picked.size in (1, 2):
            row = _row(i, picked, elements, fields, semantics, x, y[:, i], rtol)
        rows.append(row or _unattributed(i))
    return tuple(rows)


def _row(
    index: int,
    picked: np.ndarray,
    elements: Sequence[tuple[int, int]],
    fields: Sequence[_Field],
    semantics: _Semantics,
    x: np.ndarray,
    y: np.ndarray,
    rtol: float,
) -> ObsRow | None:
    if picked.size == 1:
        (n,) = picked
        fit = _fit_one(x[n], y, rtol)
        if fit is None:
            return None
        fi, element = elements[n]
        meaning = semantics.of(fields[fi], element)
        return ObsRow(
            index=index,
            field=fields[fi].name,
            element=element,
            entity=meaning.entity,
            entity_type=meaning.entity_type,
            component=meaning.component,
            transform=fit.transform,
            unit="unitless" if fit.transform in ("sin", "cos") else meaning.unit,
            dead=False,
            clip=fit.clip,
            scale=fit.scale,
        )
    a, b = picked
    sign = _fit_pair(x[a], x[b], y, rtol)
    if sign == 0:
        return None
    plus, minus = (a, b) if sign > 0 else (b, a)
    (fp, ep), (fm, em) = elements[plus], elements[minus]
    meaning = semantics.of(fields[fp], ep)
    subtrahend = semantics.of(fields[fm], em)
    return ObsRow(
        index=index,
        field=fields[fp].name,
        element=ep,
        entity=meaning.entity,
        entity_type=meaning.entity_type,
        component=meaning.component,
        transform="difference",
        unit=meaning.unit,
        dead=False,
        minus=Minus(field=fields[fm].name, element=em, entity=subtrahend.entity or "-"),
    )


# --------------------------------------------------------------------------- rebuilding, checking


def rebuild(rows: Sequence[ObsRow], data: mujoco.MjData) -> np.ndarray:
    """The observation computed from ``data`` with the layout alone.

    Args:
        rows: a layout, one row per index (as from `derive_layout`).
        data: the ``MjData`` to read.

    Returns:
        Array ``(len(rows),)``; ``NaN`` at unattributed indices.
    """
    out = np.full(len(rows), np.nan)
    flats: dict[str, np.ndarray] = {}

    def read(field: str, element: int) -> float:
        if field not in flats:
            flats[field] = _flat(data, field)
        return float(flats[field][element])

    for row in rows:
        if row.transform == "unattributed" or row.field is None or row.element is None:
            continue
        value = read(row.field, row.element)
        if row.transform == "sin":
            value = math.sin(value)
        elif row.transform == "cos":
            value = math.cos(value)
        elif row.transform == "clip" and row.clip is not None:
            value = min(max(value, row.clip[0]), row.clip[1])
        elif row.transform == "scale" and row.scale is not None:
            value = row.scale * value
        elif row.transform == "difference" and row.minus is not None:
            value = value - read(row.minus.field, row.minus.element)
        elif row.transform != "identity":
            raise ValueError(f"rows: index {row.index} has an unknown transform {row.transform!r}")
        out[row.index] = value
    return out


def _random_state(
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
        array = _flat(data, name)
        array[:] = rng.normal(0.0, 1.0, array.size) * 10.0 ** rng.uniform(-2.0, 3.0, array.size)


def verify_layout(
    env: gymnasium.Env, rows: Sequence[ObsRow], *, states: int = 50, seed: int = 0
) -> Verification:
    """Rebuild the observation with ``rows`` on random states and compare with ``_get_obs()``.

    Even-numbered states are physically consistent (random ``qpos`` within joint ranges and
    normalized quaternions, random ``qvel``, ``ctrl``, ``act`` and time, then ``mj_forward`` and
    ``mj_rnePostConstraint``); odd-numbered ones also overwrite every field the layout reads with
    spread random numbers, which exercises clip bounds and transforms far from typical states.
    ``MjData`` is restored exactly afterwards.

    Args:
        env: the env the layout was derived from.
        rows: its layout.
        states: how many random states to check.
        seed: seeds the one generator that draws the states.

    Returns:
        `Verification` with the largest absolute error over attributed indices. ``ok`` iff the
        layout has one row per index and every error is ≤ 1e-9 (float64 observations) or
        ≤ 1e-9 + 4·eps32·|obs| (float32 observations, which round what they copy).
    """
    unwrapped = _mujoco_env(env)
    model, data = unwrapped.model, unwrapped.data
    observe = _observer(unwrapped._get_obs)
    rng = np.random.default_rng(seed)
    attributed = np.array([r.transform != "unattributed" for r in rows], dtype=bool)
    read = sorted(
        {r.field for r in rows if r.field} | {r.minus.field for r in rows if r.minus is not None}
    )
    snapshot = mujoco.MjData(model)
    mujoco.mj_copyData(snapshot, model, data)
    worst, ok = 0.0, True
    try:
        with np.errstate(all="ignore"):
            dtype = np.asarray(unwrapped._get_obs()).dtype
            rtol = 4 * float(np.finfo(np.float32).eps) if dtype == np.float32 else 0.0
            for s in range(states):
                _random_state(model, data, rng, overwrite=read if s % 2 else ())
                expected = observe()
                if expected.size != len(rows):
                    return Verification(states=s + 1, max_abs_error=math.inf, ok=False)
                got = rebuild(rows, data)
                diff = np.abs(got - expected)[attributed]
                same = (got == expected)[attributed]  # equal infinities
                diff = np.where(same | (np.isnan(got) & np.isnan(expected))[attributed], 0, diff)
                diff = np.where(np.isnan(diff), math.inf, diff)  # NaN where a number was due
                if diff.size:
                    worst = max(worst, float(np.max(diff)))
                    tol = 1e-9 + rtol * np.abs(expected[attributed])
                    ok = ok and bool(np.all(diff <= tol))
    finally:
        mujoco.mj_copyData(data, model, snapshot)
    return Verification(states=states, max_abs_error=worst, ok=ok)


def mark_dead(rows: Sequence[ObsRow], stats: RolloutStats) -> tuple[ObsRow, ...]:
    """Rows with ``dead=True`` where the index stayed constant over the rollout.

    Args:
        rows: a layout.
        stats: rollout statistics of the same env (``stats.min``/``stats.max`` per index).

    Raises:
        ValueError: ``stats`` has another number of indices than ``rows``.
    """
    if len(stats.min) != len(rows):
        raise ValueError(
            f"stats: covers {len(stats.min)} observation indices, the layout has {len(rows)}"
        )
    return tuple(
        dataclasses.replace(row, dead=bool(stats.min[row.index] == stats.max[row.index]))
        for row in rows
    )


def observation_report(
    env: gymnasium.Env,
    *,
    stats: RolloutStats | None = None,
    states: int = 50,
    seed: int = 0,
) -> ObservationReport:
    """Derive, verify and (given rollout ``stats``) mark dead the observation layout of ``env``.

    Raises:
        LayoutError: the layout does not rebuild the env's observation.
    """
    rows = derive_layout(env)
    verification = verify_layout(env, rows, states=states, seed=seed)
    if not verification.ok:
        raise LayoutError(
            f"rebuilding {len(rows)} indices from MjData missed the env's _get_obs() by up to "
            f"{verification.max_abs_error:.3g} over {verification.states} random states"
        )
    if stats is not None:
        rows = mark_dead(rows, stats)
    return ObservationReport(
        size=len(rows),
        rows=tuple(rows),
        verification=verification,
        unattributed=sum(r.transform == "unattributed" for r in rows),
        dead=sum(r.dead for r in rows),
    )
