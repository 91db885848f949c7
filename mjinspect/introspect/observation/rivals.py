"""Derived fits told apart from their rivals on states that break coincidences: `fit_separated`.

On physically consistent states two formulas can agree that are different functions of
``MjData``: Meta-World's claws slide symmetrically, so the distance between them equals the
component of one in the other's frame (× −1) on every such state, and a body, its site and its
geom can share a frame. `derived.sample_derived` lists every fit of an index on those states;
this module then builds, for every entity those fits read, states that move it alone:

- shifted by a random displacement at three magnitudes, the largest far beyond the model's
  extent (which pushes a scaled value past any clip bound);
- turned to a random rotation, and to two wide turns about opposite axes (which rotates a frame
  positions are expressed in, and separates the sign conventions of quaternions);
- both.

Only that entity's arrays are written (a body's ``xpos``, ``xipos``, ``xmat``, ``ximat`` and
``xquat``; a site's ``site_xpos`` and ``site_xmat``; a geom's ``geom_xpos`` and ``geom_xmat``),
consistently with each other, on top of a physical state. The env's code reads the same arrays
the formulas do, so its observation follows the formula it computes. Every fit is refitted (scale
and clip bounds) on the physical and the breaking states together and the ones that still
rebuild the index survive. Survivors that are one function (a distance either way round, the
angular velocity of two frames of one body) count once; the row's note says which state refuted
the rivals. Where rivals survive everything, the index is left unattributed, naming them. Where
none does, the env reads an entity no candidate combines (a geom's position in another body's
frame): if every rival names one quantity of the same bodies, the first is kept, its note saying
that it holds on physical states only; otherwise the index is left unattributed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mjinspect.introspect.observation.derived import (
    EULER_AXES,
    Hit,
    Sample,
    Values,
    component_name,
    matching,
    round_scale,
    sample_derived,
    saturation,
)
from mjinspect.introspect.observation.derived import unit as derived_unit
from mjinspect.introspect.observation.fields import random_state
from mjinspect.introspect.report import Derivation, DerivationKind

__all__ = ["Separated", "fit_separated", "formula"]

_SEED = 20240613
_SHIFTS = (0.05, 0.5, 5.0)  # × the model's extent
_RTOL = 1e-7


@dataclass(frozen=True)
class Separated:
    """What `fit_separated` found for one index: the quantity (None: left unattributed), the
    subtracted quantity, the scale, the clip bounds, the unit, and a note saying how rivals were
    refuted (or why none was kept)."""

    quantity: Derivation | None
    minus: Derivation | None
    scale: float
    clip: tuple[float, float] | None
    unit: str
    note: str | None


@dataclass(frozen=True)
class _Move:
    """One coincidence-breaking state: which entity moved alone, and how (in words)."""

    kind: str
    obj: int
    label: str
    how: str  # "shifting", "rotating", "turning", "shifting and rotating"


def fit_separated(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    observe: Callable[[], np.ndarray],
    indices: Sequence[int],
    involved: dict[int, list[tuple[str, int]]],
) -> dict[int, Separated]:
    """Fit ``indices`` to derived quantities and keep, per index, the fit that survives the
    coincidence-breaking states (see the module docstring).

    Args:
        model, data: the physics (``data`` is overwritten: restore it afterwards).
        observe: reads the flattened observation.
        indices: the flat indices still unexplained.
        involved: per index, the (kind, id) entities whose elements it depends on.

    Returns:
        ``{index: Separated}`` for every index some derived quantity rebuilt on the physical
        states.
    """
    sample = sample_derived(model, data, observe, indices, involved)
    if sample is None or not sample.hits:
        return {}
    used = sorted(
        {n for hits in sample.hits.values() for h in hits for n in h[:2] if n is not None}
    )
    sub = [sample.cands[n] for n in used]
    column = {n: k for k, n in enumerate(used)}
    moves, ys, cs = _breaking(model, data, observe, sample, sub)
    out: dict[int, Separated] = {}
    for index, hits in sample.hits.items():
        col = sample.indices.index(index)
        y_phys = sample.y[:, col]
        c_phys = sample.c[:, used]
        y = np.concatenate([y_phys, ys[:, col]]) if len(moves) else y_phys
        c = np.concatenate([c_phys, cs]) if len(moves) else c_phys
        out[index] = _judge(model, sample.cands, hits, column, y, c, len(y_phys), moves)
    return out


def _entities(cands: Sequence[Derivation]) -> list[tuple[str, int, str]]:
    """The (kind, id, label) entities the formulas ``cands`` read, in first-seen order."""
    seen: dict[tuple[str, int], str] = {}
    for d in cands:
        seen.setdefault((d.obj_type, d.obj), d.label)
        if d.ref_type is not None and d.ref is not None:
            seen.setdefault((d.ref_type, d.ref), d.ref_label or f"#{d.ref}")
    return [(kind, obj, label) for (kind, obj), label in seen.items()]


def _breaking(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    observe: Callable[[], np.ndarray],
    sample: Sample,
    sub: Sequence[Derivation],
) -> tuple[list[_Move], np.ndarray, np.ndarray]:
    """The breaking states: per entity ``sub`` reads, a physical state with that entity moved
    alone; the observation at ``sample.indices`` and the values of ``sub`` on each (read after
    the env's code, so a state the env recomputes is judged as recomputed)."""
    rng = np.random.default_rng(_SEED)
    extent = float(model.stat.extent) if model.stat.extent > 0 else 1.0
    moves: list[_Move] = []
    ys, cs = [], []
    evaluate_sub = Values(sub)
    for kind, obj, label in _entities(sub):
        plans = [("shifting", m * extent, None) for m in _SHIFTS] + [
            ("rotating", 0.0, _random_rotation(rng)),
            ("turning", 0.0, _wide_turn(rng, 1.0)),
            ("turning", 0.0, _wide_turn(rng, -1.0)),
            ("shifting and rotating", 0.5 * extent, _random_rotation(rng)),
        ]
        for how, magnitude, rotation in plans:
            random_state(model, data, rng, overwrite=())
            direction = rng.normal(size=3)
            _move(data, kind, obj, magnitude * direction / np.linalg.norm(direction), rotation)
            try:
                obs = observe()
            except Exception:  # noqa: BLE001 - the env's code rejected this state
                continue
            moves.append(_Move(kind, obj, label, how))
            ys.append(obs[sample.indices])
            cs.append(evaluate_sub(model, data))
    if not moves:
        return [], np.empty((0, len(sample.indices))), np.empty((0, len(sub)))
    return moves, np.array(ys), np.array(cs)


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    quat = rng.normal(size=4)
    return _matrix(quat / np.linalg.norm(quat))


def _wide_turn(rng: np.random.Generator, sign: float) -> np.ndarray:
    """A rotation by 0.57π–0.63π about an axis near a random coordinate axis, pointing along
    ``sign`` of it. One of each sign separates quaternion conventions that pick ``q`` or ``−q``
    differently: the trace is positive (w ≥ 0 where a convention branches on it) while that
    axis's diagonal element is larger (its component positive where a convention branches on
    the largest), and one of the two has that component's sign opposite to w's."""
    axis = 0.15 * rng.normal(size=3)
    axis[rng.integers(3)] += sign
    half = 0.5 * math.pi * rng.uniform(0.57, 0.63)
    return _matrix(np.concatenate([[math.cos(half)], math.sin(half) * axis / np.linalg.norm(axis)]))


def _matrix(quat: np.ndarray) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


def _move(
    data: mujoco.MjData, kind: str, obj: int, shift: np.ndarray, rotation: np.ndarray | None
) -> None:
    """Move one body, site or geom alone: turn its frame to ``rotation`` about its origin (a
    body's inertial frame turning with it), then shift it."""
    if kind == "body":
        if rotation is not None:
            origin = data.xpos[obj].copy()
            turn = rotation @ data.xmat[obj].reshape(3, 3).T
            data.xmat[obj] = rotation.reshape(-1)
            data.ximat[obj] = (turn @ data.ximat[obj].reshape(3, 3)).reshape(-1)
            data.xipos[obj] = origin + turn @ (data.xipos[obj] - origin)
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, rotation.reshape(-1))
            data.xquat[obj] = quat
        data.xpos[obj] += shift
        data.xipos[obj] += shift
        return
    pos, mat = {"site": ("site_xpos", "site_xmat"), "geom": ("geom_xpos", "geom_xmat")}[kind]
    if rotation is not None:
        getattr(data, mat)[obj] = rotation.reshape(-1)
    getattr(data, pos)[obj] += shift


