"""Probing a MuJoCo env's ``_get_obs()`` with chosen ``MjData`` values: `derive_layout`.

Gymnasium's MuJoCo envs (v4, v5 and user subclasses alike) read ``MjData`` arrays inside
``_get_obs()`` without recomputing physics, so writing chosen numbers into ``MjData`` and calling
``_get_obs()`` shows which indices each element feeds and through what function.

1. Screening: every field of the catalogue (``mjinspect.introspect.observation.fields``) is
   filled with spread random values at three magnitudes; a field none of whose fillings changes
   the observation is not read.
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

The probes of steps 1–3 are ``mjinspect.introspect.observation.screen``'s, the fits of step 3
``mjinspect.introspect.observation.fit``'s; this module runs them, picks each index's row, and
tries the indices left over against an env attribute, the previous step's observation
(``sources``) and the quantities MuJoCo derives (``derived``).

``MjData`` is restored exactly afterwards (from a whole copy, `mjinspect.introspect.state.save`).
`observed` (finding the env's physics and the function reading its observation as a float64
vector) serves ``mjinspect.introspect.observation.verify`` as well.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium
import numpy as np

from mjinspect.errors import LayoutError
from mjinspect.introspect.observation.derived import component_name
from mjinspect.introspect.observation.fields import Field, Semantics, catalogue, flat, random_state
from mjinspect.introspect.observation.fit import (
    MAX_TERMS,
    element_row,
    linear_row,
    obs_label,
    special,
    unattributed,
    why_unattributed,
)
from mjinspect.introspect.observation.rivals import fit_separated
from mjinspect.introspect.observation.screen import EnvRaised, dependence, fit_probes, guarded
from mjinspect.introspect.observation.sources import attributes, drawn_at, history, resolve
from mjinspect.introspect.observation.units import finalize, step_durations
from mjinspect.introspect.physics import Observer, ObsKeys, Physics, find_observer, find_physics
from mjinspect.introspect.report import ObsRow, Transform
from mjinspect.introspect.source import self_reads
from mjinspect.introspect.state import restore, save

__all__ = ["Derived", "Observed", "derive", "derive_layout", "observed", "refit_derived"]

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


def _rtol(dtype: np.dtype) -> float:
    return 16 * float(np.finfo(dtype).eps) if np.issubdtype(dtype, np.floating) else 1e-12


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
    raw = guarded(obs.observe)
    try:
        with np.errstate(all="ignore"):
            try:
                copies = history(
                    raw, lambda n: random_state(model, data, rng, overwrite=()), trials=3
                )
            except EnvRaised:
                copies = {}
            restore(model, data, saved)
            # An observation that keeps the previous read: read twice, so that every probe
            # sees the copies equal to what they copy, whatever was read before.
            observe = (lambda: (raw(), raw())[1]) if copies else raw
            try:
                reads = np.stack([observe() for _ in range(_REPEATS)])
            except EnvRaised as exc:
                raise LayoutError(f"env: reading the observation raised {exc}") from None
            base = reads[0]
            spread = np.nanmax(reads, axis=0) - np.nanmin(reads, axis=0)
            spread = np.where(np.isfinite(spread), spread, 0.0)
            tol = 3.0 * spread
            elements, depends, field_reads, raised = dependence(
                observe, data, fields, base, rng, tol
            )
            x, y = fit_probes(observe, data, fields, elements, rng, skip=set(raised))
            unexplained = [
                i
                for i in range(base.size)
                if not depends[i].any() and not field_reads[:, i].any() and i not in copies
            ]
            root = getattr(env, "unwrapped", env)
            held = attributes(root, observe, unexplained, base, reads=_reads(env))
            tied = {i: a for i, a in held.items() if a.tied}
            held = {i: a for i, a in held.items() if not a.tied}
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
            row = special(
                i, Transform.PREVIOUS, obs_label(src_key.name, src_index), "the previous step"
            )
        elif i in held:
            row = special(i, Transform.ATTRIBUTE, held[i].source, "env attribute")
            place = drawn.get(held[i].path)
            notes = [held[i].note] if held[i].note else []
            if place is not None:
                notes.append(f"{held[i].path} equals the position of {place} in this state")
            if notes:
                row = dataclasses.replace(row, note="; ".join(notes))
        elif i in tied:
            sources = ", ".join((tied[i].source, *tied[i].tied))
            row = unattributed(
                i, f"writing any of {sources} moves it, and no test tells which one the code reads"
            )
        elif not hidden[i] and picked.size in (1, 2) and y is not None:
            row = element_row(
                i, picked, elements, fields, semantics, x, y[:, i], obs.rtol, float(tol[i])
            )
            if row is None and picked.size == 2:
                row = linear_row(i, picked, elements, fields, semantics, x, y[:, i], obs.rtol)
        elif not hidden[i] and 2 < picked.size <= MAX_TERMS and y is not None:
            row = linear_row(i, picked, elements, fields, semantics, x, y[:, i], obs.rtol)
        elif (
            picked.size == 0
            and not hidden[i]
            and spread[i] == 0
            and (y is None or np.all(y[:, i] == base[i]))
            and np.isfinite(base[i])
        ):
            row = dataclasses.replace(
                unattributed(i), transform=Transform.CONSTANT, offset=float(base[i])
            )
        if row is None:
            note = why_unattributed(picked.size, bool(hidden[i]), bool(spread[i] > 0))
            row = unattributed(i, note)
        rows.append(dataclasses.replace(row, index=within, key=key.name))
    if copies:
        rows = _stacked_duplicates(obs, rows, raw, copies)
    involved = _involvement(elements, fields, depends)
    rows = _derived_rows(obs, rows, involved, spread, copies, held)
    rows = list(finalize(rows, model, step_durations(env, model)))
    not_probed = {fields[fi].name: why for fi, why in raised.items()}
    return Derived(tuple(rows), not_probed, spread, involved)


def _reads(env: gymnasium.Env) -> set[str]:
    """The ``self.<name>`` the unwrapped env's ``_get_obs`` code loads (empty without it)."""
    try:
        return self_reads(env)
    except Exception:  # noqa: BLE001 - source Python cannot read or parse: no names to go by
        return set()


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
            if r.field is None or r.element is None or r.transform == Transform.UNATTRIBUTED:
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
            except EnvRaised:
                continue
            finally:
                array[r.element] = old
            if first[j] != first[i] and second[i] == first[j]:
                src_key, src_index = obs.keys.key_of(j)
                out[i] = dataclasses.replace(
                    special(
                        i,
                        Transform.PREVIOUS,
                        obs_label(src_key.name, src_index),
                        "the previous step",
                    ),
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
    return _derived_rows(observed(env), out, involved, noise, {}, {}, only=picked)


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
    *,
    only: set[int] | None = None,
) -> list[ObsRow]:
    """Rows still unattributed (of ``only``, when given), tried against quantities MuJoCo
    derives (`derived`)."""
    todo = [
        i
        for i, r in enumerate(rows)
        # a constant is checked too: one that varies on these states is not constant
        if (only is None or i in only)
        and r.transform in (Transform.UNATTRIBUTED, Transform.CONSTANT)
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
            found = fit_separated(model, data, obs.observe, todo, involved)
    finally:
        restore(model, data, saved)
    out = list(rows)
    for i, fit in found.items():
        r = out[i]
        if fit.quantity is None:  # rivals no state separates, or none that holds off the manifold
            out[i] = dataclasses.replace(unattributed(i, fit.note), index=r.index, key=r.key)
            continue
        out[i] = dataclasses.replace(
            r,
            transform=Transform.DERIVED,
            clip=fit.clip,
            offset=None,
            entity=fit.quantity.label,
            entity_type=fit.quantity.obj_type,
            component=component_name(fit.quantity),
            unit=fit.unit,
            scale=None if fit.scale == 1.0 else fit.scale,
            derivation=fit.quantity,
            derivation_minus=fit.minus,
            note=fit.note,
        )
    return out
