"""Probing a MuJoCo env's ``_get_obs()`` with chosen ``MjData`` values: `derive_layout`.

Gymnasium's MuJoCo envs (v4, v5 and user subclasses alike) read ``MjData`` arrays inside
``_get_obs()`` without recomputing physics, so writing chosen numbers into ``MjData`` and calling
``_get_obs()`` shows which indices each element feeds and through what function.

1. Screening: every field of the catalogue (``mjinspect.observation.fields``) is filled with
   spread random values at three magnitudes; a field none of whose fillings changes the
   observation is not read.
2. Dependence: each element of a field that is read is set, alone, to three well-spread values
   (tiny nudges miss already-clipped entries), giving the set of elements each index depends on.
3. Fit: every element of every probed field is set at once, 42 times, to per-element shuffles
   of signed magnitudes from 0.003 to 1e8, and each index is fitted against the elements it
   depends on: one element through identity, clip (bounds read off the clipped values; a bound
   beyond ±1e8 is not seen, so such a clip reads as identity), scale, sin or cos; two elements
   through a difference. Elements that changed nothing alone vary too, so a product whose other
   factor happened to be 0 fits nothing. Anything else — an index that depends on nothing
   probed, on three or more elements, on two in another way, or that changes between two calls
   on the same data — is ``unattributed``, never guessed.

``MjData`` is restored exactly afterwards (``mj_copyData`` from a snapshot). `mujoco_env` and
`observer` (finding the ``MujocoEnv`` under wrappers, reading its observation as a float64
vector) serve ``mjinspect.observation.verify`` as well.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium
import mujoco
import numpy as np
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from mjinspect.errors import LayoutError
from mjinspect.observation.fields import Field, Semantics, catalogue, flat
from mjinspect.report import Minus, ObsRow

__all__ = ["derive_layout", "mujoco_env", "observer"]

# Signed magnitudes every probed element takes once each (shuffled per element) in the fit.
_MAGNITUDES = np.array(
    [3e-3, 0.04, 0.15, 0.45, 0.8, 1.3, 2.2, 3.7, 6.0, 9.0, 14.0, 22.0, 45.0, 90.0, 230.0, 700.0]
    + [2.5e3, 1e4, 1e5, 1e6, 1e8]
)
_SIGNED = np.concatenate([_MAGNITUDES, -_MAGNITUDES])
_JITTER = 0.07
# Magnitude bands for screening and dependence: small, medium, large.
_BANDS = ((0.1, 0.6), (5.0, 50.0), (300.0, 3000.0))
_PROBE_SEED = 20240611  # the probes are part of the method, not of any experiment


def mujoco_env(env: gymnasium.Env) -> MujocoEnv:
    """The ``MujocoEnv`` under ``env``'s wrappers, whose ``MjData`` and ``_get_obs()`` are probed.

    Args:
        env: a Gymnasium env, wrapped or not.

    Returns:
        ``env.unwrapped`` (or ``env`` itself when it has no ``unwrapped``).

    Raises:
        LayoutError: it is not a ``MujocoEnv``, or has no ``_get_obs()``.
    """
    unwrapped = getattr(env, "unwrapped", env)
    if not isinstance(unwrapped, MujocoEnv):
        raise LayoutError(
            f"env: expected a Gymnasium MujocoEnv underneath, got {type(unwrapped).__name__}"
        )
    if not callable(getattr(unwrapped, "_get_obs", None)):
        raise LayoutError(f"env: {type(unwrapped).__name__} has no _get_obs() to probe")
    return unwrapped


def observer(get_obs: Callable[[], object]) -> Callable[[], np.ndarray]:
    """``get_obs`` as a function that returns a float64 vector, so probes compare like with like.

    Args:
        get_obs: the env's ``_get_obs``.

    Returns:
        A function of no arguments returning ``get_obs()`` as a 1-D float64 array; it raises
        `LayoutError` when the observation is not 1-D.
    """

    def observe() -> np.ndarray:
        obs = np.asarray(get_obs())
        if obs.ndim != 1:
            raise LayoutError(f"_get_obs() returned shape {obs.shape}; expected a 1-D array")
        return obs.astype(np.float64)

    return observe


def _differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Elementwise ``a != b`` where two NaNs count as equal."""
    return (a != b) & ~(np.isnan(a) & np.isnan(b))


