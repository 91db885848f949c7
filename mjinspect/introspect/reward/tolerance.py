"""The one tolerance every fit of the reward uses, and how the numbers a fit finds are tidied.

A sum or a weighted sum of info values *fits* the reward when ``|reward - fitted| <= 1e-6 ·
max(1, max |reward|)`` at every step of the rollout (`RELATIVE_TOLERANCE`); a goal-conditioned
``compute_reward`` must equal the reward within the same. Constants and weights are reported to
twelve significant digits, far below the tolerance: ``+1`` reads as 1.0, not 0.9999999999998.
"""

from __future__ import annotations

from mjinspect.introspect.numbers import significant

__all__ = ["RELATIVE_TOLERANCE", "tidy_constant", "tidy_number"]

RELATIVE_TOLERANCE = 1e-6


def tidy_constant(constant: float, tolerance: float) -> float:
    """A fitted constant: 0 within ``tolerance``, else to twelve significant digits (far below
    the tolerance, and +1 reads as 1.0, not 0.9999999999998)."""
    return 0.0 if abs(constant) <= tolerance else significant(constant)


def tidy_number(value: float) -> float:
    """Twelve significant digits: 10.000000000000002 reads as 10.0, -0.0 as 0.0."""
    return significant(value)
