"""Checking a probed action layout: `predict` the written entries for an action, `check` it on
spread action vectors from several states, and `offsets_after_a_real_step`, which finds the
offsets an env keeps itself (they are not where the layout says after one real step).
"""

from __future__ import annotations

import numpy as np

from mjinspect.introspect.action.found import RTOL, Entry, offset_part
from mjinspect.introspect.action.prober import Probe, Prober, move_joints

__all__ = ["check", "offsets_after_a_real_step", "predict"]

_RANDOM_VECTORS = 4  # spread action vectors for the check, besides all-low and all-high


def predict(
    entries: dict[int, Entry], probe: Probe, action: np.ndarray, *, moved_state: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The written entries the layout predicts for ``action`` from ``probe``'s state, and which
    of them it can predict (an offset that varies unexplained is known in the reset state only)."""
    predicted = probe.before.copy()
    known = np.ones(predicted.size, dtype=bool)
    for k, entry in entries.items():
        if entry.unexplained or (entry.varies and moved_state):
            known[k] = False
            continue
        value = offset_part(entry, action)
        if entry.base is not None:
            value += probe.before[k] if entry.base_k is None else probe.bases[entry.base_k]
        if entry.clip is not None:
            value = min(max(value, entry.clip[0]), entry.clip[1])
        predicted[k] = value
    return predicted, known


def check(
    prober: Prober, entries: dict[int, Entry], ranges: list[tuple[float, float]], seed: int
) -> tuple[int, float, set[int]]:
    """Every written entry rebuilt by the layout on spread action vectors (all-low, all-high,
    random), from the reset state and from two moved ones; an entry it misses is marked
    unexplained.

    Returns:
        How many vectors were checked, the largest error where the layout can predict, and the
        entries it missed.
    """
    rng = np.random.default_rng(seed)
    lows = np.array([lo for lo, _ in ranges])
    highs = np.array([hi for _, hi in ranges])
    vectors = [lows, highs] + [rng.uniform(lows, highs) for _ in range(_RANDOM_VECTORS)]
    checks = [(prober.cast(v), None) for v in vectors]
    checks += [(prober.cast(rng.uniform(lows, highs)), move_joints(seed + 3)) for _ in range(2)]
    worst, failed = 0.0, set()
    for action, prepare in checks:
        p = prober.probe(action, prepare)
        predicted, known = predict(entries, p, action, moved_state=prepare is not None)
        err = np.abs(predicted - p.after)
        tol = RTOL * np.maximum(1.0, np.abs(p.after))
        worst = max(worst, float(err[known].max()) if known.any() else 0.0)
        failed |= set(np.flatnonzero(known & (err > tol)).tolist())
    for k in failed:
        if k in entries:
            entries[k].unexplained = True
    return len(checks), worst, failed


def offsets_after_a_real_step(prober: Prober, entries: dict[int, Entry], a0: np.ndarray) -> None:
    """Mark entries whose offset one real ``env.step(a0)`` moves where no MjData value says (an
    offset the env keeps itself: Franka Kitchen starts from its last noisy reading of qpos)."""
    p = prober.after_a_real_step(a0, a0)
    predicted, known = predict(entries, p, a0, moved_state=True)
    tol = RTOL * np.maximum(1.0, np.abs(p.after))
    for k, entry in entries.items():
        if known[k] and abs(predicted[k] - p.after[k]) > tol[k]:
            entry.varies = True
