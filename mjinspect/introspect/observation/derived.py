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
    out = np.empty((flat.shape[0], 4))
    for n, r in enumerate(flat):
        if order == "wxyz":
            q = np.zeros(4)
            mujoco.mju_mat2Quat(q, r.reshape(-1))
            out[n] = q
            continue
        decision = np.array([r[0, 0], r[1, 1], r[2, 2], r[0, 0] + r[1, 1] + r[2, 2]])
        choice = int(np.argmax(decision))
        q = np.empty(4)
        if choice != 3:
            i, j, k = choice, (choice + 1) % 3, (choice + 2) % 3
            q[i] = 1 - decision[3] + 2 * r[i, i]
            q[j] = r[j, i] + r[i, j]
            q[k] = r[k, i] + r[i, k]
            q[3] = r[k, j] - r[j, k]
        else:
            q[:] = r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1], 1 + decision[3]
        out[n] = q / np.linalg.norm(q)
    return out.reshape(m.shape[:-2] + (4,))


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
    """All candidates for the current state, vectorized per kind."""
    out = np.empty(len(cands))
    vel_cache: dict[tuple[str, int], np.ndarray] = {}
    euler_cache: dict[tuple[str, str], np.ndarray] = {}
    quat_cache: dict[tuple[str, str], np.ndarray] = {}
    for n, d in enumerate(cands):
        if d.kind == DerivationKind.VELOCITY:
            key = (d.obj_type, d.obj)
            if key not in vel_cache:
                vel_cache[key] = _velocity(model, data, d.obj_type, d.obj)
            out[n] = vel_cache[key][d.component]
        elif d.kind == DerivationKind.EULER:
            key2 = (d.obj_type, d.axes or "sxyz")
            if key2 not in euler_cache:
                mats = getattr(data, _MAT[d.obj_type]).reshape(-1, 3, 3)
                euler_cache[key2] = euler(mats, d.axes or "sxyz")
            out[n] = euler_cache[key2][d.obj, d.component]
        elif d.kind == DerivationKind.QUATERNION:
            key3 = (d.obj_type, d.axes or "wxyz")
            if key3 not in quat_cache:
                mats = getattr(data, _MAT[d.obj_type]).reshape(-1, 3, 3)
                quat_cache[key3] = quaternion(mats, d.axes or "wxyz")
            out[n] = quat_cache[key3][d.obj, d.component]
        else:
            out[n] = evaluate(model, data, d)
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
    for _ in range(_STATES):
        random_state(model, data, rng, overwrite=())
        try:
            obs = observe()
        except Exception:  # noqa: BLE001 - the env's code rejected this state
            continue
        ys.append(obs[list(indices)])
        cs.append(values(model, data, cands))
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
    if d.kind == DerivationKind.VELOCITY:
        return "rad/s" if d.component < 3 else "m/s"
    if d.kind == DerivationKind.EULER:
        return "rad"
    if d.kind == DerivationKind.QUATERNION:
        return "unitless"
    return "m"
