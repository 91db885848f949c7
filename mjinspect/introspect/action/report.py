"""The action layout of an env as a report: `action_report`, one row per action index.

It resets the env, probes it (`mjinspect.introspect.action.layout.probe_layout`) under
`mjinspect.introspect.physics.intercept_step`, resets it again and names the rows
(`mjinspect.introspect.action.names.Names`): an exception the env raises leaves the rows
``unprobed``, with the reason in the note.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import gymnasium as gym
import numpy as np

from mjinspect.introspect.action.layout import probe_layout
from mjinspect.introspect.action.names import Names, label
from mjinspect.introspect.action.order import action_order
from mjinspect.introspect.action.prober import ProbeError, Prober, one_line
from mjinspect.introspect.physics import Physics, find_physics, intercept_step
from mjinspect.introspect.report import ActionEffect, ActionReport, ActionRow, ModelReport

__all__ = ["action_report"]


def _mapping(index: int, effects: Sequence[ActionEffect], unexplained: Sequence[str]) -> str:
    if unexplained:
        return "nonlinear"
    if not effects:
        return "none"
    if len(effects) == 1:
        e = effects[0]
        plain = e.base is None and not e.offset_varies and e.clip is None and not e.shared_with
        if e.field == "ctrl" and e.element == index and plain and e.scale == 1 and e.offset == 0:
            return "ctrl"
    if all(e.base is None and not e.offset_varies for e in effects):
        return "affine"
    if all(e.base is not None for e in effects):
        return "delta"
    if all(e.offset_varies for e in effects):
        return "state"
    return "mixed"


def _row(
    index: int,
    bounds: tuple[float, float],
    mapping: str,
    effects: tuple[ActionEffect, ...],
    unexplained: tuple[str, ...],
    names: Names | None,
) -> ActionRow:
    controls = [e for e in effects if e.field == "ctrl"]
    a = component = None
    if names is not None and len(controls) == 1:
        a, component = names.actuator_of(controls[0].element)
    return ActionRow(
        index=index,
        low=bounds[0],
        high=bounds[1],
        mapping=mapping,
        effects=effects,
        unexplained=unexplained,
        actuator=None if a is None else a.label,
        actuator_named=False if a is None else a.named,
        control=component,
        target_type=None if a is None else a.target_type,
        target=None if a is None else a.target,
        qpos_adr=None if a is None else a.target_qpos_adr,
        dof_adr=None if a is None else a.target_dof_adr,
        gear=None if a is None else a.gear,
        ctrlrange=None if a is None else a.ctrlrange,
        generalized_force_range=None if a is None else a.generalized_force_range,
        force_unit=None if a is None else a.force_unit,
    )


def _unprobed(low: np.ndarray, high: np.ndarray, note: str) -> ActionReport:
    rows = tuple(
        _row(i, (float(low[i]), float(high[i])), "unprobed", (), (), None) for i in range(low.size)
    )
    return ActionReport(size=low.size, rows=rows, order_differs=False, order_note=None, note=note)


def action_report(
    env: gym.Env, model: ModelReport, *, seed: int = 0, physics: Physics | None = None
) -> ActionReport:
    """The action layout of ``env``, probed: per index, the ``MjData`` entries it moves and how.

    The env is reset with ``seed`` before and after probing.

    Args:
        env: a Gymnasium env holding MuJoCo physics, with a ``Box`` action space.
        model: the report of its model (the actuators are named from it).
        seed: the seed of the resets (and of the spread action vectors of the check).
        physics: where the env keeps its model and data (found with `find_physics` if None).

    Returns:
        One row per action index. Never raises for the env's sake: an exception from the env,
        an action space that is not a ``Box`` or a step that does not reach MuJoCo leaves the
        rows ``unprobed`` and says why in ``note``.
    """
    space = env.action_space
    if not isinstance(space, gym.spaces.Box):
        size = int(getattr(space, "n", 0) or 0)
        nan = np.full(size, np.nan)
        return _unprobed(nan, nan, f"the action space is a {type(space).__name__}, not a Box")
    low = np.asarray(space.low, dtype=np.float64).reshape(-1)
    high = np.asarray(space.high, dtype=np.float64).reshape(-1)
    physics = physics if physics is not None else find_physics(env)
    if physics is None:
        return _unprobed(low, high, "the env holds no MjModel and MjData to probe")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the env's own warnings on its first steps
        found, note = None, None
        try:
            env.reset(seed=seed)
            # the physics the env steps after its reset (a dm_control composer task compiles anew)
            physics = find_physics(env) or physics
            prober = Prober(env, physics)
            with intercept_step(prober.hook):
                found = probe_layout(prober, low, high, seed)
        except ProbeError as exc:
            note = f"could not probe the actions: {exc}"
        except Exception as exc:  # noqa: BLE001 - the env's own code failed under probing
            note = f"could not probe the actions: the env raised {one_line(exc)}"
        try:
            env.reset(seed=seed)
        except Exception as exc:  # noqa: BLE001
            extra = f"resetting the env after probing raised {one_line(exc)}"
            note = extra if note is None else f"{note}; {extra}"
    if found is None:
        return _unprobed(low, high, note or "could not probe the actions")
    note = "; ".join([*found.notes, *([note] if note else [])]) or None
    names = Names(prober, model)
    rows = []
    for i in range(low.size):
        effects = tuple(
            names.effect(e, i) for k, e in sorted(found.entries.items()) if i in e.scales
        )
        unexplained = tuple(label(prober, k) for k in found.unexplained.get(i, ()))
        mapping = _mapping(i, effects, unexplained)
        rows.append(_row(i, (float(low[i]), float(high[i])), mapping, effects, unexplained, names))
    set_each_step = tuple(
        names.effect(e, None) for _, e in sorted(found.entries.items()) if not e.scales
    )
    identity = (
        low.size == physics.model.nu
        and found.verification.ok
        and all(r.mapping == "ctrl" for r in rows)
        and not set_each_step
    )
    differs, order_note = action_order(rows)
    return ActionReport(
        size=low.size,
        rows=tuple(rows),
        order_differs=differs,
        order_note=order_note,
        identity=identity,
        probes=found.probes,
        verification=found.verification,
        set_each_step=set_each_step,
        note=note,
    )
