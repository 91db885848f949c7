"""Checking a layout: `rebuild` the observation from ``MjData``, `verify_layout` it on random
states, `mark_dead` constant indices, and `observation_report`, which does all of it.

`verify_layout` rebuilds the observation from ``MjData`` with the layout alone on many random
states and compares it with the env's own ``_get_obs()``; `observation_report` refuses
(`LayoutError`) a layout that does not rebuild it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import gymnasium
import mujoco
import numpy as np

from mjinspect.errors import LayoutError
from mjinspect.observation.fields import flat
from mjinspect.observation.probe import derive_layout, mujoco_env, observer
from mjinspect.report import ObservationReport, ObsRow, RolloutStats, Verification

__all__ = ["mark_dead", "observation_report", "rebuild", "verify_layout"]


def rebuild(rows: Sequence[ObsRow], data: mujoco.MjData) -> np.ndarray:
    """The observation computed from ``data`` with the layout alone.

    Args:
        rows: a layout, one row per index (as from `derive_layout`).
        data: the ``MjData`` to read.

    Returns:
        Array ``(len(rows),)``; ``NaN`` at unattributed indices.
    """
    out = np.full(len(rows), np.nan)
    flats: dict[str, np.ndarray] = {}

    def read(field: str, element: int) -> float:
        if field not in flats:
            flats[field] = flat(data, field)
        return float(flats[field][element])

    for row in rows:
        if row.transform == "unattributed" or row.field is None or row.element is None:
            continue
        value = read(row.field, row.element)
        if row.transform == "sin":
            value = math.sin(value)
        elif row.transform == "cos":
            value = math.cos(value)
        elif row.transform == "clip" and row.clip is not None:
            value = min(max(value, row.clip[0]), row.clip[1])
        elif row.transform == "scale" and row.scale is not None:
            value = row.scale * value
        elif row.transform == "difference" and row.minus is not None:
            value = value - read(row.minus.field, row.minus.element)
        elif row.transform != "identity":
            raise ValueError(f"rows: index {row.index} has an unknown transform {row.transform!r}")
        out[row.index] = value
    return out


def _random_state(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    rng: np.random.Generator,
    *,
    overwrite: Sequence[str],
) -> None:
    """A random, physically consistent state; then ``overwrite`` fields get random numbers."""
    qpos = model.qpos0.copy()
    for j in range(model.njnt):
        adr = int(model.jnt_qposadr[j])
        jtype = int(model.jnt_type[j])
        if jtype == mujoco.mjtJoint.mjJNT_FREE:
            qpos[adr : adr + 3] += rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            qpos[adr + 3 : adr + 7] = quat / np.linalg.norm(quat)
        elif jtype == mujoco.mjtJoint.mjJNT_BALL:
            quat = rng.normal(size=4)
            qpos[adr : adr + 4] = quat / np.linalg.norm(quat)
        elif model.jnt_limited[j]:
            qpos[adr] = rng.uniform(*model.jnt_range[j])
        elif jtype == mujoco.mjtJoint.mjJNT_HINGE:
            qpos[adr] = rng.uniform(-math.pi, math.pi)
        else:
            qpos[adr] += rng.uniform(-1.0, 1.0)
    data.qpos[:] = qpos
    data.qvel[:] = rng.normal(0.0, 8.0, model.nv)
    low, high = model.actuator_ctrlrange.T
    limited = model.actuator_ctrllimited.astype(bool)
    data.ctrl[:] = np.where(limited, rng.uniform(low, high), rng.normal(0.0, 1.0, model.nu))
    if model.na:
        data.act[:] = rng.uniform(-1.0, 1.0, model.na)
    data.time = float(rng.uniform(0.0, 10.0))
    mujoco.mj_forward(model, data)
    mujoco.mj_rnePostConstraint(model, data)  # cacc, cfrc_int, cfrc_ext
    for name in overwrite:
        array = flat(data, name)
        array[:] = rng.normal(0.0, 1.0, array.size) * 10.0 ** rng.uniform(-2.0, 3.0, array.size)


def verify_layout(
    env: gymnasium.Env, rows: Sequence[ObsRow], *, states: int = 50, seed: int = 0
) -> Verification:
    """Rebuild the observation with ``rows`` on random states and compare with ``_get_obs()``.

    Even-numbered states are physically consistent (random ``qpos`` within joint ranges and
    normalized quaternions, random ``qvel``, ``ctrl``, ``act`` and time, then ``mj_forward`` and
    ``mj_rnePostConstraint``); odd-numbered ones also overwrite every field the layout reads with
    spread random numbers, which exercises clip bounds and transforms far from typical states.
    ``MjData`` is restored exactly afterwards.

    Args:
        env: the env the layout was derived from.
        rows: its layout.
        states: how many random states to check.
        seed: seeds the one generator that draws the states.

    Returns:
        `Verification` with the largest absolute error over attributed indices. ``ok`` iff the
        layout has one row per index and every error is ≤ 1e-9 (float64 observations) or
        ≤ 1e-9 + 4·eps32·|obs| (float32 observations, which round what they copy).
    """
    unwrapped = mujoco_env(env)
    model, data = unwrapped.model, unwrapped.data
    observe = observer(unwrapped._get_obs)
    rng = np.random.default_rng(seed)
    attributed = np.array([r.transform != "unattributed" for r in rows], dtype=bool)
    read = sorted(
        {r.field for r in rows if r.field} | {r.minus.field for r in rows if r.minus is not None}
    )
    snapshot = mujoco.MjData(model)
    mujoco.mj_copyData(snapshot, model, data)
    worst, ok = 0.0, True
    try:
        with np.errstate(all="ignore"):
            dtype = np.asarray(unwrapped._get_obs()).dtype
            rtol = 4 * float(np.finfo(np.float32).eps) if dtype == np.float32 else 0.0
            for s in range(states):
                _random_state(model, data, rng, overwrite=read if s % 2 else ())
                expected = observe()
                if expected.size != len(rows):
                    return Verification(states=s + 1, max_abs_error=math.inf, ok=False)
                got = rebuild(rows, data)
                diff = np.abs(got - expected)[attributed]
                same = (got == expected)[attributed]  # equal infinities
                diff = np.where(same | (np.isnan(got) & np.isnan(expected))[attributed], 0, diff)
                diff = np.where(np.isnan(diff), math.inf, diff)  # NaN where a number was due
                if diff.size:
                    worst = max(worst, float(np.max(diff)))
                    tol = 1e-9 + rtol * np.abs(expected[attributed])
                    ok = ok and bool(np.all(diff <= tol))
    finally:
        mujoco.mj_copyData(data, model, snapshot)
    return Verification(states=states, max_abs_error=worst, ok=ok)


def mark_dead(rows: Sequence[ObsRow], stats: RolloutStats) -> tuple[ObsRow, ...]:
    """Rows with ``dead=True`` where the index stayed constant over the rollout.

    Args:
        rows: a layout.
        stats: rollout statistics of the same env (``stats.min``/``stats.max`` per index).

    Raises:
        ValueError: ``stats`` has another number of indices than ``rows``.
    """
    if len(stats.min) != len(rows):
        raise ValueError(
            f"stats: covers {len(stats.min)} observation indices, the layout has {len(rows)}"
        )
    return tuple(
        dataclasses.replace(row, dead=bool(stats.min[row.index] == stats.max[row.index]))
        for row in rows
    )


def observation_report(
    env: gymnasium.Env,
    *,
    stats: RolloutStats | None = None,
    states: int = 50,
    seed: int = 0,
) -> ObservationReport:
    """Derive, verify and (given rollout ``stats``) mark dead the observation layout of ``env``.

    Raises:
        LayoutError: the layout does not rebuild the env's observation.
    """
    rows = derive_layout(env)
    verification = verify_layout(env, rows, states=states, seed=seed)
    if not verification.ok:
        raise LayoutError(
            f"rebuilding {len(rows)} indices from MjData missed the env's _get_obs() by up to "
            f"{verification.max_abs_error:.3g} over {verification.states} random states"
        )
    if stats is not None:
        rows = mark_dead(rows, stats)
    return ObservationReport(
        size=len(rows),
        rows=tuple(rows),
        verification=verification,
        unattributed=sum(r.transform == "unattributed" for r in rows),
        dead=sum(r.dead for r in rows),
    )