def _refit(
    y: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray, tuple[float, float] | None]:
    """Whether each column of ``v`` rebuilds ``y`` up to a scale, clipped where ``y``
    saturates; the scales; the clip bounds."""
    clip = saturation(y)
    good, s = matching(y, v, clip)
    return good & np.all(np.isfinite(v), axis=0), s, clip


def _body_of(model: mujoco.MjModel, kind: str, obj: int) -> int:
    if kind == "site":
        return int(model.site_bodyid[obj])
    if kind == "geom":
        return int(model.geom_bodyid[obj])
    return obj


def _identity(model: mujoco.MjModel, d: Derivation) -> tuple:
    """A key equal for two derivations that are one function of ``MjData``: a distance either
    way round; an angular velocity of any frame of one body (its Jacobian is the body's); Euler
    angles about rotating axes, which are the static convention's in reverse order (``rxyz``
    component 0 is ``szyx`` component 2)."""
    if d.kind == DerivationKind.EULER:
        first, parity, frame = EULER_AXES[d.axes or "sxyz"]
        component = 2 - d.component if frame else d.component
        return (d.kind, d.obj_type, d.obj, first, parity, component)
    if d.kind == DerivationKind.DISTANCE:
        return (d.kind, frozenset({(d.obj_type, d.obj), (d.ref_type, d.ref)}))
    if d.kind == DerivationKind.VELOCITY and d.component < 3:
        return (d.kind, _body_of(model, d.obj_type, d.obj), d.component)
    return (d.kind, d.obj_type, d.obj, d.component, d.ref_type, d.ref, d.axes)


