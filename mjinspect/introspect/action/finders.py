"""The mappings an action index may have, each found by probing: `one_to_one` (``ctrl[i] =
a[i]``, Gymnasium's ``MujocoEnv``), `affine_lines` (each index alone over a grid: ``offset +
scale·a``, clipped where it saturates — Adroit's ``act_mean + a·act_rng``), `explain_offset`
(what an offset follows: a constant, the entry's own value, or another ``MjData`` value — Fetch's
mocap starts from the gripper body welded to it) and `delta_bounds` (the bounds a delta's new
value is clipped to — Meta-World's mocap box).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from mjinspect.introspect.action.found import (
    RTOL,
    Entry,
    Found,
    Line,
    fit_line,
    offset_part,
    tolerance,
)
from mjinspect.introspect.action.prober import Probe, Prober, move_joints, set_far, shift_written
from mjinspect.introspect.model import control_actuators
from mjinspect.introspect.report import ActionVerification

__all__ = ["affine_lines", "delta_bounds", "explain_offset", "one_to_one"]

_GRID, _FINE = 5, 17  # probe values per index, first and where the first does not fit
_FAR = 1e3  # a far value of a delta entry, to find the bounds its new value is clipped to


def one_to_one(prober: Prober, ranges: list[tuple[float, float]], seed: int) -> Found | None:
    """The layout of an env that writes action i to ``ctrl[i]`` unchanged and nothing else, as
    Gymnasium's ``MujocoEnv`` does, checked on a few whole action vectors instead of index by
    index; None when it does not hold (then every index is probed).

    Checked: the midpoint, all-low, all-high and random vectors from the reset state, random
    vectors from a state with every written entry shifted and from one with other joint
    positions, and one after a real step: every index takes five distinct values, its bounds
    among them, so ``ctrl[i] = offset + scale·a[i]`` can only be the identity.
    """
    n = len(ranges)
    ctrl = next((f for f in prober.written.fields if f.name == "ctrl"), None)
    if ctrl is None or n != ctrl.count:
        return None
    rng = np.random.default_rng(seed)
    lows, highs = np.array(ranges).T
    vectors = [(lows + highs) / 2, lows, highs] + [rng.uniform(lows, highs) for _ in range(2)]
    checks = [(prober.cast(v), None) for v in vectors]
    checks += [(prober.cast(rng.uniform(lows, highs)), shift_written(prober))]
    checks += [(prober.cast(rng.uniform(lows, highs)), move_joints(seed + 1))]
    start = prober.written.starts[prober.written.fields.index(ctrl)]
    for action, prepare in checks:
        p = prober.probe(action, prepare)
        expected = p.before.copy()
        expected[start : start + n] = action
        if not np.array_equal(p.after, expected):
            return None
    action = checks[-1][0]  # and after a real step (Franka Kitchen's offsets move there)
    p = prober.after_a_real_step(checks[0][0], action)
    expected = p.before.copy()
    expected[start : start + n] = action
    if not np.array_equal(p.after, expected):
        return None
    entries = {start + i: Entry(start + i, {i: 1.0}, 0.0) for i in range(n)}
    verification = ActionVerification(vectors=len(checks) + 1, max_abs_error=0.0, ok=True)
    return Found(entries, {}, verification, prober.count, ())


def affine_lines(
    prober: Prober, ranges: list[tuple[float, float]], a0: np.ndarray, y0: np.ndarray
) -> tuple[dict[tuple[int, int], Line], dict[int, list[int]]]:
    """Each index alone over a grid from the midpoint ``a0`` (whose written entries are ``y0``):
    which entries it moves, and how, as ``offset + scale·a`` clipped where it saturates; a finer
    grid where the first does not fit.

    Returns:
        The line of every (index, entry) that fits, and per index the entries it moves that no
        line explains.
    """
    grids: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for i, (lo, hi) in enumerate(ranges):
        values = prober.cast(np.linspace(lo, hi, _GRID))
        grids[i] = (values, _grid_probe(prober, a0, i, values, y0))
    moved: dict[int, np.ndarray] = {}
    lines: dict[tuple[int, int], Line] = {}
    unexplained: dict[int, list[int]] = {}
    for i in range(len(ranges)):
        values, ys = grids[i]
        tol = np.maximum(1.0, np.abs(ys).max(axis=0)) * RTOL
        moved[i] = np.flatnonzero(np.any(np.abs(ys - y0) > tol, axis=0))
        refined = False
        for k in moved[i]:
            line = fit_line(values, ys[:, k])
            if line is None and not refined:
                values = prober.cast(np.linspace(*ranges[i], _FINE))
                ys = _grid_probe(prober, a0, i, values, y0)
                refined = True
                line = fit_line(values, ys[:, k])
            if line is None:
                unexplained.setdefault(i, []).append(int(k))
            else:
                lines[(i, int(k))] = line
    return lines, unexplained


def _grid_probe(
    prober: Prober, a0: np.ndarray, i: int, values: np.ndarray, y0: np.ndarray
) -> np.ndarray:
    """The written entries ``(K x size)`` with index ``i`` at each of ``values``, others at a0."""
    rows = []
    for v in values:
        if v == a0[i]:
            rows.append(y0)
            continue
        action = a0.copy()
        action[i] = v
        rows.append(prober.probe(action, None).after)
    return np.array(rows)


def explain_offset(entry: Entry, probes: list[Probe], a0: np.ndarray, prober: Prober) -> None:
    """Whether the entry's offset is constant, follows its own current value, or another."""
    k = entry.k
    action_part = sum(s * a0[i] for i, s in entry.scales.items())
    usable = [p for p in probes if entry.clip is None or entry.clip[0] < p.after[k] < entry.clip[1]]
    if len(usable) < min(2, len(probes)):  # saturated: the offsets there say nothing
        entry.varies = True
        return
    offsets = np.array([p.after[k] - action_part for p in usable])
    tol = tolerance(offsets)
    changes = offsets - offsets[0]
    if np.all(np.abs(changes) <= tol):
        entry.constant = float(offsets[0])
        return
    own = np.array([p.before[k] for p in usable])
    if np.all(np.abs(changes - (own - own[0])) <= tol):
        entry.base = ("written", k)
        entry.constant = float(offsets[0] - own[0])
        return
    pool = np.array([p.bases for p in usable])  # (states x bases)
    moves = pool - pool[0]
    match = np.all(np.abs(moves - changes[:, None]) <= tol, axis=0) & np.any(
        np.abs(moves) > tol, axis=0
    )
    candidates = np.flatnonzero(match)
    if candidates.size:
        preferred = [c for c in _related(prober, k) if c in set(candidates.tolist())]
        b = preferred[0] if preferred else int(candidates[0])
        field, element = prober.bases.locate(b)
        entry.base = (field.name, element)
        entry.base_k = b
        entry.constant = float(offsets[0] - pool[0, b])
        return
    entry.varies = True
    entry.constant = float(offsets[0])


