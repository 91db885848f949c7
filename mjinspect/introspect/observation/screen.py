"""The probes that write chosen values into ``MjData`` and read the observation (steps 1–3 of
`mjinspect.introspect.observation.probe`): `dependence` screens every field and finds, element by
element, which observation indices each one changes; `fit_probes` sets every probed element at
once to spread magnitudes, the values the transforms are fitted on
(`mjinspect.introspect.observation.fit`). An exception from the env's own observation code is an
`EnvRaised` (`guarded`); each probe puts the values it wrote back.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from mjinspect.errors import LayoutError
from mjinspect.introspect.observation.fields import Field, flat

__all__ = ["EnvRaised", "dependence", "fit_probes", "guarded"]

# Signed magnitudes every probed element takes once each (shuffled per element) in the fit.
_MAGNITUDES = np.array(
    [3e-3, 0.04, 0.15, 0.45, 0.8, 1.3, 2.2, 3.7, 6.0, 9.0, 14.0, 22.0, 45.0, 90.0, 230.0, 700.0]
    + [2.5e3, 1e4, 1e5, 1e6, 1e8]
)
_SIGNED = np.concatenate([_MAGNITUDES, -_MAGNITUDES])
_JITTER = 0.07
# Magnitude bands for screening and dependence: small, medium, large.
_BANDS = ((0.1, 0.6), (5.0, 50.0), (300.0, 3000.0))


class EnvRaised(Exception):
    """The env's own observation code raised on values written into a field."""


def guarded(observe: Callable[[], np.ndarray]) -> Callable[[], np.ndarray]:
    """``observe`` with an exception of the env's own code turned into `EnvRaised` (a
    `LayoutError` passes through)."""

    def call() -> np.ndarray:
        try:
            return observe()
        except LayoutError:
            raise
        except Exception as exc:  # noqa: BLE001 - the env's own code: reported, never raised
            raise EnvRaised(f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None

    return call


def _differs(a: np.ndarray, b: np.ndarray, tol: np.ndarray | None = None) -> np.ndarray:
    """Elementwise ``a != b`` (beyond ``tol`` where given) where two NaNs count as equal."""
    if tol is None:
        return (a != b) & ~(np.isnan(a) & np.isnan(b))
    return (a != b) & ~(np.abs(a - b) <= tol) & ~(np.isnan(a) & np.isnan(b))


def _spread(rng: np.random.Generator, n: int, band: tuple[float, float]) -> np.ndarray:
    return rng.uniform(*band, n) * rng.choice((-1.0, 1.0), n)


def dependence(
    observe: Callable[[], np.ndarray],
    data: mujoco.MjData,
    fields: Sequence[Field],
    base: np.ndarray,
    rng: np.random.Generator,
    tol: np.ndarray,
) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray, dict[int, str]]:
    """Which probed elements each observation index depends on.

    A field on whose values the env's observation code raises (Meta-World turns ``geom_xmat``
    into rotations, which random numbers are not) is left out and reported.

    Returns:
        ``elements``: the (field number, flat element) pairs that change the observation;
        ``depends``: bool array ``(nobs x len(elements))``;
        ``field_reads``: bool array ``(len(fields) x nobs)``, index read through the field at all;
        ``raised``: field number → what the env raised.
    """
    field_reads = np.zeros((len(fields), base.size), dtype=bool)
    raised: dict[int, str] = {}

    def differs(obs: np.ndarray) -> np.ndarray:
        return _differs(obs, base, tol)

    for fi, field in enumerate(fields):
        array = flat(data, field.name)
        saved = array.copy()
        try:
            for band in _BANDS:
                array[:] = _spread(rng, array.size, band)
                field_reads[fi] |= differs(observe())
        except EnvRaised as exc:
            raised[fi] = str(exc)
            field_reads[fi] = False
        finally:
            array[:] = saved
    elements: list[tuple[int, int]] = []
    columns: list[np.ndarray] = []
    for fi in np.flatnonzero(field_reads.any(axis=1)):
        array = flat(data, fields[fi].name)
        values = [_spread(rng, array.size, band) for band in _BANDS]
        values[1] = -np.sign(values[0]) * np.abs(values[1])  # both signs: an indicator of x > 0
        # one probe for a block: each element at one of its three values, bands mixed
        mixed = np.choose(rng.integers(0, len(_BANDS), array.size), values)

        def column_of(
            block: np.ndarray, array: np.ndarray = array, values=values, mixed=mixed
        ) -> np.ndarray:
            """The indices that change when the elements ``block`` take the probe values (all
            three for one element, the mixed probe for a block)."""
            saved = array[block].copy()
            column = np.zeros(base.size, dtype=bool)
            try:
                for v in values if block.size == 1 else (mixed, *values):
                    array[block] = v[block]
                    column |= differs(observe())
                    if block.size > 1 and column.any():
                        break
            finally:
                array[block] = saved
            return column

        # Group testing: a block of elements none of which is read changes nothing, so halve
        # only the blocks that change something (most elements of a field are not read).
        stack = [np.arange(array.size)]
        try:
            while stack:
                block = stack.pop()
                column = column_of(block)
                if not column.any():
                    continue
                if block.size == 1:
                    elements.append((int(fi), int(block[0])))
                    columns.append(column)
                    continue
                half = block.size // 2
                stack.extend((block[half:], block[:half]))
        except EnvRaised as exc:  # raised on part of the field alone: drop the whole field
            raised[int(fi)] = str(exc)
        order = sorted(range(len(elements)), key=lambda k: elements[k])
        elements[:] = [elements[k] for k in order]
        columns[:] = [columns[k] for k in order]
    if raised:
        keep = [k for k, (fi, _) in enumerate(elements) if fi not in raised]
        elements = [elements[k] for k in keep]
        columns = [columns[k] for k in keep]
        for fi in raised:
            field_reads[fi] = False
    depends = np.stack(columns, axis=1) if columns else np.zeros((base.size, 0), dtype=bool)
    return elements, depends, field_reads, raised