def _rigid(model: mujoco.MjModel, cands: Sequence[Derivation], hit: Hit) -> tuple:
    """A fit's quantity up to which entity of each body it reads (kind, component, convention
    and the bodies of its operands)."""

    def body_level(d: Derivation) -> tuple:
        ref = _body_of(model, d.ref_type, d.ref) if d.ref_type and d.ref is not None else None
        return (d.kind, d.component, d.axes, _body_of(model, d.obj_type, d.obj), ref)

    a, b = hit[0], hit[1]
    return (body_level(cands[a]), body_level(cands[b]) if b is not None else None)


def _judge(
    model: mujoco.MjModel,
    cands: Sequence[Derivation],
    hits: Sequence[Hit],
    column: dict[int, int],
    y: np.ndarray,
    c: np.ndarray,
    physical: int,
    moves: Sequence[_Move],
) -> Separated:
    """The one of ``hits`` that rebuilds ``y`` on all states (the first ``physical`` ones are
    physical, the rest ``moves``), with its note."""
    v = np.stack(
        [c[:, column[a]] - (c[:, column[b]] if b is not None else 0.0) for a, b, _, _ in hits],
        axis=1,
    )
    if not moves:  # no state with one operand moved could be read: the physical fit stands
        a, b, scale, clip = hits[0]
        note = "no state with one operand moved alone could be read, so rivals were not tested"
        quantity, minus = cands[a], cands[b] if b is not None else None
        return Separated(quantity, minus, scale, clip, _unit(quantity, scale, clip), note)
    good, scales, clip = _refit(y, v)
    survivors: dict[tuple, int] = {}
    for n in np.flatnonzero(good):
        a, b = hits[n][0], hits[n][1]
        key = (_identity(model, cands[a]), _identity(model, cands[b]) if b is not None else None)
        survivors.setdefault(key, int(n))
    alike = _alike(model, cands, hits, survivors)
    if alike:  # one quantity of the same bodies, equal on every state: one function, named once
        survivors = dict(list(survivors.items())[:1])
    if len(survivors) != 1:
        names = [formula(cands[a], cands[b] if b is not None else None, s) for a, b, s, _ in hits]
        if survivors:
            tied = [names[n] for n in survivors.values()]
            note = (
                f"{' or '.join(tied[:3])}{' …' if len(tied) > 3 else ''}: these agree on every "
                "state tried, each operand moved and rotated alone, so none is named"
            )
            return Separated(None, None, 1.0, None, "-", note)
        if len({_rigid(model, cands, h) for h in hits}) == 1:
            # every rival names one quantity of the same bodies: the env reads a position or a
            # frame of another entity rigidly placed on them (dm_control's swimmer: the nose
            # geom's position in the head body's frame), which no candidate mixes
            a, b, scale, clip = hits[0]
            quantity, minus = cands[a], cands[b] if b is not None else None
            note = (
                f"{names[0]} on physically consistent states only: the env reads another "
                "entity of the same bodies for one operand (moving one alone breaks every "
                "formula tried)"
            )
            return Separated(quantity, minus, scale, clip, _unit(quantity, scale, clip), note)
        note = (
            f"{names[0]} on physically consistent states, but no formula tried follows it "
            "when one operand is moved alone, so it is not named"
        )
        return Separated(None, None, 1.0, None, "-", note)
    n = next(iter(survivors.values()))
    a, b, _, physical_clip = hits[n]
    quantity, minus = cands[a], cands[b] if b is not None else None
    scale = round_scale(float(scales[n]))
    clip = _bounds(quantity, minus, scale, clip)
    refuted, shown = [], set(survivors)
    for m in range(len(hits)):
        a, b = hits[m][0], hits[m][1]
        key = (_identity(model, cands[a]), _identity(model, cands[b]) if b is not None else None)
        if key not in shown and _first_miss(y, v[:, m], hits[m], physical) is not None:
            shown.add(key)  # a rival that is the same function as one named is not named again
            refuted.append(m)
    note = _note(cands, hits, n, refuted, y, v, physical, moves, clip, physical_clip)
    if alike:
        same = (
            f"the same value as {' and as '.join(alike[:3])} on every state tried, each operand "
            "moved and rotated alone (one quantity of the same bodies)"
        )
        note = f"{note}; {same}" if note else same
    return Separated(quantity, minus, scale, clip, _unit(quantity, scale, clip), note)


