"""What probing the actions finds, before it is named: per written entry an `Entry`, each index's
effect on it fitted as a `Line`; the whole layout a `Found`.

An entry is ``clip(constant + Σ scale_i·a_i (+ base))``: `fit_line` fits one index's line over a
grid of probes (snapping float32 numbers to the decimal they print:
`mjinspect.introspect.numbers.float32_decimal`), and `offset_part` evaluates the part before any
base and clip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjinspect.introspect.numbers import float32_decimal
from mjinspect.introspect.report import ActionVerification

__all__ = [
    "RTOL",
    "Entry",
    "Found",
    "Line",
    "fit_line",
    "offset_part",
    "tolerance",
]

# Relative tolerance of a fit: float32 actions (Meta-World scales them in float32) round at 6e-8.
RTOL = 1e-6


def tolerance(values: np.ndarray) -> float:
    """The absolute tolerance of a fit to ``values``: `RTOL` of their largest magnitude (or 1)."""
    return RTOL * max(1.0, float(np.max(np.abs(values))) if values.size else 1.0)


@dataclass(frozen=True)
class Line:
    """``y = clip(offset + scale·x, clip)``."""

    scale: float
    offset: float
    clip: tuple[float, float] | None = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        y = self.offset + self.scale * x
        return y if self.clip is None else np.clip(y, *self.clip)


def fit_line(x: np.ndarray, y: np.ndarray) -> Line | None:
    """``y = clip(offset + scale·x)`` over the probes ``(K,)``, or None when that does not fit."""
    tol = tolerance(y)

    def fits(line: Line) -> bool:
        return bool(np.all(np.abs(line(x) - y) <= tol))

    line = None
    scale, offset = np.polyfit(x, y, 1)
    if fits(Line(float(scale), float(offset))):
        line = Line(float(scale), float(offset))
    else:
        low, high = float(y.min()), float(y.max())
        at_low, at_high = np.abs(y - low) <= tol, np.abs(y - high) <= tol
        inner = ~at_low & ~at_high
        if inner.sum() >= 2:
            scale, offset = np.polyfit(x[inner], y[inner], 1)
            free = scale * x + offset
            lo = low if np.any(at_low & (free < low - tol)) else -math.inf
            hi = high if np.any(at_high & (free > high + tol)) else math.inf
            candidate = Line(float(scale), float(offset), (lo, hi))
            if scale != 0 and fits(candidate):
                line = candidate
    if line is None:
        return None
    if np.any(x == 0) and (line.clip is None or line.clip[0] < line.offset < line.clip[1]):
        line = Line(line.scale, float(y[x == 0][0]) + 0.0, line.clip)  # exact, not fitted
    snapped = Line(float32_decimal(line.scale), float32_decimal(line.offset), line.clip)
    return snapped if fits(snapped) else line


@dataclass
class Entry:
    """What probing found about one written entry."""

    k: int  # index into the written vector
    scales: dict[int, float]  # action index -> scale
    constant: float  # the offset without any base
    clip: tuple[float, float] | None = None
    base: tuple[str, int] | None = None  # ("written", k) itself or (base field, element)
    base_k: int | None = None  # index into the vector of base values (None: itself or none)
    varies: bool = False
    unexplained: bool = False


@dataclass(frozen=True)
class Found:
    """The probed action layout, before it is named."""

    entries: dict[int, Entry]  # moved by an action index or set each step
    unexplained: dict[int, tuple[int, ...]]  # action index -> written entries no fit explains
    verification: ActionVerification
    probes: int
    notes: tuple[str, ...]


def offset_part(entry: Entry, action: np.ndarray) -> float:
    """The entry's constant plus the action's part, before any base and clip."""
    return entry.constant + sum(s * action[i] for i, s in entry.scales.items())