def fit_probes(
    observe: Callable[[], np.ndarray],
    data: mujoco.MjData,
    fields: Sequence[Field],
    elements: Sequence[tuple[int, int]],
    rng: np.random.Generator,
    skip: set[int] = frozenset(),  # type: ignore[assignment]
) -> tuple[np.ndarray, np.ndarray | None]:
    """Set every element of every probed field at once to per-element shuffles of ``_SIGNED``.

    Elements that changed nothing alone vary too, so that an index such as ``qpos[2]·qpos[3]``,
    which shows no dependence on ``qpos[2]`` while ``qpos[3]`` is 0, fits no transform.

    Returns:
        ``x``: ``(len(elements) x K)`` the values ``elements`` took; ``y``: ``(K x nobs)`` the
        observations.
    """
    k = _SIGNED.size
    offsets = np.cumsum([0] + [f.count * f.width for f in fields])
    total = int(offsets[-1])
    order = np.argsort(rng.random((total, k)), axis=1)
    values = _SIGNED[order] * (1.0 + _JITTER * rng.random((total, k)))
    arrays = [flat(data, f.name) for f in fields]
    saved = [a.copy() for a in arrays]
    ys = []
    try:
        for probe in range(k):
            for fi, array in enumerate(arrays):
                if fi not in skip:
                    array[:] = values[offsets[fi] : offsets[fi + 1], probe]
            ys.append(observe())
    except EnvRaised:  # all fields at once: some combination the env rejects; fit nothing
        return values[:0], None
    finally:
        for array, old in zip(arrays, saved, strict=True):
            array[:] = old
    picks = np.array([offsets[fi] + e for fi, e in elements], dtype=int)
    return values[picks], np.stack(ys)