def _alike(
    model: mujoco.MjModel, cands: Sequence[Derivation], hits: Sequence[Hit], survivors: dict
) -> list[str]:
    """The formulas of the survivors after the first when every survivor is one quantity of the
    same bodies (``_rigid``): a site at a body's origin, or a body that cannot rotate, gives
    the same velocity as the body on every state; nothing in ``MjData`` tells them apart, so they
    are one function. Empty when the survivors differ in kind or bodies (then none is named)."""
    picked = list(survivors.values())
    if len(picked) < 2 or len({_rigid(model, cands, hits[n]) for n in picked}) != 1:
        return []
    return [formula(cands[hits[n][0]], _minus(cands, hits[n]), hits[n][2]) for n in picked[1:]]


def _minus(cands: Sequence[Derivation], hit: Hit) -> Derivation | None:
    return cands[hit[1]] if hit[1] is not None else None


def _bounds(
    quantity: Derivation, minus: Derivation | None, scale: float, clip: tuple[float, float] | None
) -> tuple[float, float] | None:
    """Clip bounds, with an unseen lower bound of a positively scaled distance at 0 (a distance
    is never negative, so clipping it at 0 or below is the same function)."""
    if (
        clip is not None
        and minus is None
        and quantity.kind == DerivationKind.DISTANCE
        and scale > 0
        and clip[0] == -math.inf
        and clip[1] > 0
    ):
        return (0.0, clip[1])
    return clip


