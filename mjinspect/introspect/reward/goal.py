"""Goal-conditioned rewards: ``compute_reward`` checked over the rollout and probed near the goal.

An env whose observation is a ``Dict`` with ``achieved_goal`` and ``desired_goal`` and which has
``compute_reward(achieved_goal, desired_goal, info)`` (Gymnasium Robotics' ``GoalEnv``: Fetch,
Shadow Hand, the Maze envs, Franka Kitchen) is of kind ``goal``.
``compute_reward`` is first called on every rollout step's goals and info and compared with the
reward the env returned. It is then probed around the first step's desired goal: achieved goals at
41 distances from 1e-5 to 1e3 along each goal axis (up to 16) and two random unit directions. Two
values in all make it *sparse*: along each direction the distance where it switches is bisected
to the last bit; when every direction switches at the same distance that is the threshold (the
shortest decimal in the bracket, 0.05 rather than 0.05000000000000001), and a pair of goals
exactly that far apart (first coordinates 0 and the threshold, the rest equal) says whether the
goal counts as reached at the threshold (``≤``) or not (``<``); otherwise the switch per axis is
reported (the Shadow Hand's block, whose goal holds a position and a quaternion). More values make
it *dense*: ``−w·d`` (Fetch's dense reward, w = 1), ``exp(−w·d)`` (the dense Maze), another
function of the distance alone, or one depending on more than the distance (the Shadow Hand's
``−(10·d_pos + d_rot)``). A ``Dict`` goal (Franka Kitchen's one per task) is probed key by key,
every other key put 1e3 away from its goal, and the report says whether reaching every key at
once adds up. Any list, dict or set attribute of the env that ``compute_reward`` changes while
probed (Kitchen's ``step_task_completions``) is put back afterwards.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import Env
from gymnasium.spaces import Dict

from mjinspect.introspect.numbers import shortest_decimal
from mjinspect.introspect.physics import ObsKey, ObsKeys
from mjinspect.introspect.report import GoalForm, GoalKind, GoalReward, GoalShape
from mjinspect.introspect.reward.failures import failure
from mjinspect.introspect.reward.tolerance import RELATIVE_TOLERANCE, tidy_number
from mjinspect.introspect.rollout import RandomRollout

__all__ = ["goal_function", "goal_reward", "reset_goal_shape", "termination_shape"]

_GOAL_KEYS = ("achieved_goal", "desired_goal")
_GOAL_GRID = np.geomspace(1e-5, 1e3, 41)  # distances probed along each direction
_MAX_AXES = 16
_RANDOM_DIRECTIONS = 2
_BISECTIONS = 64
_FAR = 1e3  # a distance no goal threshold reaches: the other keys of a Dict goal sit this far


def _scalar(value: Any) -> float:
    array = np.asarray(value, dtype=np.float64)
    if array.size != 1:
        raise ValueError(f"returned {array.size} numbers for one goal pair, not one")
    return float(array.reshape(-1)[0])


def goal_function(env: Env) -> Callable[..., Any] | None:
    """``env.unwrapped.compute_reward`` when ``env`` is goal-conditioned (a ``Dict`` observation
    with ``achieved_goal`` and ``desired_goal``, and a ``compute_reward`` taking both and info)."""
    space = env.observation_space
    if not isinstance(space, Dict) or not all(k in space.spaces for k in _GOAL_KEYS):
        return None
    compute = getattr(env.unwrapped, "compute_reward", None)
    if not callable(compute):
        return None
    try:
        parameters = inspect.signature(compute).parameters.values()
    except (TypeError, ValueError):
        return compute
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    positional = sum(p.kind in kinds for p in parameters)
    variadic = any(p.kind is inspect.Parameter.VAR_POSITIONAL for p in parameters)
    return compute if positional >= 3 or variadic else None


def reset_goal_shape(env: Env, obs: Any, info: Any, seed: int = 0) -> GoalShape | None:
    """How ``env``'s ``compute_reward`` depends on the goal distance, probed (as
    `goal_reward` probes it) around the desired goal of ``obs`` — a reset's observation, its
    ``info`` passed to every call; for an env built to measure one claim (another reward
    variant's) without a rollout. None when the env is not goal-conditioned, its desired goal
    is not one array, or ``compute_reward`` raises (the env's own code)."""
    compute = goal_function(env)
    desired = obs.get("desired_goal") if isinstance(obs, dict) else None
    if compute is None or not isinstance(desired, np.ndarray):
        return None

    def reward(a: np.ndarray, d: np.ndarray) -> float:
        return _scalar(compute(a, d, info))

    try:
        return _probe_shape(reward, desired, None, np.random.default_rng(seed))
    except Exception:  # noqa: BLE001 - the env's own code
        return None


def termination_shape(env: Env, seed: int = 0) -> GoalShape | None:
    """How ``env.unwrapped.compute_terminated(achieved_goal, desired_goal, info)`` depends on
    the distance between the two goals, probed as ``compute_reward`` is (`_probe_shape`, on
    1.0 for terminated and 0.0 for not) around the desired goal of a seeded reset: a threshold
    (with ``≤`` or ``<``) where it terminates near the goal, ``constant`` where it never does.
    None when the env is not goal-conditioned, has no ``compute_terminated`` or its desired goal
    is not one array (Franka Kitchen's per-task ``Dict``)."""
    space = env.observation_space
    compute = getattr(env.unwrapped, "compute_terminated", None)
    if not isinstance(space, Dict) or not all(k in space.spaces for k in _GOAL_KEYS):
        return None
    if not callable(compute):
        return None
    obs, info = env.reset(seed=seed)
    base = obs["desired_goal"]
    if not isinstance(base, np.ndarray):
        return None

    def terminated(achieved: np.ndarray, desired: np.ndarray) -> float:
        return 1.0 if bool(compute(achieved, desired, dict(info))) else 0.0

    return _probe_shape(terminated, base.astype(np.float64), None, np.random.default_rng(seed))


def _goal_leaves(obs_keys: ObsKeys, top: str) -> list[ObsKey]:
    return [k for k in obs_keys.keys if k.name == top or str(k.name).startswith(top + "/")]


def _goal_value(leaves: list[ObsKey], top: str, vector: np.ndarray) -> Any:
    """One goal (``top`` = achieved_goal or desired_goal) of a flat observation, shaped as the
    env returns it: an array, or a (nested) dict of arrays."""
    if len(leaves) == 1 and leaves[0].name == top:
        key = leaves[0]
        return vector[key.offset : key.offset + key.size].reshape(key.shape).copy()
    out: dict[str, Any] = {}
    for key in leaves:
        path = str(key.name)[len(top) + 1 :].split("/")
        node = out
        for part in path[:-1]:
            node = node.setdefault(part, {})
        node[path[-1]] = vector[key.offset : key.offset + key.size].reshape(key.shape).copy()
    return out


def _with_leaf(goal: Any, path: list[str], value: np.ndarray) -> Any:
    """A copy of a dict goal with the leaf at ``path`` replaced."""
    if not path:
        return value
    out = dict(goal)
    out[path[0]] = _with_leaf(goal[path[0]], path[1:], value)
    return out


def _snapshot_containers(obj: Any) -> dict[str, Any]:
    # compute_reward may keep state in plain containers (Franka Kitchen's step_task_completions)
    saved = {}
    for name, value in vars(obj).items():
        if isinstance(value, (list, dict, set)):
            saved[name] = (value, copy.copy(value))
    return saved


def _restore_containers(saved: dict[str, Any]) -> None:
    for original, contents in saved.values():
        if isinstance(original, list):
            original[:] = contents
        else:
            original.clear()
            original.update(contents)


def _first_switch(row: np.ndarray, reached: float) -> int | None:
    """The first grid index leaving ``reached`` if the row never comes back, else None."""
    away = np.flatnonzero(row != reached)
    if away.size == 0 or np.any(row[away[0] :] == reached):
        return None
    return int(away[0])


def _shortest_between(low: float, high: float) -> float:
    """The shortest decimal between ``low`` and ``high`` (near their midpoint)."""
    middle = 0.5 * (low + high)
    return shortest_decimal(middle, lambda v: low <= v <= high, fallback=middle)


def _at_threshold(
    reward: Callable[[np.ndarray, np.ndarray], float],
    flat: np.ndarray,
    shape: tuple[int, ...],
    reached: float,
    not_reached: float,
    shortest: float,
) -> tuple[float, bool | None]:
    """The threshold and whether a goal exactly that far counts as reached (``d ≤ t``: True,
    ``d < t``: False, None when that cannot be told).

    Goals whose first coordinates are 0 and ``t``, the others equal, are exactly ``t`` apart in
    floating point; at ``t`` and the next float beyond (or before) it the reward must switch.
    """
    zero = flat.copy()
    zero[0] = 0.0
    desired = zero.reshape(shape)
    if reward(desired, desired) != reached:
        return tidy_number(shortest), None
    moved = zero.copy()

    def near(d: float) -> float:
        moved[0] = d
        return reward(moved.reshape(shape), desired)

    for candidate in dict.fromkeys((tidy_number(shortest), shortest)):
        at = near(candidate)
        if at == reached and near(np.nextafter(candidate, np.inf)) == not_reached:
            return candidate, True
        if at == not_reached and near(np.nextafter(candidate, -np.inf)) == reached:
            return candidate, False
    return tidy_number(shortest), None


def _probe_shape(
    reward: Callable[[np.ndarray, np.ndarray], float],
    base: np.ndarray,
    key: str | None,
    rng: np.random.Generator,
) -> GoalShape:
    """Classify ``reward(achieved, desired)`` (one goal's) as a function of the distance
    between the two, probed around the desired goal ``base``.

    Directions: each goal axis (up to 16) and two random unit vectors; along each, the distances
    of `_GOAL_GRID`, then a bisection for a sparse reward's switch.
    """
    flat = base.reshape(-1).astype(np.float64)
    shape = base.shape
    n_axes = min(flat.size, _MAX_AXES)
    directions = [np.eye(flat.size)[i] for i in range(n_axes)]
    for _ in range(_RANDOM_DIRECTIONS if flat.size > 1 else 0):
        u = rng.normal(size=flat.size)
        directions.append(u / np.linalg.norm(u))

    def evaluate(achieved: np.ndarray) -> float:
        return reward(achieved.reshape(shape), base)

    def at(u: np.ndarray, d: float) -> float:
        return evaluate(flat + d * u)

    at_goal = evaluate(flat)
    table = np.array([[at(u, d) for d in _GOAL_GRID] for u in directions])
    seen = np.unique(np.concatenate(([at_goal], table.ravel())))
    if not np.all(np.isfinite(seen)):
        return GoalShape(key=key, size=flat.size, kind=GoalKind.UNKNOWN)
    if seen.size == 1:
        return GoalShape(
            key=key, size=flat.size, kind=GoalKind.CONSTANT, reached=tidy_number(at_goal)
        )
    if seen.size == 2:
        reached = at_goal
        not_reached = float(seen[seen != reached][0])
        switches: list[tuple[float, float] | None] = []
        for u, row in zip(directions, table, strict=True):
            j = _first_switch(row, reached)
            if j is None:
                switches.append(None)
                continue
            low, high = (float(_GOAL_GRID[j - 1]) if j else 0.0), float(_GOAL_GRID[j])
            for _ in range(_BISECTIONS):
                mid = 0.5 * (low + high)
                if mid in (low, high):
                    break
                low, high = (mid, high) if at(u, mid) == reached else (low, mid)
            switches.append((low, high))
        found = [s for s in switches if s is not None]
        lows, highs = [s[0] for s in found], [s[1] for s in found]
        one = len(found) == len(switches) and max(highs) - min(lows) <= 1e-9 * max(highs)
        if not one:
            per_axis = tuple(
                None if s is None else tidy_number(_shortest_between(*s)) for s in switches[:n_axes]
            )
            return GoalShape(
                key=key,
                size=flat.size,
                kind=GoalKind.SPARSE,
                reached=tidy_number(reached),
                not_reached=tidy_number(not_reached),
                per_axis=per_axis,
            )
        # The bracket is as wide as the rounding of ``desired + d·u`` (an ulp of the goal's
        # coordinates), so 0.05 may sit just outside it: try the 12-digit value first.
        shortest = _shortest_between(min(lows), max(highs))
        threshold, inclusive = _at_threshold(reward, flat, shape, reached, not_reached, shortest)
        return GoalShape(
            key=key,
            size=flat.size,
            kind=GoalKind.SPARSE,
            threshold=threshold,
            inclusive=inclusive,
            reached=tidy_number(reached),
            not_reached=tidy_number(not_reached),
        )
    grid = _GOAL_GRID[None, :]
    # a few distances along the first axis: 1e-3, 1e-1 and 10
    picks = [int(np.argmin(np.abs(_GOAL_GRID - d))) for d in (1e-3, 1e-1, 1e1)]
    samples = tuple((float(f"{_GOAL_GRID[j]:.6g}"), tidy_number(table[0, j])) for j in picks)
    one_d = np.allclose(table, table[0], rtol=1e-9, atol=1e-12)
    if one_d:
        middle = int(np.argmin(np.abs(_GOAL_GRID - 1.0)))
        linear = -table[0, middle] / _GOAL_GRID[middle]
        if at_goal == 0 and np.allclose(table, -linear * grid, rtol=1e-9, atol=1e-12):
            return GoalShape(
                key=key,
                size=flat.size,
                kind=GoalKind.DENSE,
                form=GoalForm.NEGATIVE_DISTANCE,
                scale=tidy_number(linear),
            )
        with np.errstate(divide="ignore"):
            rate = -np.log(table[0, middle]) / _GOAL_GRID[middle] if table[0, middle] > 0 else 0
        if (
            at_goal == 1
            and rate > 0
            and np.allclose(table, np.exp(-rate * grid), rtol=1e-9, atol=1e-12)
        ):
            return GoalShape(
                key=key,
                size=flat.size,
                kind=GoalKind.DENSE,
                form=GoalForm.EXP_NEGATIVE_DISTANCE,
                scale=tidy_number(rate),
            )
    return GoalShape(
        key=key,
        size=flat.size,
        kind=GoalKind.DENSE,
        form=GoalForm.DISTANCE_FUNCTION if one_d else GoalForm.OTHER,
        samples=((0.0, tidy_number(at_goal)), *samples),
    )


def _goal_check(
    compute: Callable[..., Any],
    data: RandomRollout,
    leaves: dict[str, list[ObsKey]],
    tolerance: float,
) -> tuple[int, int, float]:
    """Compare ``compute_reward`` at every rollout step with the env's reward.

    Returns:
        ``(steps, mismatches, max_abs_residual)``.
    """
    rows = data.step_observations
    residual = np.empty(rows.shape[0])
    for t, row in enumerate(rows):
        achieved = _goal_value(leaves["achieved_goal"], "achieved_goal", row)
        desired = _goal_value(leaves["desired_goal"], "desired_goal", row)
        info = data.infos[t] if t < len(data.infos) else {}
        residual[t] = _scalar(compute(achieved, desired, info)) - data.rewards[t]
    residual = np.abs(residual)
    return int(rows.shape[0]), int(np.count_nonzero(residual > tolerance)), float(residual.max())


def goal_reward(
    compute: Callable[..., Any], data: RandomRollout, seed: int
) -> tuple[GoalReward | None, tuple[str, ...]]:
    """Probe a goal-conditioned reward (see the module docstring).

    Returns:
        The `GoalReward` (None if nothing could be computed) and what could not be computed.
    """
    problems: list[str] = []
    obs_keys = data.obs_keys
    assert obs_keys is not None
    leaves = {top: _goal_leaves(obs_keys, top) for top in _GOAL_KEYS}
    tolerance = RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(data.rewards))))
    try:
        steps, mismatches, residual = _goal_check(compute, data, leaves, tolerance)
    except Exception as exc:  # the env's own code
        problems.append(failure("comparing compute_reward with the reward over the rollout", exc))
        steps, mismatches, residual = 0, 0, float("nan")
    row = data.step_observations[0]
    desired = _goal_value(leaves["desired_goal"], "desired_goal", row)
    info = data.infos[0] if data.infos else {}
    rng = np.random.default_rng(seed)
    parts: list[GoalShape] = []
    unreached = additive = None
    saved = _snapshot_containers(compute.__self__) if hasattr(compute, "__self__") else {}
    try:
        if isinstance(desired, np.ndarray):
            parts.append(
                _probe_shape(lambda a, d: _scalar(compute(a, d, info)), desired, None, rng)
            )
        else:
            paths = [str(k.name).split("/")[1:] for k in leaves["desired_goal"]]
            far = desired
            for path in paths:
                leaf = _leaf(desired, path)
                far = _with_leaf(far, path, leaf + _FAR * np.eye(leaf.size)[0].reshape(leaf.shape))
            unreached = _scalar(compute(far, desired, info))
            for path in paths:

                def one_key(a: np.ndarray, d: np.ndarray, path: list[str] = path) -> float:
                    achieved_all = _with_leaf(far, path, a)
                    return _scalar(compute(achieved_all, _with_leaf(desired, path, d), info))

                parts.append(_probe_shape(one_key, _leaf(desired, path), "/".join(path), rng))
            gains = [p.reached - unreached for p in parts if p.reached is not None]
            everything = _scalar(compute(desired, desired, info))
            additive = bool(np.isclose(everything, unreached + sum(gains), rtol=1e-9, atol=1e-12))
            unreached = tidy_number(unreached)
    except Exception as exc:  # the env's own code
        problems.append(failure("probing compute_reward with goals at chosen distances", exc))
        parts = []
    finally:
        _restore_containers(saved)
    if steps == 0 and not parts:
        return None, tuple(problems)
    goal = GoalReward(
        function="env.unwrapped.compute_reward(achieved_goal, desired_goal, info)",
        parts=tuple(parts),
        unreached=unreached,
        additive=additive,
        steps=steps,
        mismatches=mismatches,
        max_abs_residual=residual,
        ok=steps > 0 and mismatches == 0,
        note="",
    )
    return dataclasses.replace(goal, note=_goal_note(goal)), tuple(problems)


