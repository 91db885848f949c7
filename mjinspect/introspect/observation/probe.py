"""Probing a MuJoCo env's ``_get_obs()`` with chosen ``MjData`` values: `derive_layout`.

Gymnasium's MuJoCo envs (v4, v5 and user subclasses alike) read ``MjData`` arrays inside
``_get_obs()`` without recomputing physics, so writing chosen numbers into ``MjData`` and calling
``_get_obs()`` shows which indices each element feeds and through what function.

1. Screening: every field of the catalogue (``mjinspect.introspect.observation.fields``) is filled
with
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

``MjData`` is restored exactly afterwards (from a whole copy, `mjinspect.introspect.state.save`).
`observed` (finding the env's physics and the function reading its observation as a float64
vector) serves ``mjinspect.introspect.observation.verify`` as well.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import mujoco
import numpy as np

from mjinspect.errors import LayoutError
from mjinspect.introspect.observation.derived import component_name, fit_derived
from mjinspect.introspect.observation.derived import unit as derived_unit
from mjinspect.introspect.observation.fields import Field, Semantics, catalogue, flat, random_state
from mjinspect.introspect.observation.sources import attributes, drawn_at, history, resolve
from mjinspect.introspect.physics import (
    Observer,
    ObsKeys,
    Physics,
    find_observer,
    find_physics,
)
from mjinspect.introspect.report import Minus, ObsRow, Term
from mjinspect.introspect.state import restore, save

__all__ = ["Derived", "Observed", "derive", "derive_layout", "observed", "unattributed"]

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


@dataclass
class Observed:
    """An env's physics, the function reading its observation, and the observation's keys.

    ``observe()`` returns the whole observation flattened to float64 (keys in the space's
    order); ``rtol`` is the relative precision of the observation's dtype.
    """

    env: gymnasium.Env
    physics: Physics
    keys: ObsKeys
    observer: Observer
    rtol: float

    def observe(self) -> np.ndarray:
        return self.keys.flatten(self.observer.call())


def observed(env: gymnasium.Env) -> Observed:
    """What probing needs of ``env``: its physics, observer and observation keys.

    Raises:
        LayoutError: ``env`` holds no MuJoCo physics, has no function that reads its observation
            without stepping, or its observation is not made of ``Box`` leaves.
    """
    physics = find_physics(env)
    if physics is None:
        name = type(getattr(env, "unwrapped", env)).__name__
        raise LayoutError(f"env: {name} holds no MjModel and MjData to probe")
    observer = find_observer(env, physics)
    if observer is None:
        name = type(getattr(env, "unwrapped", env)).__name__
        raise LayoutError(
            f"env: {name} has no _get_obs() (or task.get_observation) that reads the "
            "observation without stepping"
        )
    try:
        keys = ObsKeys(env.observation_space)
    except TypeError as exc:
        raise LayoutError(f"env: {exc}") from None
    images = [k for k in keys.keys if k.dtype == "uint8" and len(k.shape) >= 3]
    if images:
        k = images[0]
        where = f"key '{k.name}'" if k.name is not None else "the observation"
        raise LayoutError(
            f"env: {where} is a camera image {k.shape} of {k.dtype}; mjinspect lays out "
            "observations computed from MjData, not rendered pixels"
        )
    try:
        sample = observer.call()
        keys.flatten(sample)
    except ValueError as exc:
        raise LayoutError(f"env: {exc}") from None
    dtypes = [np.asarray(v).dtype for v in keys.split_raw(sample)]
    rtol = max((_rtol(d) for d in dtypes), default=_rtol(np.dtype(np.float64)))
    return Observed(env, physics, keys, observer, rtol)


def _differs(a: np.ndarray, b: np.ndarray, tol: np.ndarray | None = None) -> np.ndarray:
    """Elementwise ``a != b`` (beyond ``tol`` where given) where two NaNs count as equal."""
    if tol is None:
        return (a != b) & ~(np.isnan(a) & np.isnan(b))
    return (a != b) & ~(np.abs(a - b) <= tol) & ~(np.isnan(a) & np.isnan(b))


def _spread(rng: np.random.Generator, n: int, band: tuple[float, float]) -> np.ndarray:
    return rng.uniform(*band, n) * rng.choice((-1.0, 1.0), n)


def _rtol(dtype: np.dtype) -> float:
    return 16 * float(np.finfo(dtype).eps) if np.issubdtype(dtype, np.floating) else 1e-12


def _close(
    y: np.ndarray, x: np.ndarray, rtol: float, scale: np.ndarray | None = None, atol: float = 0.0
) -> bool:
    ref = np.maximum(np.abs(x), np.abs(y)) if scale is None else scale
    return bool(np.all(np.abs(y - x) <= rtol * np.maximum(ref, 1.0) + atol))


@dataclass(frozen=True)
class _Fit:
    transform: str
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


# Monotone squashing functions a few envs apply to a sensor reading (dm_control: log1p of touch,
# arcsinh of force/torque); also rebuilt by ``verify.rebuild``.
_SQUASH = {"log1p": np.log1p, "arcsinh": np.arcsinh}


def _fit_one(x: np.ndarray, y: np.ndarray, rtol: float, atol: float = 0.0) -> _Fit | None:
    """The transform ``y = f(x)`` over the probes ``(K,)``, or None if none of ours fits."""
    if _close(y, x, rtol, atol=atol):
        return _Fit("identity")
    inside = np.abs(y - x) <= rtol * np.maximum(np.abs(x), 1.0) + atol
    if inside.sum() >= 2:
        above, below = ~inside & (x > y), ~inside & (x < y)
        hi = float(y[above].min()) if above.any() else math.inf
        lo = float(y[below].max()) if below.any() else -math.inf
        if lo < hi and _close(y, np.clip(x, lo, hi), rtol, atol=atol):
            lo = _shortest(lo, lambda v: _close(y, np.clip(x, v, hi), rtol, atol=atol))
            hi = _shortest(hi, lambda v: _close(y, np.clip(x, lo, v), rtol, atol=atol))
            return _Fit("clip", clip=(lo, hi))
    ratio = y[x != 0] / x[x != 0]
    if ratio.size:
        values, counts = np.unique(ratio, return_counts=True)
        factor = float(values[np.argmax(counts)])
        if factor != 0 and _close(y, factor * x, rtol, atol=atol):
            return _Fit(
                "scale", scale=_shortest(factor, lambda v: _close(y, v * x, rtol, atol=atol))
            )
    for name, func in (("sin", np.sin), ("cos", np.cos)):
        if _close(y, func(x), rtol, scale=np.ones_like(x), atol=atol):
            return _Fit(name)
    for name, func in _SQUASH.items():  # dm_control squashes touch and force/torque sensors
        with np.errstate(all="ignore"):
            fx = func(x)
        defined = np.isfinite(fx)
        outside = np.all(np.isnan(y[~defined]) | (y[~defined] == fx[~defined]))
        inside = defined.sum() >= 4 and _close(
            y[defined], fx[defined], rtol, scale=np.abs(fx[defined]), atol=atol
        )
        if outside and inside:
            return _Fit(name)
    if np.ptp(x) > 0:  # y = s·x + c: an offset (s = 1) or an affine map
        s, c = np.polyfit(x, y, 1)
        s = 1.0 if _close(y, x + np.median(y - x), rtol, atol=atol) else float(s)
        c = float(np.median(y - s * x))
        if c != 0 and _close(y, s * x + c, rtol, scale=np.abs(s * x) + abs(c), atol=atol):

            def fits_c(v: float) -> bool:
                return _close(y, s * x + v, rtol, scale=np.abs(s * x) + abs(c), atol=atol)

            c = _shortest(c, fits_c)
            if s == 1.0:
                return _Fit("offset", offset=c)
            return _Fit("affine", scale=s, offset=c)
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
                return _Fit(
                    "indicator",
                    threshold=t,
                    scale=None if scale == 1.0 else scale,
                    offset=None if below == 0.0 else below,
                )
    return None


def _fit_pair(
    xa: np.ndarray, xb: np.ndarray, y: np.ndarray, rtol: float, atol: float = 0.0
) -> tuple[int, float | None]:
    """(+1, s) if ``y = s·(xa - xb)``, (-1, s) if ``y = s·(xb - xa)``, (0, None) if neither;
    ``s`` is None for a plain difference."""
    scale = np.maximum(np.abs(xa), np.abs(xb))
    if _close(y, xa - xb, rtol, scale=scale, atol=atol):
        return 1, None
    if _close(y, xb - xa, rtol, scale=scale, atol=atol):
        return -1, None
    d = xa - xb
    ratio = y[d != 0] / d[d != 0]
    if ratio.size:
        values, counts = np.unique(ratio, return_counts=True)
        s = float(values[np.argmax(counts)])
        ref = np.abs(s) * scale

        def fits(v: float) -> bool:
            return _close(y, v * d, rtol, scale=ref, atol=atol)

        if s != 0 and fits(s):
            return 1, _shortest(s, fits)
    return 0, None


class _EnvRaised(Exception):
    """The env's own observation code raised on values written into a field."""