def _unit(quantity: Derivation, scale: float, clip: tuple[float, float] | None) -> str:
    """The derivation's unit; a length scaled and clipped is unitless (a length divided by the
    length the scale is the inverse of, clipped to a fraction of it: Meta-World's gripper
    opening, ``clip(distance / 0.1, 0, 1)``)."""
    length = quantity.kind in (DerivationKind.RELATIVE, DerivationKind.DISTANCE)
    if length and clip is not None and scale != 1.0:
        return "unitless"
    return derived_unit(quantity)


def _first_miss(y: np.ndarray, v: np.ndarray, hit: Hit, physical: int) -> int | None:
    """The first breaking state on which ``hit``, as fitted on the physical states, misses
    ``y`` (an index into the breaking states), or None."""
    fitted = v * hit[2]
    if hit[3] is not None:
        fitted = np.clip(fitted, *hit[3])
    miss = np.abs(fitted - y) > _RTOL * np.maximum(np.abs(y), 1e-6) + 1e-12
    miss[:physical] = False
    found = np.flatnonzero(miss)
    return int(found[0]) - physical if found.size else None


def _note(
    cands: Sequence[Derivation],
    hits: Sequence[Hit],
    n: int,
    refuted: Sequence[int],
    y: np.ndarray,
    v: np.ndarray,
    physical: int,
    moves: Sequence[_Move],
    clip: tuple[float, float] | None,
    physical_clip: tuple[float, float] | None,
) -> str | None:
    """Why this fit and not its rivals: the state that refuted each (up to three named)."""
    parts = []
    if refuted:
        why = []
        for m in refuted[:3]:
            a, b, s, _ = hits[m]
            miss = _first_miss(y, v[:, m], hits[m], physical)
            assert miss is not None
            move = moves[miss]
            why.append(
                f"{formula(cands[a], cands[b] if b is not None else None, s)} "
                f"({move.how} {move.kind} {move.label} alone separated them)"
            )
        more = f" and {len(refuted) - 3} more" if len(refuted) > 3 else ""
        parts.append("not " + "; not ".join(why) + more)
    if clip is not None and physical_clip is None:
        parts.append(
            f"clipped to [{_number(clip[0])}, {_number(clip[1])}]: seen when an operand moved "
            "alone pushed it past the bound"
        )
    return "; ".join(parts) if parts else None


def formula(d: Derivation, minus: Derivation | None, scale: float) -> str:
    """A fit in words: ``distance from body rightclaw to body leftclaw × 10``, ``y of body
    rightclaw in the frame of body leftclaw × -10``, ``lin_x of site robot0:grip − lin_x of
    body object0 × 0.04``."""
    text = _quantity(d) + (f" − {_quantity(minus)}" if minus is not None else "")
    return text if scale == 1.0 else f"{text} × {_number(scale)}"


def _quantity(d: Derivation) -> str:
    if d.kind == DerivationKind.DISTANCE:
        return f"distance from {d.obj_type} {d.label} to {d.ref_type} {d.ref_label}"
    if d.kind == DerivationKind.RELATIVE:
        return (
            f"{'xyz'[d.component]} of {d.obj_type} {d.label} in the frame of "
            f"{d.ref_type} {d.ref_label}"
        )
    return f"{component_name(d)} of {d.obj_type} {d.label}"


def _number(value: float) -> str:
    return repr(value) if math.isinf(value) else f"{value:g}"