def _leaf(goal: Any, path: list[str]) -> np.ndarray:
    for part in path:
        goal = goal[part]
    return np.asarray(goal, dtype=np.float64)


def _distance(key: str | None) -> str:
    if key is None:
        return "‖achieved_goal − desired_goal‖"
    return f"‖achieved_goal[{key}] − desired_goal[{key}]‖"


def _shape_text(part: GoalShape, unreached: float | None = None) -> str:
    """``part`` in words; ``unreached`` (a Dict goal's) makes a sparse key read as a gain."""
    d = _distance(part.key)
    if part.kind is GoalKind.CONSTANT:
        return f"{part.reached:g} whatever {d}"
    if part.kind is GoalKind.SPARSE:
        if part.threshold is not None:
            compare = {True: "≤", False: "<", None: "within"}[part.inclusive]
            if unreached is not None and part.reached is not None:
                gain = tidy_number(part.reached - unreached)
                return f"{gain:+g} when {d} {compare} {part.threshold:g}"
            return (
                f"sparse: {part.not_reached:g} unless {d} {compare} {part.threshold:g}, "
                f"then {part.reached:g}"
            )
        axes = ", ".join(
            f"axis {i}: {'none' if t is None else f'{t:g}'}" for i, t in enumerate(part.per_axis)
        )
        return (
            f"sparse: {part.reached:g} near the goal, else {part.not_reached:g}, but the switch "
            f"is not at one value of {d} (distance of the switch along each goal axis: {axes})"
        )
    if part.kind is GoalKind.DENSE:
        scale = "" if part.scale in (None, 1) else f"{part.scale:g}·"
        if part.form is GoalForm.NEGATIVE_DISTANCE:
            return f"dense: −{scale}{d}"
        if part.form is GoalForm.EXP_NEGATIVE_DISTANCE:
            return f"dense: exp(−{scale}{d})"
        samples = ", ".join(f"{v:g} at {dist:g}" for dist, v in part.samples)
        if part.form == "distance_function":
            return f"dense: a function of {d} alone ({samples})"
        return f"dense, and not a function of {d} alone (along axis 0: {samples})"
    return "of no form found by probing"