def _guarded(observe: Callable[[], np.ndarray]) -> Callable[[], np.ndarray]:
    def call() -> np.ndarray:
        try:
            return observe()
        except LayoutError:
            raise
        except Exception as exc:  # noqa: BLE001 - the env's own code: reported, never raised
            raise _EnvRaised(f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None

    return call


def _dependence(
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
        except _EnvRaised as exc:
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
        except _EnvRaised as exc:  # raised on part of the field alone: drop the whole field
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


def _fit_probes(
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
    except _EnvRaised:  # all fields at once: some combination the env rejects; fit nothing
        return values[:0], None
    finally:
        for array, old in zip(arrays, saved, strict=True):
            array[:] = old
    picks = np.array([offsets[fi] + e for fi, e in elements], dtype=int)
    return values[picks], np.stack(ys)


def unattributed(index: int, note: str | None = None, **changes: Any) -> ObsRow:
    """A row that no ``MjData`` element feeds: ``unattributed`` (saying why in ``note``), or,
    with ``changes``, another sourceless kind (``transform="constant"``, ``"previous"`` …)."""
    row = ObsRow(
        index=index,
        field=None,
        element=None,
        entity=None,
        entity_type=None,
        component=None,
        transform="unattributed",
        unit="-",
        dead=False,
        note=note,
    )
    return dataclasses.replace(row, **changes) if changes else row


@dataclass(frozen=True)
class Derived:
    """A derived layout with what probing learnt on the way.

    ``rows`` are in the flattened observation's order (keys in the space's order), each naming
    its key and its index within the key. ``not_probed`` maps a field the env raised on to what
    it raised; ``noise`` is, per flat index, the spread of repeated reads of one state (0 for a
    deterministic observation).
    """

    rows: tuple[ObsRow, ...]
    not_probed: dict[str, str]
    noise: np.ndarray
    involved: dict[int, list[tuple[str, int]]] = dataclasses.field(default_factory=dict)


_REPEATS = 8  # reads of one state that show an observation adding noise at every call


def derive(env: gymnasium.Env) -> Derived:
    """Probe ``env``'s ``MjData`` and fit every observation index (see the module docstring).

    Raises:
        LayoutError: ``env`` holds no physics, no observer, or a non-``Box`` observation leaf.
    """
    obs = observed(env)
    model, data = obs.physics.model, obs.physics.data
    fields = catalogue(model, data)
    rng = np.random.default_rng(_PROBE_SEED)
    saved = save(model, data, whole=True)
    raw = _guarded(obs.observe)
    try:
        with np.errstate(all="ignore"):
            try:
                copies = history(
                    raw, lambda n: random_state(model, data, rng, overwrite=()), trials=3
                )
            except _EnvRaised:
                copies = {}
            restore(model, data, saved)
            # An observation that keeps the previous read: read twice, so that every probe
            # sees the copies equal to what they copy, whatever was read before.
            observe = (lambda: (raw(), raw())[1]) if copies else raw
            try:
                reads = np.stack([observe() for _ in range(_REPEATS)])
            except _EnvRaised as exc:
                raise LayoutError(f"env: reading the observation raised {exc}") from None
            base = reads[0]
            spread = np.nanmax(reads, axis=0) - np.nanmin(reads, axis=0)
            spread = np.where(np.isfinite(spread), spread, 0.0)
            tol = 3.0 * spread
            elements, depends, field_reads, raised = _dependence(
                observe, data, fields, base, rng, tol
            )
            x, y = _fit_probes(observe, data, fields, elements, rng, skip=set(raised))
            unexplained = [
                i
                for i in range(base.size)
                if not depends[i].any() and not field_reads[:, i].any() and i not in copies
            ]
            root = getattr(env, "unwrapped", env)
            held = attributes(root, observe, unexplained, base)
    finally:
        restore(model, data, saved)
    drawn = {}  # an attribute (a goal) that equals where a site or body is, in this state
    for path in dict.fromkeys(a.path for a in held.values()):
        with contextlib.suppress(Exception):  # an attribute the env replaced meanwhile
            drawn[path] = drawn_at(model, data, resolve(root, path))

    semantics = Semantics(model)
    # A field whose filling changed index i although none of its elements did alone: the index
    # depends on that field jointly (a norm, a sum …), so no single element explains it.
    owner = np.zeros((len(elements), len(fields)), dtype=bool)
    owner[np.arange(len(elements)), [fi for fi, _ in elements]] = True
    hidden = (field_reads.T & ~(depends.astype(np.int64) @ owner.astype(np.int64) > 0)).any(axis=1)
    rows = []
    for i in range(base.size):
        key, within = obs.keys.key_of(i)
        picked = np.flatnonzero(depends[i])
        row = None
        if i in copies:
            src_key, src_index = obs.keys.key_of(copies[i])
            row = _special(i, "previous", _name(src_key.name, src_index), "the previous step")
        elif i in held:
            row = _special(i, "attribute", held[i].source, "env attribute")
            place = drawn.get(held[i].path)
            if place is not None:
                row = dataclasses.replace(
                    row, note=f"{held[i].path} equals the position of {place} in this state"
                )
        elif not hidden[i] and picked.size in (1, 2) and y is not None:
            row = _row(i, picked, elements, fields, semantics, x, y[:, i], obs.rtol, float(tol[i]))
            if row is None and picked.size == 2:
                row = _linear(i, picked, elements, fields, semantics, x, y[:, i], obs.rtol)
        elif not hidden[i] and 2 < picked.size <= _MAX_TERMS and y is not None:
            row = _linear(i, picked, elements, fields, semantics, x, y[:, i], obs.rtol)
        elif (
            picked.size == 0
            and not hidden[i]
            and spread[i] == 0
            and (y is None or np.all(y[:, i] == base[i]))
            and np.isfinite(base[i])
        ):
            row = dataclasses.replace(unattributed(i), transform="constant", offset=float(base[i]))
        if row is None:
            note = _why(picked.size, bool(hidden[i]), bool(spread[i] > 0))
            row = unattributed(i, note)
        rows.append(dataclasses.replace(row, index=within, key=key.name))
    if copies:
        rows = _stacked_duplicates(obs, rows, raw, copies)
    involved = _involvement(elements, fields, depends)
    rows = _derived_rows(obs, rows, involved, spread, copies, held)
    not_probed = {fields[fi].name: why for fi, why in raised.items()}
    return Derived(tuple(rows), not_probed, spread, involved)


def _stacked_duplicates(
    obs: Observed, rows: list[ObsRow], raw: Callable[[], np.ndarray], copies: dict[int, int]
) -> list[ObsRow]:
    """In an env that stacks its previous observation, an index fitted exactly as an earlier
    one may be that index's previous value whose source no random state moved (a door handle's
    height). Writing a new value into the element and reading twice tells: a copy shows the
    old value first and the new one only at the second read."""
    seen: dict[tuple, int] = {}
    out = list(rows)
    model, data = obs.physics.model, obs.physics.data
    saved = save(model, data, whole=True)
    try:
        for i, r in enumerate(rows):
            if r.field is None or r.element is None or r.transform == "unattributed":
                continue
            key = (r.field, r.element, r.transform, r.clip, r.scale, r.offset, r.minus)
            j = seen.setdefault(key, i)
            if j == i:
                continue
            array = flat(data, r.field)
            old = float(array[r.element])
            try:
                raw()
                array[r.element] = old + 0.25 * (1.0 + abs(old))
                first, second = raw(), raw()
            except _EnvRaised:
                continue
            finally:
                array[r.element] = old
            if first[j] != first[i] and second[i] == first[j]:
                src_key, src_index = obs.keys.key_of(j)
                out[i] = dataclasses.replace(
                    _special(i, "previous", _name(src_key.name, src_index), "the previous step"),
                    index=r.index,
                    key=r.key,
                )
                copies[i] = j
    finally:
        restore(model, data, saved)
    return out


_ENTITY_KIND = {"nbody": "body", "nsite": "site", "ngeom": "geom"}


def refit_derived(
    env: gymnasium.Env,
    rows: Sequence[ObsRow],
    indices: Sequence[int],
    noise: np.ndarray,
    involved: dict[int, list[tuple[str, int]]],
) -> list[ObsRow]:
    """``rows`` with the unattributed ``indices`` tried again against derived quantities, after
    random states refuted what the probes had fitted."""
    out = list(rows)
    picked = set(indices)
    if not picked:
        return out
    # only the picked rows count as unexplained
    masked = [
        r if i in picked else dataclasses.replace(r, transform="-") for i, r in enumerate(out)
    ]
    found = _derived_rows(observed(env), masked, involved, noise, {}, {})
    return [found[i] if i in picked else r for i, r in enumerate(out)]


def _involvement(
    elements: Sequence[tuple[int, int]], fields: Sequence[Field], depends: np.ndarray
) -> dict[int, list[tuple[str, int]]]:
    """Per flat index, the (body/site/geom, id) entities whose probed elements it depends on."""
    involved: dict[int, list[tuple[str, int]]] = {}
    for i in range(depends.shape[0]):
        ents = []
        for n in np.flatnonzero(depends[i]):
            fi, element = elements[n]
            kind = _ENTITY_KIND.get(fields[fi].size)
            if kind is not None:
                ents.append((kind, element // fields[fi].width))
        involved[i] = ents
    return involved


def _derived_rows(
    obs: Observed,
    rows: list[ObsRow],
    involved: dict[int, list[tuple[str, int]]],
    spread: np.ndarray,
    copies: dict[int, int],
    held: dict,
) -> list[ObsRow]:
    """Rows still unattributed, tried against quantities MuJoCo derives (`derived`)."""
    todo = [
        i
        for i, r in enumerate(rows)
        # a constant is checked too: one that varies on these states is not constant
        if r.transform in ("unattributed", "constant")
        and spread[i] == 0
        and i not in copies
        and i not in held
    ]
    if not todo:
        return rows
    model, data = obs.physics.model, obs.physics.data
    saved = save(model, data, whole=True)
    try:
        with np.errstate(all="ignore"):
            found = fit_derived(model, data, obs.observe, todo, involved)
    finally:
        restore(model, data, saved)
    out = list(rows)
    for i, (quantity, minus, scale, clip) in found.items():
        r = out[i]
        out[i] = dataclasses.replace(
            r,
            transform="derived",
            clip=clip,
            offset=None,
            entity=quantity.label,
            entity_type=quantity.obj_type,
            component=component_name(quantity),
            unit=derived_unit(quantity),
            scale=None if scale == 1.0 else scale,
            derivation=quantity,
            derivation_minus=minus,
            note=None,
        )
    return out


_MAX_TERMS = 8  # elements a linear combination may weigh
# Least squares over probes from 1e-3 to 1e8 loses digits; random states then check the fit
# to 1e-9 absolute (`verify.check_layout`), which is the test that counts.
_LINEAR_RTOL = 1e-8


def _linear(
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
    if not _close(y, a @ coef, _LINEAR_RTOL, scale=ref) or np.any(weights == 0):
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
        transform="linear",
        unit=units.pop() if len(units) == 1 else "-",
        terms=tuple(terms),
        offset=c_fit if abs(c_fit) > 1e-6 else None,  # lstsq leaves ~1e-8 where c is 0
    )


def _name(key: str | None, index: int) -> str:
    return f"{key}[{index}]" if key is not None else f"obs[{index}]"


def _special(index: int, transform: str, source: str, entity_type: str) -> ObsRow:
    return unattributed(
        index, transform=transform, entity=source, entity_type=entity_type, source=source
    )


def _why(n_elements: int, hidden: bool, noisy: bool) -> str:
    if hidden:
        return "depends on a whole MjData field jointly (no one element explains it)"
    if n_elements == 0:
        return "changes with no MjData element probed"
    if n_elements > 2:
        return f"depends on {n_elements} MjData elements at once"
    return "depends on MjData elements through a function mjinspect does not fit" + (
        " (and adds noise)" if noisy else ""
    )


def derive_layout(env: gymnasium.Env) -> tuple[ObsRow, ...]:
    """Where every index of ``env``'s observation comes from, by probing ``MjData``.

    Args:
        env: a Gymnasium env holding MuJoCo physics (``MujocoEnv``, ``MujocoRobotEnv``, an env
            holding one, shimmy's dm_control envs …), of any version, kwargs or subclass.

    Returns:
        One `ObsRow` per index of the flattened observation, in that order, ``dead=False``;
        a ``Dict`` observation's rows name their key and count within it. Indices that cannot
        be tied to one element (or a difference of two) are ``unattributed``, with a note.

    Raises:
        LayoutError: ``env`` holds no physics, or no function reads its observation.
    """
    return derive(env).rows


def _row(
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
        fit = _fit_one(x[n], y, rtol, atol)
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
            unit="unitless"
            if fit.transform in ("sin", "cos", "indicator", "log1p", "arcsinh")
            else meaning.unit,
            dead=False,
            clip=fit.clip,
            scale=fit.scale,
            threshold=fit.threshold,
            offset=fit.offset,
        )
    a, b = picked
    sign, factor = _fit_pair(x[a], x[b], y, rtol, atol)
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
        scale=factor,
    )
