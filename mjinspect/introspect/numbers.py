"""How the numbers a fit finds are written: the one place mjinspect rounds what it reports.

A fit on floating-point data finds ``0.24999998509883881`` where the env says ``0.25``, and
``9.999999999998`` where it says ``10``. Every reported scale, bound, weight, threshold and offset
goes through one of these, each as its caller needs:

- `significant` — to twelve significant digits (weights and constants of the reward, whose
  tolerance is far coarser), ``-0.0`` as ``0.0``;
- `shortest_decimal` — the shortest decimal (fewest significant digits) that still satisfies the
  caller's own test (the fit still fits, the value stays inside its bracket);
- `float32_decimal` — a float32 value as the decimal float32 prints (``0.05``), for envs that
  scale in float32; other values are kept exact.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["float32_decimal", "shortest_decimal", "significant"]


def significant(value: float, digits: int = 12) -> float:
    """``value`` to ``digits`` significant digits: 10.000000000000002 reads as 10.0, ``-0.0``
    as 0.0."""
    return float(f"{value:.{digits}g}") + 0.0


def shortest_decimal(
    value: float,
    fits: Callable[[float], bool],
    *,
    max_digits: int = 17,
    fallback: float | None = None,
) -> float:
    """The decimal of fewest significant digits (1 to ``max_digits``) near ``value`` that
    ``fits``; ``fallback`` (default ``value``) when none does or ``value`` is not finite."""
    if not math.isfinite(value):
        return value if fallback is None else fallback
    for digits in range(1, max_digits + 1):
        short = float(f"{value:.{digits}g}")
        if fits(short):
            return short
    return value if fallback is None else fallback


def float32_decimal(value: float) -> float:
    """A float32 value as the decimal float32 prints (``0.05``, not ``0.05000000074505806``):
    Fetch and Meta-World scale float32 actions in float32. Other values are kept exact."""
    if not math.isfinite(value):
        return value
    single = float(np.float32(value))
    if abs(single - value) > 1e-12 * abs(value):  # the fit's own rounding, far below float32's
        return value
    return float(str(np.float32(value))) + 0.0  # + 0.0: no -0.0
