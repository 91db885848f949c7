"""Fitting one observation index to the ``MjData`` elements it depends on (step 3 of
`mjinspect.introspect.observation.probe`), and the `ObsRow` each fit makes.

One element: `fit_one` tries identity, clip, scale, sin, cos, the squashing functions dm_control
applies to sensors, an offset or affine map, and an indicator (a threshold); two elements:
`fit_pair` tries a (scaled) difference; up to `MAX_TERMS`: `linear_row`, a least-squares
combination kept only when it reproduces every probe. `element_row` names a one- or two-element
fit; `unattributed` and `special` make the rows no element feeds.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjinspect.introspect.numbers import shortest_decimal
from mjinspect.introspect.observation.fields import Field, Semantics
from mjinspect.introspect.report import Minus, ObsRow, Term, Transform

__all__ = [
    "MAX_TERMS",
    "Fit",
    "close",
    "element_row",
    "fit_one",
    "fit_pair",
    "linear_row",
    "obs_label",
    "shortest",
    "special",
    "unattributed",
    "why_unattributed",
]


def close(
    y: np.ndarray, x: np.ndarray, rtol: float, scale: np.ndarray | None = None, atol: float = 0.0
) -> bool:
    ref = np.maximum(np.abs(x), np.abs(y)) if scale is None else scale
    return bool(np.all(np.abs(y - x) <= rtol * np.maximum(ref, 1.0) + atol))


@dataclass(frozen=True)
class Fit:
    transform: Transform
    clip: tuple[float, float] | None = None
    scale: float | None = None
    threshold: float | None = None
    offset: float | None = None


def _simplest_between(lo: float, hi: float) -> float:
    """The number with the fewest decimals in ``[lo, hi)``: an indicator's threshold, known only
    to lie between the largest probe below it and the smallest above (Adroit's ``door > 1``)."""
    for digits in range(0, 16):
        step = 10.0**-digits
        value = math.ceil(lo / step) * step
        if lo <= value < hi:
            return float(f"{value:.{digits}f}")
    for exponent in range(1, 12):  # a large threshold: round to tens, hundreds …
        step = 10.0**exponent
        value = math.ceil(lo / step) * step
        if lo <= value < hi:
            return value
    return lo


def shortest(value: float, fits: Callable[[float], bool]) -> float:
    """The shortest decimal near ``value`` that ``fits`` as well: float32 observations round
    a factor 0.25 or a bound 0.1 to 0.2499999851 or 0.1000000015, which is not what the env says."""
    return shortest_decimal(value, fits)


# Monotone squashing functions a few envs apply to a sensor reading (dm_control: log1p of touch,
# arcsinh of force/torque); also rebuilt by ``verify.rebuild``.
_SQUASH = {Transform.LOG1P: np.log1p, Transform.ARCSINH: np.arcsinh}


def fit_one(x: np.ndarray, y: np.ndarray, rtol: float, atol: float = 0.0) -> Fit | None:
    """The transform ``y = f(x)`` over the probes ``(K,)``, or None if none of ours fits."""
    if close(y, x, rtol, atol=atol):
        return Fit(Transform.IDENTITY)
    inside = np.abs(y - x) <= rtol * np.maximum(np.abs(x), 1.0) + atol
    if inside.sum() >= 2:
        above, below = ~inside & (x > y), ~inside & (x < y)
        hi = float(y[above].min()) if above.any() else math.inf
        lo = float(y[below].max()) if below.any() else -math.inf
        if lo < hi and close(y, np.clip(x, lo, hi), rtol, atol=atol):
            lo = shortest(lo, lambda v: close(y, np.clip(x, v, hi), rtol, atol=atol))
            hi = shortest(hi, lambda v: close(y, np.clip(x, lo, v), rtol, atol=atol))
            return Fit(Transform.CLIP, clip=(lo, hi))
    ratio = y[x != 0] / x[x != 0]
    if ratio.size:
        values, counts = np.unique(ratio, return_counts=True)
        factor = float(values[np.argmax(counts)])
        if factor != 0 and close(y, factor * x, rtol, atol=atol):
            return Fit(
                Transform.SCALE, scale=shortest(factor, lambda v: close(y, v * x, rtol, atol=atol))
            )
    for name, func in ((Transform.SIN, np.sin), (Transform.COS, np.cos)):
        if close(y, func(x), rtol, scale=np.ones_like(x), atol=atol):
            return Fit(name)
    for name, func in _SQUASH.items():  # dm_control squashes touch and force/torque sensors
        with np.errstate(all="ignore"):
            fx = func(x)
        defined = np.isfinite(fx)
        outside = np.all(np.isnan(y[~defined]) | (y[~defined] == fx[~defined]))
        inside = defined.sum() >= 4 and close(
            y[defined], fx[defined], rtol, scale=np.abs(fx[defined]), atol=atol
        )
        if outside and inside:
            return Fit(name)
    if np.ptp(x) > 0:  # y = s·x + c: an offset (s = 1) or an affine map
        s, c = np.polyfit(x, y, 1)
        s = 1.0 if close(y, x + np.median(y - x), rtol, atol=atol) else float(s)
        c = float(np.median(y - s * x))
        if c != 0 and close(y, s * x + c, rtol, scale=np.abs(s * x) + abs(c), atol=atol):

            def fits_c(v: float) -> bool:
                return close(y, s * x + v, rtol, scale=np.abs(s * x) + abs(c), atol=atol)

            c = shortest(c, fits_c)
            if s == 1.0:
                return Fit(Transform.OFFSET, offset=c)
            return Fit(Transform.AFFINE, scale=s, offset=c)
    levels = np.unique(y)
    if levels.size == 2 and atol == 0:  # an indicator: one level above a threshold, one below
        low, high = float(levels[0]), float(levels[1])
        for above in (high, low):
            below = low if above == high else high
            lo, hi = float(x[y == below].max()), float(x[y == above].min())
            if lo < hi:
                t = _simplest_between(lo, hi)
                # obs = below + (above − below)·[x > t]; plain 0/1 needs neither
                scale = above - below
                return Fit(
                    Transform.INDICATOR,
                    threshold=t,
                    scale=None if scale == 1.0 else scale,
                    offset=None if below == 0.0 else below,
                )
    return None


def fit_pair(
    xa: np.ndarray, xb: np.ndarray, y: np.ndarray, rtol: float, atol: float = 0.0
) -> tuple[int, float | None]:
    """(+1, s) if ``y = s·(xa - xb)``, (-1, s) if ``y = s·(xb - xa)``, (0, None) if neither;
    ``s`` is None for a plain difference."""
    scale = np.maximum(np.abs(xa), np.abs(xb))
    if close(y, xa - xb, rtol, scale=scale, atol=atol):
        return 1, None
    if close(y, xb - xa, rtol, scale=scale, atol=atol):
        return -1, None
    d = xa - xb
    ratio = y[d != 0] / d[d != 0]
    if ratio.size:
        values, counts = np.unique(ratio, return_counts=True)
        s = float(values[np.argmax(counts)])
        ref = np.abs(s) * scale

        def fits(v: float) -> bool:
            return close(y, v * d, rtol, scale=ref, atol=atol)

        if s != 0 and fits(s):
            return 1, shortest(s, fits)
    return 0, None


# --------------------------------------------------------------------------- rows


def unattributed(index: int, note: str | None = None, **changes: Any) -> ObsRow:
    """A row that no ``MjData`` element feeds: ``unattributed`` (saying why in ``note``), or,
    with ``changes``, another sourceless kind (``Transform.CONSTANT``, ``PREVIOUS`` …)."""
    row = ObsRow(
        index=index,
        field=None,
        element=None,
        entity=None,
        entity_type=None,
        component=None,
        transform=Transform.UNATTRIBUTED,
        unit="-",
        dead=False,
        note=note,
    )
    return dataclasses.replace(row, **changes) if changes else row


MAX_TERMS = 8  # elements a linear combination may weigh
# Least squares over probes from 1e-3 to 1e8 loses digits; random states then check the fit
# to 1e-9 absolute (`verify.check_layout`), which is the test that counts.
_LINEAR_RTOL = 1e-8


def element_row(
    index: int,
    picked: np.ndarray,
    elements: Sequence[tuple[int, int]],
    fields: Sequence[Field],
    semantics: Semantics,
    x: np.ndarray,
    y: np.ndarray,
    rtol: float,
    atol: float = 0.0,
) -> ObsRow | None:
    if picked.size == 1:
        (n,) = picked
        fit = fit_one(x[n], y, rtol, atol)
        if fit is None:
            return None
        fi, element = elements[n]
        meaning = semantics.of(fields[fi], element)
        return ObsRow(
            index=index,
            field=fields[fi].name,
            element=element,
            entity=meaning.entity,
            entity_type=meaning.entity_type,
            component=meaning.component,
            transform=fit.transform,
            unit=meaning.unit,  # of the element read; `units.finalize` applies the transform
            dead=False,
            clip=fit.clip,
            scale=fit.scale,
            threshold=fit.threshold,
            offset=fit.offset,
        )
    a, b = picked
    sign, factor = fit_pair(x[a], x[b], y, rtol, atol)
    if sign == 0:
        return None
    plus, minus = (a, b) if sign > 0 else (b, a)
    (fp, ep), (fm, em) = elements[plus], elements[minus]
    meaning = semantics.of(fields[fp], ep)
    subtrahend = semantics.of(fields[fm], em)
    return ObsRow(
        index=index,
        field=fields[fp].name,
        element=ep,
        entity=meaning.entity,
        entity_type=meaning.entity_type,
        component=meaning.component,
        transform=Transform.DIFFERENCE,
        unit=meaning.unit,
        dead=False,
        minus=Minus(field=fields[fm].name, element=em, entity=subtrahend.entity or "-"),
        scale=factor,
    )


def linear_row(
    index: int,
    picked: np.ndarray,
    elements: Sequence[tuple[int, int]],
    fields: Sequence[Field],
    semantics: Semantics,
    x: np.ndarray,
    y: np.ndarray,
    rtol: float,
) -> ObsRow | None:
    """``y = Σ w_k · x_k (+ c)`` over the elements ``picked``, fitted by least squares and kept
    only when it reproduces every probe (Adroit Pen's difference of two scaled differences)."""
    a = np.column_stack([x[picked].T, np.ones(y.size)])
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(y))) or y.size <= a.shape[1]:
        return None
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    weights, c = coef[:-1], float(coef[-1])
    ref = np.abs(a[:, :-1]) @ np.abs(weights) + abs(c)
    if not close(y, a @ coef, _LINEAR_RTOL, scale=ref) or np.any(weights == 0):
        return None
    # full precision: a shortened weight that fits the huge probes misses ordinary states
    weights = [float(w) for w in weights]
    c_fit = c
    terms = []
    for n, w in zip(picked, weights, strict=True):
        fi, element = elements[n]
        meaning = semantics.of(fields[fi], element)
        terms.append(Term(fields[fi].name, element, meaning.entity, meaning.component, w))
    units = {semantics.of(fields[elements[n][0]], elements[n][1]).unit for n in picked}
    return unattributed(
        index,
        transform=Transform.LINEAR,
        unit=units.pop() if len(units) == 1 else "-",
        terms=tuple(terms),
        offset=c_fit if abs(c_fit) > 1e-6 else None,  # lstsq leaves ~1e-8 where c is 0
    )


def obs_label(key: str | None, index: int) -> str:
    return f"{key}[{index}]" if key is not None else f"obs[{index}]"


def special(index: int, transform: Transform, source: str, entity_type: str) -> ObsRow:
    return unattributed(
        index, transform=transform, entity=source, entity_type=entity_type, source=source
    )


def why_unattributed(n_elements: int, hidden: bool, noisy: bool) -> str:
    if hidden:
        return "depends on a whole MjData field jointly (no one element explains it)"
    if n_elements == 0:
        return "changes with no MjData element probed"
    if n_elements > 2:
        return f"depends on {n_elements} MjData elements at once"
    return "depends on MjData elements through a function mjinspect does not fit" + (
        " (and adds noise)" if noisy else ""
    )
