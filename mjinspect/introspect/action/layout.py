"""The action layout assembled from the probes, in named steps: `probe_layout`.

The one-to-one check first (`mjinspect.introspect.action.finders.one_to_one`); any other env goes
through the midpoint action, each index alone over a grid (`affine_lines`), the entries those
lines make, the written entries set each step, what every offset follows from other states
(`explain_offset`), the bounds of deltas (`delta_bounds`), the check on spread vectors
(`mjinspect.introspect.action.verify.check`) and, last, one real step
(`offsets_after_a_real_step`).
"""

from __future__ import annotations

import math

import numpy as np

from mjinspect.introspect.action.finders import (
    affine_lines,
    delta_bounds,
    explain_offset,
    one_to_one,
)
from mjinspect.introspect.action.found import RTOL, Entry, Found, Line
from mjinspect.introspect.action.names import label
from mjinspect.introspect.action.prober import Probe, Prober, move_joints, one_line, shift_written
from mjinspect.introspect.action.verify import check, offsets_after_a_real_step
from mjinspect.introspect.report import ActionVerification

__all__ = ["probe_layout", "probe_range"]


def probe_range(low: float, high: float) -> tuple[float, float]:
    """Where to probe an index: its bounds, or ±1 about what bound there is."""
    lo = low if math.isfinite(low) else (high - 2.0 if math.isfinite(high) else -1.0)
    hi = high if math.isfinite(high) else lo + 2.0
    return lo, hi


def probe_layout(prober: Prober, low: np.ndarray, high: np.ndarray, seed: int) -> Found:
    """The action layout of the env ``prober`` steps, whose action bounds are ``low``/``high``
    (the module docstring lists the steps). Must run inside ``intercept_step(prober.hook)``.

    Raises:
        ProbeError: a step returned without a MuJoCo step call on the env's ``MjData``.
        Exception: whatever ``env.step`` raised (but in the last, real step: that is a note).
    """
    ranges = [probe_range(float(lo), float(hi)) for lo, hi in zip(low, high, strict=True)]
    fast = one_to_one(prober, ranges, seed)
    if fast is not None:
        return fast
    a0 = prober.cast(np.array([(lo + hi) / 2 for lo, hi in ranges]))
    base = prober.probe(a0, None)
    lines, unexplained = affine_lines(prober, ranges, a0, base.after)
    entries, bad = _entries(lines, unexplained, a0)
    # the same midpoint action from other states: what the offsets follow
    states = [prober.probe(a0, shift_written(prober)), prober.probe(a0, move_joints(seed + 1))]
    states.append(prober.probe(a0, move_joints(seed + 2)))
    probes = [base, *states]
    for k in sorted(_written(probes) - set(entries) - bad):
        entries[k] = Entry(int(k), {}, 0.0)
    for entry in entries.values():
        explain_offset(entry, probes, a0, prober)
    delta_bounds(prober, entries, a0)
    vectors, worst, failed = check(prober, entries, ranges, seed)
    # last, as it changes the env's own state: an offset the env keeps itself (Franka Kitchen
    # starts from its last noisy observation of qpos) does not follow MjData, so after one real
    # step it is not where the layout says
    notes = []
    try:
        offsets_after_a_real_step(prober, entries, a0)
    except Exception as exc:  # noqa: BLE001 - the env's own step failed
        notes.append(f"one real step, to check the offsets, raised {one_line(exc)}")
    return _found(prober, entries, unexplained, (vectors, worst, failed), tuple(notes))


def _entries(
    lines: dict[tuple[int, int], Line], unexplained: dict[int, list[int]], a0: np.ndarray
) -> tuple[dict[int, Entry], set[int]]:
    """The written entries the index lines move, each with its scales, the tightest clip and
    its constant at the midpoint ``a0``; an entry no fit explains for one index is dropped and
    is unexplained for every index (added to ``unexplained``).

    Returns:
        The entries, and the written entries no fit explains.
    """
    entries: dict[int, Entry] = {}
    for (i, k), line in lines.items():
        entry = entries.setdefault(k, Entry(k, {}, 0.0))
        entry.scales[i] = line.scale
        if line.clip is not None:
            entry.clip = _tighter(entry.clip, line.clip)
    for k, entry in entries.items():
        i = next(iter(entry.scales))
        others = sum(s * a0[j] for j, s in entry.scales.items() if j != i)
        entry.constant = lines[(i, k)].offset + others
    bad = {k for ks in unexplained.values() for k in ks}
    for k in bad:  # an entry no fit explains for one index is not explained for the others
        dropped = entries.pop(k, None)
        for i in dropped.scales if dropped is not None else ():
            unexplained.setdefault(i, []).append(k)
    return entries, bad


def _written(probes: list[Probe]) -> set:
    """The written entries any of ``probes``' steps changed (an entry set each step, by no
    index, is among them)."""
    return {
        k
        for p in probes
        for k in np.flatnonzero(np.abs(p.after - p.before) > RTOL * np.maximum(1, np.abs(p.after)))
    }


def _found(
    prober: Prober,
    entries: dict[int, Entry],
    unexplained: dict[int, list[int]],
    checked: tuple[int, float, set[int]],
    notes: tuple[str, ...],
) -> Found:
    """The layout: the explained entries, per index the entries left unexplained, and the
    verification (``checked``: vectors, worst error, entries missed)."""
    vectors, worst, failed = checked
    for k, entry in entries.items():
        if entry.unexplained:
            for i in entry.scales:
                unexplained.setdefault(i, []).append(k)
    verification = ActionVerification(
        vectors=vectors,
        max_abs_error=worst,
        ok=not failed and not any(e.unexplained for e in entries.values()),
        failed=tuple(label(prober, k) for k in sorted(failed)),
    )
    return Found(
        {k: e for k, e in entries.items() if not e.unexplained},
        {i: tuple(sorted(set(ks))) for i, ks in unexplained.items()},
        verification,
        prober.count,
        notes,
    )


def _tighter(a: tuple[float, float] | None, b: tuple[float, float]) -> tuple[float, float]:
    if a is None:
        return b
    return (max(a[0], b[0]), min(a[1], b[1]))