def _spread(rng: np.random.Generator, n: int, band: tuple[float, float]) -> np.ndarray:
    return rng.uniform(*band, n) * rng.choice((-1.0, 1.0), n)


def _rtol(dtype: np.dtype) -> float:
    return 16 * float(np.finfo(dtype).eps) if np.issubdtype(dtype, np.floating) else 1e-12


def _close(y: np.ndarray, x: np.ndarray, rtol: float, scale: np.ndarray | None = None) -> bool:
    ref = np.maximum(np.abs(x), np.abs(y)) if scale is None else scale
    return bool(np.all(np.abs(y - x) <= rtol * np.maximum(ref, 1.0)))


@dataclass(frozen=True)
class _Fit:
    transform: str
    clip: tuple[float, float] | None = None
    scale: float | None = None


def _shortest(value: float, fits: Callable[[float], bool]) -> float:
    """The shortest decimal near ``value`` that ``fits`` as well: float32 observations round
    a factor 0.25 or a bound 0.1 to 0.2499999851 or 0.1000000015, which is not what the env says."""
    if not math.isfinite(value):
        return value
    for digits in range(1, 18):
        short = float(f"{value:.{digits}g}")
        if fits(short):
            return short
    return value


def _fit_one(x: np.ndarray, y: np.ndarray, rtol: float) -> _Fit | None:
    """The transform ``y = f(x)`` over the probes ``(K,)``, or None if none of ours fits."""
    if _close(y, x, rtol):
        return _Fit("identity")
    inside = np.abs(y - x) <= rtol * np.maximum(np.abs(x), 1.0)
    if inside.sum() >= 2:
        above, below = ~inside & (x > y), ~inside & (x < y)
        hi = float(y[above].min()) if above.any() else math.inf
        lo = float(y[below].max()) if below.any() else -math.inf
        if lo < hi and _close(y, np.clip(x, lo, hi), rtol):
            lo = _shortest(lo, lambda v: _close(y, np.clip(x, v, hi), rtol))
            hi = _shortest(hi, lambda v: _close(y, np.clip(x, lo, v), rtol))
            return _Fit("clip", clip=(lo, hi))
    ratio = y[x != 0] / x[x != 0]
    if ratio.size:
        values, counts = np.unique(ratio, return_counts=True)
        factor = float(values[np.argmax(counts)])
        if factor != 0 and _close(y, factor * x, rtol):
            return _Fit("scale", scale=_shortest(factor, lambda v: _close(y, v * x, rtol)))
    for name, func in (("sin", np.sin), ("cos", np.cos)):
        if _close(y, func(x), rtol, scale=np.ones_like(x)):
            return _Fit(name)
    return None


def _fit_pair(xa: np.ndarray, xb: np.ndarray, y: np.ndarray, rtol: float) -> int:
    """+1 if ``y = xa - xb``, -1 if ``y = xb - xa``, 0 if neither."""
    scale = np.maximum(np.abs(xa), np.abs(xb))
    if _close(y, xa - xb, rtol, scale=scale):
        return 1
    if _close(y, xb - xa, rtol, scale=scale):
        return -1
    return 0


def _dependence(
    observe: Callable[[], np.ndarray],
    data: mujoco.MjData,
    fields: Sequence[Field],
    base: np.ndarray,
    rng: np.random.Generator,
) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
    """Which probed elements each observation index depends on.

    Returns:
        ``elements``: the (field number, flat element) pairs that change the observation;
        ``depends``: bool array ``(nobs x len(elements))``;
        ``field_reads``: bool array ``(len(fields) x nobs)``, index read through the field at all.
    """
    field_reads = np.zeros((len(fields), base.size), dtype=bool)
    for fi, field in enumerate(fields):
        array = flat(data, field.name)
        saved = array.copy()
        for band in _BANDS:
            array[:] = _spread(rng, array.size, band)
            field_reads[fi] |= _differs(observe(), base)
        array[:] = saved
    elements: list[tuple[int, int]] = []
    columns: list[np.ndarray] = []
    for fi in np.flatnonzero(field_reads.any(axis=1)):
        array = flat(data, fields[fi].name)
        values = [_spread(rng, array.size, band) for band in _BANDS]
        for e in range(array.size):
            saved = array[e]
            column = np.zeros(base.size, dtype=bool)
            for v in values:
                array[e] = v[e]
                column |= _differs(observe(), base)
            array[e] = saved
            if column.any():
                elements.append((int(fi), e))
                columns.append(column)
    depends = np.stack(columns, axis=1) if columns else np.zeros((base.size, 0), dtype=bool)
    return elements, depends, field_reads


