"""Observation indices computed from ``MjData`` by a kinematic function, fitted on real states.

Some envs observe a quantity MuJoCo derives rather than an ``MjData`` element: a site's velocity
from its Jacobian times ``qvel`` (Gymnasium-Robotics' Fetch, scaled by the control timestep), the
Euler angles of a rotation matrix (Fetch's ``object_rot``), a position expressed in another
body's frame (dm_control's egocentric ``extremities``, ``to_target``), or a distance. Random
numbers written into ``MjData`` do not make such functions meaningful (a random ``xmat`` is no
rotation), so these candidates are computed on physically consistent random states (random
``qpos``/``qvel`` then ``mj_forward``) and each still unexplained index is compared with every
candidate, alone or as a difference of two, up to a scale (the env's ``dt``) fitted by least
squares (`sample_derived` lists every fit; formulas that coincide on these states are told apart
by ``mjinspect.introspect.observation.rivals``). ``verify`` then rebuilds every fitted index on
other states.

`Derivation` (in ``mjinspect.introspect.report``) names the quantity; `evaluate` computes it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mjinspect.introspect.labels import Labels
from mjinspect.introspect.numbers import shortest_decimal
from mjinspect.introspect.observation.fields import random_state
from mjinspect.introspect.report import Derivation, DerivationKind

__all__ = [
    "EULER_AXES",
    "QUAT_ORDERS",
    "Hit",
    "Sample",
    "Values",
    "candidates",
    "euler",
    "evaluate",
    "fit_derived",
    "matching",
    "quaternion",
    "round_scale",
    "sample_derived",
    "saturation",
    "values",
]

# Tait–Bryan conventions (s: static/extrinsic, r: rotating/intrinsic axes), as in
# transformations.py: (first axis, parity, frame).
EULER_AXES = {
    "sxyz": (0, 0, 0),
    "sxzy": (0, 1, 0),
    "syzx": (1, 0, 0),
    "syxz": (1, 1, 0),
    "szxy": (2, 0, 0),
    "szyx": (2, 1, 0),
    "rzyx": (0, 0, 1),
    "ryzx": (0, 1, 1),
    "rxzy": (1, 0, 1),
    "rzxy": (1, 1, 1),
    "ryxz": (2, 0, 1),
    "rxyz": (2, 1, 1),
}
_NEXT = (1, 2, 0, 1)
_POS = {"body": "xpos", "site": "site_xpos", "geom": "geom_xpos"}
_MAT = {"body": "xmat", "site": "site_xmat", "geom": "geom_xmat"}
_STATES = 16
_RTOL = 1e-7
_VEL_COMPONENTS = ("ang_x", "ang_y", "ang_z", "lin_x", "lin_y", "lin_z")
_SEED = 20240612


def euler(mat: np.ndarray, axes: str) -> np.ndarray:
    """Euler angles ``(…, 3)`` of rotation matrices ``(…, 3, 3)`` in a Tait–Bryan convention."""
    first, parity, frame = EULER_AXES[axes]
    i, j, k = first, _NEXT[first + parity], _NEXT[first - parity + 1]
    cy = np.sqrt(mat[..., i, i] ** 2 + mat[..., j, i] ** 2)
    regular = cy > 1e-12
    ax = np.where(
        regular,
        np.arctan2(mat[..., k, j], mat[..., k, k]),
        np.arctan2(-mat[..., j, k], mat[..., j, j]),
    )
    ay = np.arctan2(-mat[..., k, i], cy)
    az = np.where(regular, np.arctan2(mat[..., j, i], mat[..., i, i]), 0.0)
    if parity:
        ax, ay, az = -ax, -ay, -az
    if frame:
        ax, az = az, ax
    return np.stack([ax, ay, az], axis=-1)


# Quaternion conventions: scipy's ``Rotation.from_matrix(m).as_quat()`` (x, y, z, w; Meta-World
# uses it) and MuJoCo's ``mju_mat2Quat`` (w, x, y, z).
QUAT_ORDERS = ("xyzw", "wxyz")


def quaternion(mat: np.ndarray, order: str) -> np.ndarray:
    """Quaternions ``(…, 4)`` of rotation matrices ``(…, 3, 3)``.

    ``xyzw``: the branch on the largest of the diagonal and the trace, as scipy's
    ``from_matrix`` chooses it, so the sign is scipy's too. ``wxyz``: ``mju_mat2Quat``.
    """
    m = np.asarray(mat, dtype=np.float64)
    flat = m.reshape(-1, 3, 3)
    if order == "wxyz":
        out = np.empty((flat.shape[0], 4))
        for n, r in enumerate(flat):
            mujoco.mju_mat2Quat(out[n], r.reshape(-1))
        return out.reshape(m.shape[:-2] + (4,))
    rows = np.arange(flat.shape[0])
    diag = np.stack([flat[:, 0, 0], flat[:, 1, 1], flat[:, 2, 2]], axis=1)
    trace = diag.sum(axis=1)
    choice = np.argmax(np.concatenate([diag, trace[:, None]], axis=1), axis=1)
    q = np.empty((flat.shape[0], 4))
    on_trace = choice == 3
    q[on_trace] = np.stack(
        [
            flat[on_trace, 2, 1] - flat[on_trace, 1, 2],
            flat[on_trace, 0, 2] - flat[on_trace, 2, 0],
            flat[on_trace, 1, 0] - flat[on_trace, 0, 1],
            1 + trace[on_trace],
        ],
        axis=1,
    )
    n = rows[~on_trace]
    i = choice[~on_trace]
    j, k = (i + 1) % 3, (i + 2) % 3
    q[n, i] = 1 - trace[n] + 2 * flat[n, i, i]
    q[n, j] = flat[n, j, i] + flat[n, i, j]
    q[n, k] = flat[n, k, i] + flat[n, i, k]
    q[n, 3] = flat[n, k, j] - flat[n, j, k]
    q /= np.sqrt(np.sum(q * q, axis=1))[:, None]
    return q.reshape(m.shape[:-2] + (4,))


def _pos(data: mujoco.MjData, kind: str, obj: int) -> np.ndarray:
    return getattr(data, _POS[kind])[obj]


def _mat(data: mujoco.MjData, kind: str, obj: int) -> np.ndarray:
    return getattr(data, _MAT[kind])[obj].reshape(3, 3)


def _velocity(model: mujoco.MjModel, data: mujoco.MjData, kind: str, obj: int) -> np.ndarray:
    """(angular, linear) velocity of a body's origin or a site, world frame: its Jacobian times
    ``qvel`` (what ``mj_objectVelocity`` gives on a consistent state, read from ``qvel`` itself)."""
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    if kind == "site":
        mujoco.mj_jacSite(model, data, jacp, jacr, obj)
    else:
        mujoco.mj_jacBody(model, data, jacp, jacr, obj)
    return np.concatenate([jacr @ data.qvel, jacp @ data.qvel])


def evaluate(model: mujoco.MjModel, data: mujoco.MjData, d: Derivation) -> float:
    """The value of one derived quantity for the current ``MjData``."""
    if d.kind == DerivationKind.VELOCITY:
        return float(_velocity(model, data, d.obj_type, d.obj)[d.component])
    if d.kind == DerivationKind.EULER:
        return float(euler(_mat(data, d.obj_type, d.obj), d.axes or "sxyz")[d.component])
    if d.kind == DerivationKind.QUATERNION:
        return float(quaternion(_mat(data, d.obj_type, d.obj), d.axes or "wxyz")[d.component])
    assert d.ref_type is not None and d.ref is not None
    delta = _pos(data, d.obj_type, d.obj) - _pos(data, d.ref_type, d.ref)
    if d.kind == DerivationKind.RELATIVE:
        return float(delta @ _mat(data, d.ref_type, d.ref)[:, d.component])
    if d.kind == DerivationKind.DISTANCE:
        return float(math.sqrt(float(delta @ delta)))
    raise ValueError(f"unknown derivation {d.kind!r}")


def candidates(model: mujoco.MjModel, involved: Sequence[tuple[str, int]]) -> list[Derivation]:
    """Every quantity tried: the velocity and Euler angles of every body and site (and the Euler
    angles of every geom), and the relative position and distance between the involved
    entities (those whose ``MjData`` elements an index depends on)."""
    labels = Labels(model)
    name = {"body": labels.body, "site": labels.site, "geom": labels.geom}
    out: list[Derivation] = []
    # sites first: where a site sits on a body's origin both fit, and envs name sites for this
    for kind, count in (("site", model.nsite), ("body", model.nbody)):
        for obj in range(1 if kind == "body" else 0, count):
            label = name[kind](obj)[0]
            out += [Derivation(DerivationKind.VELOCITY, kind, obj, label, c) for c in range(6)]
    for kind, count in (("site", model.nsite), ("body", model.nbody), ("geom", model.ngeom)):
        for obj in range(1 if kind == "body" else 0, count):
            label = name[kind](obj)[0]
            for axes in EULER_AXES:
                out += [
                    Derivation(DerivationKind.EULER, kind, obj, label, c, axes=axes)
                    for c in range(3)
                ]
            for order in QUAT_ORDERS:
                out += [
                    Derivation(DerivationKind.QUATERNION, kind, obj, label, c, axes=order)
                    for c in range(4)
                ]
    seen = list(dict.fromkeys(involved))
    if not seen:  # nothing to go by (a field the env raised on, a saturated clip): all bodies
        out += [
            Derivation(
                DerivationKind.DISTANCE,
                "body",
                a,
                name["body"](a)[0],
                0,
                "body",
                r,
                name["body"](r)[0],
            )
            for a in range(1, model.nbody)
            for r in range(a + 1, model.nbody)
        ]
    for a_kind, a in seen:
        for r_kind, r in seen:
            if (a_kind, a) == (r_kind, r):
                continue
            a_label, r_label = name[a_kind](a)[0], name[r_kind](r)[0]
            common = {"ref_type": r_kind, "ref": r, "ref_label": r_label}
            out += [
                Derivation(DerivationKind.RELATIVE, a_kind, a, a_label, c, **common)
                for c in range(3)
            ]
            out.append(Derivation(DerivationKind.DISTANCE, a_kind, a, a_label, 0, **common))
    return out


def values(model: mujoco.MjModel, data: mujoco.MjData, cands: Sequence[Derivation]) -> np.ndarray:
    """All candidates for the current state (`Values` of ``cands``, once)."""
    return Values(cands)(model, data)


class Values:
    """The values of a fixed list of candidates, gathered per kind with numpy for any state."""

    def __init__(self, cands: Sequence[Derivation]) -> None:
        self.size = len(cands)
        groups: dict[tuple, tuple[list[int], list[int], list[int], list[int]]] = {}
        for n, d in enumerate(cands):
            if d.kind in (DerivationKind.RELATIVE, DerivationKind.DISTANCE):
                key: tuple = (d.kind, d.obj_type, d.ref_type)
            elif d.kind == DerivationKind.VELOCITY:
                key = (d.kind, d.obj_type)
            else:
                key = (d.kind, d.obj_type, d.axes)
            where, objs, comps, refs = groups.setdefault(key, ([], [], [], []))
            where.append(n)
            objs.append(d.obj)
            comps.append(d.component)
            refs.append(d.ref if d.ref is not None else 0)
        self.groups = {
            key: tuple(np.array(v, dtype=np.int64) for v in group) for key, group in groups.items()
        }

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        out = np.empty(self.size)
        for key, (where, objs, comps, refs) in self.groups.items():
            kind, obj_type = key[0], key[1]
            if kind in (DerivationKind.RELATIVE, DerivationKind.DISTANCE):
                ref_type = key[2]
                delta = getattr(data, _POS[obj_type])[objs] - getattr(data, _POS[ref_type])[refs]
                if kind == DerivationKind.DISTANCE:
                    out[where] = np.sqrt(np.sum(delta * delta, axis=1))
                else:
                    mats = getattr(data, _MAT[ref_type]).reshape(-1, 3, 3)[refs]
                    out[where] = np.einsum("ni,ni->n", delta, mats[np.arange(len(refs)), :, comps])
                continue
            unique, inverse = np.unique(objs, return_inverse=True)
            if kind == DerivationKind.VELOCITY:
                table = np.array([_velocity(model, data, obj_type, int(o)) for o in unique])
            else:
                mats = getattr(data, _MAT[obj_type]).reshape(-1, 3, 3)[unique]
                if kind == DerivationKind.EULER:
                    table = euler(mats, key[2] or "sxyz")
                else:
                    table = quaternion(mats, key[2] or "wxyz")
            out[where] = table[inverse, comps]
        return out


Hit = tuple[int, int | None, float, tuple[float, float] | None]
"""A candidate fit: (quantity, subtracted quantity or None, scale, clip bounds or None), the
quantities as positions in `Sample.cands`."""


@dataclass(frozen=True)
class Sample:
    """Derived candidates on physically consistent random states: ``y`` the observation at
    ``indices`` ``(states x indices)``, ``c`` every candidate's value ``(states x candidates)``,
    ``hits`` per index every fit that rebuilds it on all of them (the entities the index reads
    first, then in `candidates`' order)."""

    cands: list[Derivation]
    indices: list[int]
    y: np.ndarray
    c: np.ndarray
    hits: dict[int, list[Hit]]


def sample_derived(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    observe: Callable[[], np.ndarray],
    indices: Sequence[int],
    involved: dict[int, list[tuple[str, int]]],
) -> Sample | None:
    """Every fit of ``indices`` as ``scale · q`` or ``scale · (q1 − q2)`` for derived quantities,
    clipped where the index saturates, on physically consistent random states.

    Args:
        model, data: the physics (``data`` is overwritten: restore it afterwards).
        observe: reads the flattened observation.
        indices: the flat indices still unexplained.
        involved: per index, the (kind, id) entities whose elements it depends on.

    Returns:
        The `Sample`, or None when fewer than 6 states could be read (or no index was given).
    """
    if not indices:
        return None
    every = sorted({e for i in indices for e in involved.get(i, [])})
    cands = candidates(model, every)
    rng = np.random.default_rng(_SEED)
    ys, cs = [], []
    evaluate_all = Values(cands)
    for _ in range(_STATES):
        random_state(model, data, rng, overwrite=())
        try:
            obs = observe()
        except Exception:  # noqa: BLE001 - the env's code rejected this state
            continue
        ys.append(obs[list(indices)])
        cs.append(evaluate_all(model, data))
    if len(ys) < 6:
        return None
    y_all, c_all = np.array(ys), np.array(cs)
    finite = np.all(np.isfinite(c_all), axis=0)
    hits: dict[int, list[Hit]] = {}
    for col, index in enumerate(indices):
        y = y_all[:, col]
        if not np.all(np.isfinite(y)) or np.ptp(y) == 0:
            continue
        clip = saturation(y)
        # among equal candidates (a site on a body's frame), those whose elements the index reads
        reads = set(involved.get(index, ()))
        prefer = np.array([(d.obj_type, d.obj) in reads for d in cands], dtype=bool)
        found: list[Hit] = [(a, None, s, clip) for a, s in _singles(y, c_all, finite, clip)]
        if not found and clip is None:
            found = list(_pairs(y, c_all, cands, finite))
        if found:
            found.sort(key=lambda h: not prefer[h[0]])  # stable: the order of `candidates` kept
            hits[index] = found
    return Sample(cands, list(indices), y_all, c_all, hits)


def fit_derived(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    observe: Callable[[], np.ndarray],
    indices: Sequence[int],
    involved: dict[int, list[tuple[str, int]]],
) -> dict[int, tuple[Derivation, Derivation | None, float, tuple[float, float] | None]]:
    """Which of ``indices`` equal ``scale · q`` or ``scale · (q1 − q2)`` for derived quantities,
    clipped where the index saturates: the first fit of `sample_derived` (which states may not
    tell from its rivals; ``mjinspect.introspect.observation.rivals`` separates them).

    Returns:
        ``{index: (quantity, subtracted quantity or None, scale, clip bounds or None)}``.
    """
    sample = sample_derived(model, data, observe, indices, involved)
    if sample is None:
        return {}
    cands = sample.cands
    return {
        index: (cands[a], cands[b] if b is not None else None, scale, clip)
        for index, ((a, b, scale, clip), *_) in sample.hits.items()
    }


def saturation(y: np.ndarray) -> tuple[float, float] | None:
    """Clip bounds where ``y`` sits at its minimum or maximum on several states (Meta-World's
    ``clip(distance / 0.1, 0, 1)``), else None."""
    lo, hi = float(y.min()), float(y.max())
    at_lo, at_hi = int(np.sum(y == lo)), int(np.sum(y == hi))
    if at_lo < 2 and at_hi < 2:
        return None
    inside = int(np.sum((y > lo) & (y < hi)))
    if inside < 3:
        return None
    return (lo if at_lo >= 2 else -math.inf, hi if at_hi >= 2 else math.inf)


def _scale(y: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Least-squares scale of ``y ≈ s·c`` per column of ``c`` ``(N x M)``."""
    den = np.einsum("nm,nm->m", c, c)
    with np.errstate(all="ignore"):
        return np.where(den > 0, (c.T @ y) / den, 0.0)


def _ok(y: np.ndarray, fitted: np.ndarray) -> np.ndarray:
    ref = np.maximum(np.abs(y)[:, None], 1e-6)
    return np.all(np.abs(fitted - y[:, None]) <= _RTOL * ref + 1e-12, axis=0)


def matching(
    y: np.ndarray, c: np.ndarray, clip: tuple[float, float] | None
) -> tuple[np.ndarray, np.ndarray]:
    """Per column of ``c`` ``(N x M)``: whether ``y ≈ clip(s·c)`` on every row, and ``s``
    (fitted by least squares; with a clip, on the rows strictly inside its bounds)."""
    if clip is None:
        s = _scale(y, c)
        return _ok(y, c * s) & (s != 0), s
    inside = (y > clip[0]) & (y < clip[1])
    s = _scale(y[inside], c[inside])
    return _ok(y, np.clip(c * s, *clip)) & (s != 0), s


def _singles(
    y: np.ndarray, c: np.ndarray, finite: np.ndarray, clip: tuple[float, float] | None
) -> list[tuple[int, float]]:
    good, s = matching(y, c, clip)
    return [(int(n), round_scale(float(s[n]))) for n in np.flatnonzero(good & finite)]


def _pairs(
    y: np.ndarray, c: np.ndarray, cands: Sequence[Derivation], finite: np.ndarray
) -> list[Hit]:
    """``y ≈ s·(c_a − c_b)`` for two velocities of the same component (Fetch's object velocity
    relative to the gripper), of the first component that has any; a pair is listed once, in
    the first order found."""
    for component in range(6):
        cols = [
            n
            for n, d in enumerate(cands)
            if d.kind == DerivationKind.VELOCITY and d.component == component and finite[n]
        ]
        if len(cols) < 2:
            continue
        sub = c[:, cols]  # N x K
        diff = sub[:, :, None] - sub[:, None, :]  # N x K x K
        flat = diff.reshape(diff.shape[0], -1)
        s = _scale(y, flat)
        good = _ok(y, flat * s) & (s != 0)
        found: list[Hit] = []
        for hit in np.flatnonzero(good):
            a, b = divmod(int(hit), len(cols))
            if a != b and (cols[b], cols[a]) not in {(h[0], h[1]) for h in found}:
                found.append((cols[a], cols[b], round_scale(float(s[hit])), None))
        if found:
            return found
    return []


def round_scale(value: float) -> float:
    """A scale fitted by least squares, at the shortest decimal within 1e-12 (``dt`` = 0.04)."""
    return shortest_decimal(
        value, lambda short: abs(short - value) <= 1e-12 * max(abs(value), 1.0), max_digits=15
    )


def component_name(d: Derivation) -> str:
    """``lin_x``, ``roll (rxyz)``, ``x in torso``, ``distance``."""
    if d.kind == DerivationKind.VELOCITY:
        return _VEL_COMPONENTS[d.component]
    if d.kind == DerivationKind.EULER:
        return f"{'xyz'[d.component]} angle ({d.axes})"
    if d.kind == DerivationKind.QUATERNION:
        return f"q{(d.axes or 'wxyz')[d.component]} ({d.axes})"
    if d.kind == DerivationKind.RELATIVE:
        return f"{'xyz'[d.component]} in the frame of {d.ref_label}"
    return f"distance to {d.ref_label}"


def unit(d: Derivation) -> str:
    """The unit of the quantity ``d`` itself (m/s, rad, unitless, m); a row's unit, which also
    reads its scale, is `mjinspect.introspect.observation.units.finalize`'s."""
    if d.kind == DerivationKind.VELOCITY:
        return "rad/s" if d.component < 3 else "m/s"
    if d.kind == DerivationKind.EULER:
        return "rad"
    if d.kind == DerivationKind.QUATERNION:
        return "unitless"
    return "m"