def _related(prober: Prober, k: int) -> list[int]:
    """Base values structurally tied to written entry ``k``, most likely first: the ``qpos`` of
    the joint a control's actuator drives; the ``xpos``/``xquat`` of bodies a mocap body is
    welded or connected to."""
    model = prober.model
    field, element = prober.written.locate(k)
    out: list[tuple[str, int]] = []
    if field.name == "ctrl":
        a = control_actuators(model)[element]
        joint = int(model.actuator_trnid[a, 0])
        trn = int(model.actuator_trntype[a])
        if trn in (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT)):
            out.append(("qpos", int(model.jnt_qposadr[joint])))
    elif field.name in ("mocap_pos", "mocap_quat"):
        mocap, comp = divmod(element, field.width)
        body = int(np.flatnonzero(model.body_mocapid == mocap)[0])
        target = "xpos" if field.name == "mocap_pos" else "xquat"
        body_obj = int(mujoco.mjtObj.mjOBJ_BODY)
        for e in range(model.neq):
            if int(model.eq_objtype[e]) != body_obj:
                continue
            one, two = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
            if body in (one, two):
                out.append((target, (two if one == body else one) * field.width + comp))
    located = []
    for name, element in out:
        for f, start in zip(prober.bases.fields, prober.bases.starts, strict=True):
            if f.name == name:
                located.append(start + element)
    return located


def delta_bounds(prober: Prober, entries: dict[int, Entry], a0: np.ndarray) -> None:
    """Far values of the entries that are deltas on themselves: the bounds a new value is
    clipped to (Meta-World's mocap box) become the entry's clip; an entry that neither follows
    the far value nor stops at one bound is marked unexplained."""
    selfish = np.array([k for k, e in entries.items() if e.base == ("written", k)], dtype=int)
    if selfish.size:
        for sign in (-1.0, 1.0):
            near = prober.probe(a0, set_far(prober, selfish, sign * _FAR))
            far = prober.probe(a0, set_far(prober, selfish, 2 * sign * _FAR))
            for k in selfish:
                entry = entries[k]
                free = near.before[k] + offset_part(entry, a0)
                if abs(near.after[k] - free) <= tolerance(np.array([free])):
                    continue
                if abs(near.after[k] - far.after[k]) <= tolerance(np.array([near.after[k]])):
                    bound = float(near.after[k])
                    lo, hi = entry.clip or (-math.inf, math.inf)
                    entry.clip = (lo, bound) if sign > 0 else (bound, hi)
                else:
                    entry.unexplained = True