def _goal_note(goal: GoalReward) -> str:
    if len(goal.parts) == 1 and goal.parts[0].key is None:
        text = "goal-conditioned: reward = compute_reward(achieved_goal, desired_goal, info), "
        text += _shape_text(goal.parts[0])
    elif goal.parts:
        reaching = [p for p in goal.parts if p.kind is not GoalKind.CONSTANT]
        ignored = [p.key for p in goal.parts if p.kind is GoalKind.CONSTANT]
        text = (
            "goal-conditioned, one goal per key: reward = compute_reward(achieved_goal, "
            f"desired_goal, info), {goal.unreached:g} with every key away from its goal"
        )
        # keys that switch the same way read as one clause: "+1 for each of a, b when …"
        groups: dict[tuple, list[GoalShape]] = {}
        for p in reaching:
            same = (p.kind, p.threshold, p.inclusive, p.reached) if p.threshold else (id(p),)
            groups.setdefault(same, []).append(p)
        clauses = []
        for members in groups.values():
            if len(members) == 1:
                clauses.append(_shape_text(members[0], goal.unreached))
                continue
            first = members[0]
            assert first.reached is not None and goal.unreached is not None
            compare = {True: "≤", False: "<", None: "within"}[first.inclusive]
            names = ", ".join(str(p.key) for p in members)
            clauses.append(
                f"{tidy_number(first.reached - goal.unreached):+g} for each key k of {names} "
                f"with ‖achieved_goal[k] − desired_goal[k]‖ {compare} {first.threshold:g}"
            )
        if clauses:
            text += "; " + "; ".join(clauses)
        if ignored:
            text += "; unaffected by " + ", ".join(str(k) for k in ignored)
        if goal.additive is not None:
            text += (
                "; reaching every key at once adds up"
                if goal.additive
                else "; reaching every key at once does not add up"
            )
    else:
        text = "goal-conditioned: reward = compute_reward(achieved_goal, desired_goal, info)"
    if goal.steps:
        if goal.ok:
            text += f"; it equals the env's reward at every one of {goal.steps} rollout steps"
        else:
            text += (
                f"; it differs from the env's reward at {goal.mismatches} of {goal.steps} "
                f"rollout steps (largest difference {goal.max_abs_residual:.3g})"
            )
    return text + "."