def _fit_probes(
    observe: Callable[[], np.ndarray],
    data: mujoco.MjData,
    fields: Sequence[Field],
    elements: Sequence[tuple[int, int]],
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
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
    for probe in range(k):
        for fi, array in enumerate(arrays):
            array[:] = values[offsets[fi] : offsets[fi + 1], probe]
        ys.append(observe())
    for array, old in zip(arrays, saved, strict=True):
        array[:] = old
    picks = np.array([offsets[fi] + e for fi, e in elements], dtype=int)
    return values[picks], np.stack(ys)


def _unattributed(index: int) -> ObsRow:
    return ObsRow(
        index=index,
        field=None,
        element=None,
        entity=None,
        entity_type=None,
        component=None,
        transform="unattributed",
        unit="-",
        dead=False,
    )


def derive_layout(env: gymnasium.Env) -> tuple[ObsRow, ...]:
    """Where every index of ``env``'s observation comes from, by probing ``MjData``.

    Args:
        env: a Gymnasium env whose ``unwrapped`` is a ``MujocoEnv`` (any version, kwargs, subclass).

    Returns:
        One `ObsRow` per index of ``env.unwrapped._get_obs()``, in index order, ``dead=False``.
        Indices that cannot be tied to one element (or a difference of two) are ``unattributed``.

    Raises:
        LayoutError: ``env`` is not a MujocoEnv, or its ``_get_obs()`` does not return a 1-D array.
    """
    unwrapped = mujoco_env(env)
    model, data = unwrapped.model, unwrapped.data
    fields = catalogue(model, data)
    observe = observer(unwrapped._get_obs)
    rng = np.random.default_rng(_PROBE_SEED)
    snapshot = mujoco.MjData(model)
    mujoco.mj_copyData(snapshot, model, data)
    try:
        with np.errstate(all="ignore"):
            base = observe()
            rtol = _rtol(np.asarray(unwrapped._get_obs()).dtype)
            unstable = _differs(observe(), base)
            elements, depends, field_reads = _dependence(observe, data, fields, base, rng)
            x, y = _fit_probes(observe, data, fields, elements, rng)
    finally:
        mujoco.mj_copyData(data, model, snapshot)

    semantics = Semantics(model)
    # A field whose filling changed index i although none of its elements did alone: the index
    # depends on that field jointly (a norm, a sum …), so no single element explains it.
    owner = np.zeros((len(elements), len(fields)), dtype=bool)
    owner[np.arange(len(elements)), [fi for fi, _ in elements]] = True
    hidden = (field_reads.T & ~(depends.astype(np.int64) @ owner.astype(np.int64) > 0)).any(axis=1)
    rows = []
    for i in range(base.size):
        picked = np.flatnonzero(depends[i])
        row = None
        if not unstable[i] and not hidden[i] and picked.size in (1, 2):
            row = _row(i, picked, elements, fields, semantics, x, y[:, i], rtol)
        rows.append(row or _unattributed(i))
    return tuple(rows)


def _row(
    index: int,
    picked: np.ndarray,
    elements: Sequence[tuple[int, int]],
    fields: Sequence[Field],
    semantics: Semantics,
    x: np.ndarray,
    y: np.ndarray,
    rtol: float,
) -> ObsRow | None:
    if picked.size == 1:
        (n,) = picked
        fit = _fit_one(x[n], y, rtol)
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
            unit="unitless" if fit.transform in ("sin", "cos") else meaning.unit,
            dead=False,
            clip=fit.clip,
            scale=fit.scale,
        )
    a, b = picked
    sign = _fit_pair(x[a], x[b], y, rtol)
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
        transform="difference",
        unit=meaning.unit,
        dead=False,
        minus=Minus(field=fields[fm].name, element=em, entity=subtrahend.entity or "-"),
    )
