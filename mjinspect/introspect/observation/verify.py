"""Checking a layout: `rebuild` the observation from ``MjData``, `verify_layout` it on random
states, and `observation_report`, which does that and has `liveness.decide` mark dead and idle
indices.

`verify_layout` rebuilds the observation from ``MjData`` with the layout alone on many random
states and compares it with the env's own ``_get_obs()``; `observation_report` refuses
(`LayoutError`) a layout that does not rebuild it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium
import mujoco
import numpy as np

from mjinspect.introspect.observation.derived import evaluate
from mjinspect.introspect.observation.fields import flat, random_state
from mjinspect.introspect.observation.fit import unattributed
from mjinspect.introspect.observation.liveness import decide
from mjinspect.introspect.observation.probe import derive, observed, refit_derived
from mjinspect.introspect.observation.sources import resolve
from mjinspect.introspect.observation.steppath import step_notes, step_path, with_step_path
from mjinspect.introspect.observation.units import finalize, step_durations
from mjinspect.introspect.report import (
    ObservationReport,
    ObsKeyReport,
    ObsRow,
    RolloutStats,
    Transform,
    Verification,
)
from mjinspect.introspect.state import restore, save

__all__ = ["Checked", "check_layout", "observation_report", "rebuild", "verify_layout"]


def rebuild(rows: Sequence[ObsRow], data: mujoco.MjData) -> np.ndarray:
    """The flattened observation computed from ``data`` with the layout alone.

    Args:
        rows: a layout, one row per index of the flattened observation, in its order (as from
            `derive_layout`).
        data: the ``MjData`` to read.

    Returns:
        Array ``(len(rows),)``; ``NaN`` at indices the layout does not rebuild from ``MjData``
        (unattributed, an env attribute, the previous step's value).
    """
    out = np.full(len(rows), np.nan)
    flats: dict[str, np.ndarray] = {}

    def read(field: str, element: int) -> float:
        if field not in flats:
            flats[field] = flat(data, field)
        return float(flats[field][element])

    for position, row in enumerate(rows):
        if row.transform == Transform.CONSTANT and row.offset is not None:
            out[position] = row.offset
            continue
        if row.transform == Transform.LINEAR and row.terms is not None:
            total = sum(t.weight * read(t.field, t.element) for t in row.terms)
            out[position] = total + (row.offset or 0.0)
            continue
        if row.transform == Transform.DERIVED and row.derivation is not None:
            value = evaluate(data.model, data, row.derivation)
            if row.derivation_minus is not None:
                value -= evaluate(data.model, data, row.derivation_minus)
            value *= row.scale if row.scale is not None else 1.0
            if row.clip is not None:
                value = min(max(value, row.clip[0]), row.clip[1])
            out[position] = value
            continue
        if row.field is None or row.element is None:
            continue
        value = read(row.field, row.element)
        if row.transform == Transform.SIN:
            value = math.sin(value)
        elif row.transform == Transform.COS:
            value = math.cos(value)
        elif row.transform == Transform.LOG1P:
            value = math.log1p(value) if value > -1 else (-math.inf if value == -1 else math.nan)
        elif row.transform == Transform.ARCSINH:
            value = math.asinh(value)
        elif row.transform == Transform.CLIP and row.clip is not None:
            value = min(max(value, row.clip[0]), row.clip[1])
        elif row.transform in (Transform.SCALE, Transform.AFFINE) and row.scale is not None:
            value = row.scale * value
        elif row.transform == Transform.DIFFERENCE and row.minus is not None:
            value = value - read(row.minus.field, row.minus.element)
            value = value * row.scale if row.scale is not None else value
        elif row.transform == Transform.INDICATOR and row.threshold is not None:
            value = 1.0 if value > row.threshold else 0.0
            value *= row.scale if row.scale is not None else 1.0
        elif row.transform not in (Transform.IDENTITY, Transform.OFFSET):
            raise ValueError(f"rows: index {row.index} has an unknown transform {row.transform!r}")
        out[position] = value + (row.offset or 0.0)
    return out


@dataclass(frozen=True)
class Checked:
    """Per flat index: the largest rebuild error over the states, and whether it is within
    tolerance; ``states`` the states checked (those on which the env's code raised are not)."""

    error: np.ndarray
    within: np.ndarray
    states: int


def check_layout(
    env: gymnasium.Env,
    rows: Sequence[ObsRow],
    *,
    states: int = 50,
    seed: int = 0,
    noise: np.ndarray | None = None,
    keep: Sequence[str] = (),
) -> Checked:
    """Rebuild the observation with ``rows`` on random states and compare, index by index.

    Even-numbered states are physically consistent (random ``qpos`` within joint ranges and
    normalized quaternions, random ``qvel``, ``ctrl``, ``act`` and time, then ``mj_forward`` and
    ``mj_rnePostConstraint``); odd-numbered ones also overwrite every field the layout reads
    (except ``keep``, fields the env's code cannot take random numbers in) with spread random
    numbers, which exercises clip bounds and transforms far from typical states; ``derived`` rows
    (a velocity, Euler angles, a distance …) are checked on the consistent states only, where
    those quantities mean what they say. A state on which the env's own code raises is skipped.
    ``MjData`` is restored exactly afterwards.

    The tolerance is 1e-9 (float64 observations) or 1e-9 + 4·eps32·|obs| (float32), plus
    3 × ``noise`` for an observation that adds noise at every call.
    """
    obs = observed(env)
    model, data = obs.physics.model, obs.physics.data
    rng = np.random.default_rng(seed)
    read = sorted(
        {r.field for r in rows if r.field}
        | {r.minus.field for r in rows if r.minus is not None}
        | {t.field for r in rows for t in (r.terms or ())}
    )
    overwrite = [f for f in read if f not in keep]
    root = getattr(env, "unwrapped", env)
    held = [
        (i, *r.source.rsplit("[", 1))
        for i, r in enumerate(rows)
        if r.transform == Transform.ATTRIBUTE and r.source
    ]
    held = [(i, path, int(element.rstrip("]"))) for i, path, element in held]
    saved = save(model, data, whole=True)
    worst = np.zeros(len(rows))
    within = np.ones(len(rows), dtype=bool)
    physical = np.array([r.transform == Transform.DERIVED for r in rows], dtype=bool)
    checked = 0
    try:
        with np.errstate(all="ignore"):
            dtypes = [np.asarray(v).dtype for v in obs.keys.split_raw(obs.observer.call())]
            rtol = 4 * float(np.finfo(np.float32).eps) if np.float32 in dtypes else 0.0
            slack = np.zeros(len(rows)) if noise is None else 3.0 * np.asarray(noise)
            for s in range(states):
                random_state(model, data, rng, overwrite=overwrite if s % 2 else ())
                try:
                    expected = obs.observe()
                except Exception:  # noqa: BLE001 - the env's own code rejected this state
                    continue
                if expected.size != len(rows):
                    within[:] = False
                    worst[:] = math.inf
                    break
                checked += 1
                got = rebuild(rows, data)
                for i, path, element in held:
                    got[i] = resolve(root, path)[element]
                diff = np.abs(got - expected)
                diff = np.where((got == expected) | (np.isnan(got) & np.isnan(expected)), 0, diff)
                diff = np.where(np.isnan(diff), math.inf, diff)  # NaN where a number was due
                if s % 2:  # a derived quantity is defined on physical states only
                    diff = np.where(physical, 0.0, diff)
                worst = np.maximum(worst, diff)
                scale = np.nan_to_num(np.abs(expected), nan=0.0, posinf=0.0)
                within &= diff <= 1e-9 + rtol * scale + slack
    finally:
        restore(model, data, saved)
    return Checked(worst, within, checked)


def _rebuilt(row: ObsRow) -> bool:
    """Whether `rebuild` computes this row from ``MjData`` (the rest is checked otherwise)."""
    return row.transform not in (Transform.UNATTRIBUTED, Transform.PREVIOUS)


def verify_layout(
    env: gymnasium.Env, rows: Sequence[ObsRow], *, states: int = 50, seed: int = 0
) -> Verification:
    """Rebuild the observation with ``rows`` on random states and compare with the env's.

    See `check_layout` for the states. Returns `Verification` with the largest absolute error
    over the indices rebuilt from ``MjData``; ``ok`` iff every one is within tolerance.
    """
    checked = check_layout(env, rows, states=states, seed=seed)
    mask = np.array([_rebuilt(r) for r in rows], dtype=bool)
    if not mask.any():
        return Verification(states=checked.states, max_abs_error=0.0, ok=checked.states > 0)
    return Verification(
        states=checked.states,
        max_abs_error=float(np.max(checked.error[mask])),
        ok=bool(np.all(checked.within[mask])) and checked.states > 0,
    )


def _demote(row: ObsRow, error: float) -> ObsRow:
    """An index whose fit did not rebuild it on random states: unattributed, saying so."""
    note = f"the probes fit it ({row.transform}) but random states miss it by {error:.3g}"
    return unattributed(row.index, note, dead=row.dead, key=row.key)


def observation_report(
    env: gymnasium.Env,
    *,
    stats: RolloutStats | None = None,
    states: int = 50,
    seed: int = 0,
    step_seconds: float | None = None,
) -> ObservationReport:
    """Derive and verify the observation layout of ``env``, and decide its dead and idle indices.

    An index whose fit does not rebuild the env's observation on the random states is reported
    unattributed with a note, so what was attributed is always verified; nothing is dropped.
    *Dead* (proved by a rule) and *idle* (still along the rollout of ``stats``; nothing is idle
    without it) are decided by `mjinspect.introspect.observation.liveness.decide` alone.
    Units and the order of differences are the rows' final ones (`units.finalize`); a scale equal
    to ``step_seconds`` (one step as measured by stepping the env) or to ``env.unwrapped.dt``
    makes a rate per step.

    Raises:
        LayoutError: ``env`` holds no physics or no function reads its observation.
    """
    derived = derive(env)
    obs = observed(env)
    rows = list(derived.rows)
    keep = tuple(derived.not_probed)
    checked = check_layout(env, rows, states=states, seed=seed, noise=derived.noise, keep=keep)
    demoted = []
    for i, row in enumerate(rows):
        if _rebuilt(row) and row.transform != Transform.UNATTRIBUTED and not checked.within[i]:
            rows[i] = _demote(row, float(checked.error[i]))
            demoted.append(i)
    if demoted:  # a fit the probes allowed but states refute: try what MuJoCo derives instead
        retried = refit_derived(env, rows, demoted, derived.noise, derived.involved)
        changed = [i for i in demoted if retried[i].transform == Transform.DERIVED]
        if changed:
            again = check_layout(env, retried, states=states, seed=seed, keep=keep)
            for i in changed:
                if again.within[i]:
                    rows[i] = retried[i]
                    checked.error[i] = again.error[i]
    noise = derived.noise
    steps = step_durations(env, obs.physics.model, step_seconds)
    rows = list(finalize(rows, obs.physics.model, steps))
    rows = [
        dataclasses.replace(r, noise=float(noise[i])) if noise[i] > 0 and _rebuilt(r) else r
        for i, r in enumerate(rows)
    ]
    paths = step_path(env, obs, seed=seed)
    rows = with_step_path(rows, paths)
    live = decide(rows, obs.physics.model, obs.physics.data, stats)
    rows = list(live.rows)
    mask = np.array([_rebuilt(r) for r in rows], dtype=bool)

    def verification(lo: int, hi: int) -> Verification:
        m = mask[lo:hi]
        error = float(np.max(checked.error[lo:hi][m])) if m.any() else 0.0
        return Verification(states=checked.states, max_abs_error=error, ok=checked.states > 0)

    keys = []
    for key in obs.keys.keys:
        lo, hi = key.offset, key.offset + key.size
        outside = 0
        if stats is not None:
            vmin, vmax = np.asarray(stats.min[lo:hi]), np.asarray(stats.max[lo:hi])
            outside = int(np.sum((vmin < key.low) | (vmax > key.high)))
        keys.append(
            ObsKeyReport(
                name=key.name,
                offset=lo,
                size=key.size,
                verification=verification(lo, hi),
                unattributed=sum(r.transform == Transform.UNATTRIBUTED for r in rows[lo:hi]),
                outside_bounds=outside,
            )
        )
    notes = []
    sample = obs.observer.call()
    if obs.keys.returned_order_differs(sample):
        notes.append(
            "the env returns its observation dict in another key order than its observation "
            "space lists; this layout follows the space's order (as FlattenObservation does)"
        )
    if noise.any():
        notes.append(
            f"{int(np.sum(noise > 0))} indices change between two reads of one state (the env "
            "adds noise at every call); they are verified within three times that spread"
        )
    notes.extend(step_notes(paths, obs.keys))
    return ObservationReport(
        size=len(rows),
        rows=tuple(rows),
        verification=verification(0, len(rows)),
        unattributed=sum(r.transform == Transform.UNATTRIBUTED for r in rows),
        dead=live.dead,
        keys=tuple(keys),
        observer=obs.observer.how,
        not_probed=tuple(f"{name}: {why}" for name, why in derived.not_probed.items()),
        notes=tuple(notes),
        idle=live.idle,
        idle_steps=live.steps,
        idle_resets=live.resets,
    )
