"""``mjinspect.introspect.numbers``: the one place reported numbers are rounded."""

from __future__ import annotations

import math

import numpy as np

from mjinspect.introspect.numbers import float32_decimal, shortest_decimal, significant


def test_significant_keeps_twelve_digits_and_no_negative_zero():
    assert significant(10.000000000000002) == 10.0
    assert significant(0.9999999999998) == 1.0
    assert significant(0.123456789012345) == 0.123456789012
    assert math.copysign(1.0, significant(-0.0)) == 1.0
    assert significant(1234.5678, digits=3) == 1230.0


def test_shortest_decimal_is_the_fewest_digits_that_still_fit():
    noisy = float(np.float32(0.25)) + 3e-9  # what a fit on float32 data finds
    assert shortest_decimal(noisy, lambda v: abs(v - noisy) <= 1e-6) == 0.25
    # the caller's test decides: a tighter one keeps more digits
    assert shortest_decimal(0.2512, lambda v: abs(v - 0.2512) <= 1e-6) == 0.2512
    # nothing fits within the digits allowed: the value itself, or the fallback
    assert shortest_decimal(0.2512, lambda v: False) == 0.2512
    assert shortest_decimal(0.2512, lambda v: False, fallback=0.3) == 0.3
    assert shortest_decimal(math.inf, lambda v: True) == math.inf
    assert math.isnan(shortest_decimal(math.nan, lambda v: True))


def test_float32_decimal_snaps_float32_values_only():
    assert float32_decimal(float(np.float32(0.05))) == 0.05
    assert float32_decimal(float(np.float32(-0.3))) == -0.3
    exact = 0.05000001  # not a float32 value: kept as it is
    assert float32_decimal(exact) == exact
    assert math.copysign(1.0, float32_decimal(-0.0)) == 1.0
    assert float32_decimal(math.inf) == math.inf
