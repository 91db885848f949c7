"""Reward terms, their weights, the sums-to-reward check, and termination/reset facts of an env.

Everything here is measured on the live env (any Gymnasium env holding MuJoCo physics:
`mjinspect.introspect.physics.find_physics`), never looked up in a per-env table. The report's
``kind`` says which of four explanations the reward has: ``terms`` (info terms that sum to it),
``goal`` (a goal-conditioned ``compute_reward``), ``info`` (info values, some weighted sum of which
equals it) or ``none`` (info reports nothing it is made of); ``summary`` says it in one sentence.

**Terms.** Gymnasium's MuJoCo envs report reward components in the ``info`` dict of each step, but
under no single convention: v5 uses ``reward_forward``, ``reward_ctrl``, ``reward_contact``,
``reward_survive``, ``reward_dist``, ``reward_near``, ``reward_linup``, ``reward_quadctrl``,
``reward_impact``; InvertedDoublePendulum-v5 adds ``distance_penalty`` and ``velocity_penalty``;
v4 uses ``reward_run``, ``reward_fwd``, ``reward_linvel``, ``reward_alive``, ``forward_reward`` (a
duplicate of ``reward_forward``) and ``x_velocity`` (equal to the forward term when its weight is
1); Hopper-v4, Walker2d-v4, InvertedPendulum-v4 and InvertedDoublePendulum-v4 report no reward
terms at all. The rule used here: a *candidate* is a real scalar ``info`` key whose name, split at
``_`` and other non-alphanumerics, contains one of the tokens ``reward``, ``rew``, ``cost``,
``penalty``, ``bonus`` (`is_reward_like`). Which candidates make up the reward is then decided from
data: every subset (coefficient 1 each) plus a free constant is tested against the reward over a
seeded random rollout, and a subset *fits* when ``|reward - sum(subset) - constant| <= 1e-6 ·
max(1, max |reward|)`` at every step. Among fitting subsets the one with no constant wins, then the
larger one (a term that happened to be zero still belongs to the sum), then the one with more
``reward*``-prefixed keys (so ``reward_forward`` beats its duplicate ``forward_reward``), then
``info`` order. Any scalar info key outside the sum that equals a summed term at every step is
reported as an alias. If no subset fits, the closest is reported with ``ok=False``: Hopper-v4 has
no candidates, and Ant-v4 with ``use_contact_forces=True`` overwrites ``reward_ctrl`` with the
contact cost, so its info genuinely does not add up. HumanoidStandup's reward has a ``+1`` that
info omits: it shows up as ``constant``. The reward is of kind ``terms`` when the fitting subset
uses every candidate that is not an alias, or when no subset fits and no weighted sum of the info
values does either (Ant-v4's contact case: terms that fail to sum).

**Info values.** When candidates fit only by leaving others out, or no subset fits, the info keys
are not terms of a sum: Meta-World reports ``near_object``, ``grasp_success``, ``grasp_reward``,
``in_place_reward``, ``obj_to_target``, ``unscaled_reward`` and ``success``, and its reward equals
``unscaled_reward`` (and ``10 · in_place_reward`` for reach-v3). Every real scalar info value is
then fitted: constant columns and duplicates are set aside, least squares ``reward ≈ Σ wᵢ·infoᵢ +
c`` is tried over every subset of the rest, smallest first (up to 10 keys; beyond, subsets of up
to 3 keys and all of them), and the smallest subsets that fit within the tolerance above are
reported (`InfoFit`: no constant first, then unit weights). If one does, the kind is ``info``; if
none does and there are no candidates, the kind is ``none`` and the summary says plainly that the
env reports no reward terms, with the range the reward was observed in (Adroit's info carries only
``success``). A dm_control suite task (found as a ``dm_control.suite`` task next to the physics)
declares rewards in [0, 1] per step: the summary says whether the rollout stayed inside.

**Goal-conditioned rewards.** An env whose observation is a ``Dict`` with ``achieved_goal`` and
``desired_goal`` and which has ``compute_reward(achieved_goal, desired_goal, info)`` (Gymnasium
Robotics' ``GoalEnv``: Fetch, Shadow Hand, the Maze envs, Franka Kitchen) is of kind ``goal``.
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

**Env code that raises.** Replays, probes and source reading call the env's own code; an exception
there is caught and named in ``not_computed``, and the rest of the report is kept.

**Weights.** Constructor kwargs come from the ``__init__`` signatures of the unwrapped env's class
and its ``MujocoEnv`` subclass bases; the value in use is the instance attribute ``_<name>`` (or a
plain ``<name>`` data attribute) if the env stored one, else ``env.spec.kwargs``, else the
signature default. A kwarg is *weight-like* when its name has one of the tokens ``weight``,
``reward``, ``cost``, ``penalty``, ``bonus``. A term is tied to a weight kwarg only by experiment:
the stored attribute is changed in place, the same seeded actions are replayed from the same
seeded reset, and the tie holds when the observations are unchanged (the weight does not touch the
dynamics), the term scales exactly with the weight, and the reward changes by exactly the term's
change. HumanoidStandup-v5's ``uph_cost_weight``, for instance, is accepted but never used by its
reward, and stays untied.

**Termination and reset.** ``terminate_when_unhealthy``, every ``healthy_*_range`` kwarg,
``reset_noise_scale`` (values in use, as above), ``max_episode_steps`` from the spec or the
``TimeLimit`` wrapper, and the fraction of random-policy episodes that end by termination rather
than truncation.

**Source.** The source text of ``_get_obs``, ``step`` and ``reset_model`` and, recursively, of every
method, property and same-module function they reference (``self._get_rew``,
``self.control_cost``, ``self.healthy_reward``, ``self.is_healthy``, ``mass_center`` …), as
defined on the env's class or its ``MujocoEnv`` bases; the generic ``gymnasium.Env`` API
(``render``, ``close`` …) is not followed.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import itertools
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import Env
from gymnasium.spaces import Dict

from mjinspect.introspect.constructor import (
    Kwarg,
    constructor_arguments,
    max_episode_steps,
    plain,
)
from mjinspect.introspect.physics import ObsKey, ObsKeys, Physics, find_physics
from mjinspect.introspect.report import (
    GoalForm,
    GoalKind,
    GoalReward,
    GoalShape,
    InfoFit,
    InfoValue,
    RewardKind,
    RewardReport,
    RewardTerm,
    RolloutStats,
    SumCheck,
    Termination,
    TermStats,
    WeightedSum,
)
from mjinspect.introspect.rollout import (
    RandomRollout,
    dict_keys,
    episode_bounds,
    is_real_scalar,
    random_actions,
    random_rollout,
    summarize,
)
from mjinspect.introspect.source import env_source

__all__ = [
    "reward_report",
    "reward_report_and_stats",
    "is_reward_like",
    "is_weight_kwarg",
]

_TERM_TOKENS = frozenset({"reward", "rew", "cost", "penalty", "bonus"})
_WEIGHT_TOKENS = _TERM_TOKENS | {"weight"}
_RELATIVE_TOLERANCE = 1e-6
_REPLAY_STEPS = 32
_MAX_SUBSET_CANDIDATES = 16


def _tokens(name: str) -> set[str]:
    return {t for t in re.split(r"[^0-9a-z]+", name.lower()) if t}


def is_reward_like(key: str) -> bool:
    """Whether an ``info`` key's name marks it as a reward component (see the module docstring)."""
    return bool(_tokens(key) & _TERM_TOKENS)


def is_weight_kwarg(name: str, value: Any) -> bool:
    """Whether a constructor kwarg looks like a reward weight: a name token and a value that is
    neither a bool nor a string (Meta-World's ``reward_function_version="v2"`` is no weight)."""
    return bool(_tokens(name) & _WEIGHT_TOKENS) and not isinstance(
        value, (bool, np.bool_, str, bytes)
    )


# --------------------------------------------------------------------------- the sum check


def _stats(values: np.ndarray) -> TermStats:
    return TermStats(
        mean=float(np.mean(values)),
        std=float(np.std(values)),
        min=float(np.min(values)),
        max=float(np.max(values)),
    )


def _tidy(constant: float, tolerance: float) -> float:
    # Twelve significant digits: far below the tolerance, and +1 reads as 1.0, not 0.9999999999998.
    return 0.0 if abs(constant) <= tolerance else float(f"{constant:.12g}")


def _decompose(
    rewards: np.ndarray, values: np.ndarray, keys: tuple[str, ...]
) -> tuple[tuple[int, ...], float, float, bool]:
    """Choose the candidate columns whose sum (plus a constant) is the reward.

    Args:
        rewards: ``(steps,)``.
        values: ``(steps x n)``, one column per candidate key.
        keys: the ``n`` candidate keys.

    Returns:
        ``(columns, constant, max_abs_residual, ok)``.
    """
    tolerance = _RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(rewards))))
    n = len(keys)
    if n > _MAX_SUBSET_CANDIDATES:
        # Too many subsets to try: test only all of them and the reward*-prefixed ones.
        prefixed = sum(1 << i for i, k in enumerate(keys) if k.startswith("reward"))
        masks = np.array(sorted({0, (1 << n) - 1, prefixed}), dtype=np.int64)
    else:
        masks = np.arange(1 << n, dtype=np.int64)
    prefixed_bits = np.array([k.startswith("reward") for k in keys], dtype=bool)
    best: tuple | None = None
    for chunk in np.array_split(masks, max(1, masks.size // 256)):
        selection = ((chunk[:, None] >> np.arange(n)) & 1).astype(np.float64)  # (m x n)
        residual = rewards[:, None] - values @ selection.T  # (steps x m)
        constants = residual.mean(axis=0)
        deviation = np.max(np.abs(residual - constants), axis=0)
        deviation = np.where(np.isnan(deviation), np.inf, deviation)
        for j, mask in enumerate(chunk.tolist()):
            columns = tuple(i for i in range(n) if mask >> i & 1)
            fits = deviation[j] <= tolerance
            has_constant = abs(constants[j]) > tolerance
            # Lower is better: fitting, no constant, more terms, more reward*-keys, info order.
            rank = (
                not fits,
                0.0 if fits else float(deviation[j]),
                fits and has_constant,
                -len(columns),
                -int(prefixed_bits[list(columns)].sum()),
                columns,
            )
            if best is None or rank < best[0]:
                best = (rank, columns, float(constants[j]))
    assert best is not None
    _, columns, constant = best
    # A constant is claimed only as part of a fit; a failed check reports the plain residual.
    fits = not best[0][0]
    constant = _tidy(constant, tolerance) if fits else 0.0
    residual = rewards - values[:, list(columns)].sum(axis=1) - constant
    max_abs = float(np.max(np.abs(residual)))
    return columns, constant, max_abs, bool(max_abs <= tolerance)


def _aliases(data: RandomRollout, summed: tuple[str, ...]) -> dict[str, str]:
    # Another key equal to a summed term at every step is a duplicate, not a further term.
    aliases: dict[str, str] = {}
    index = {k: i for i, k in enumerate(data.info_keys)}
    for key in data.info_keys:
        if key in summed:
            continue
        column = data.info_values[:, index[key]]
        if not np.any(column != 0):
            continue
        for term in summed:
            if np.allclose(column, data.info_values[:, index[term]], rtol=1e-12, atol=0.0):
                aliases[key] = term
                break
    return aliases


def _note(
    summed: tuple[str, ...],
    candidates: tuple[str, ...],
    aliases: dict[str, str],
    constant: float,
    ok: bool,
    max_abs: float,
) -> str:
    if not candidates:
        text = "info reports no reward-like keys, so the reward cannot be decomposed from info"
        if ok:
            text += f"; the reward was the constant {constant:g} at every step"
        return text + "."
    terms = " + ".join(summed) if summed else "nothing"
    if ok:
        text = f"reward = {terms}"
        if constant:
            text += f" + {constant:g} (a constant info does not report)"
    else:
        text = (
            "no subset of the reward-like info keys (" + ", ".join(candidates) + "), each with "
            "coefficient 1 plus a constant, sums to the reward; the closest, " + terms + ", "
            f"leaves a residual up to {max_abs:.3g}"
        )
    if aliases:
        groups: dict[str, list[str]] = {}
        for key, term in aliases.items():
            groups.setdefault(term, []).append(key)
        text += "; " + "; ".join(
            f"{', '.join(keys)} {'equals' if len(keys) == 1 else 'equal'} {term} at every step"
            for term, keys in groups.items()
        )
    unused = [k for k in candidates if k not in summed and k not in aliases]
    if unused:
        text += "; left out of the sum: " + ", ".join(unused)
    return text + "."


# --------------------------------------------------------------------------- weight binding


@dataclass(frozen=True)
class _Replay:
    observations: np.ndarray  # (n x obs_dim)
    rewards: np.ndarray  # (n,)
    terms: np.ndarray  # (n x len(keys)), NaN where a step lacked the key


def _replay(env: Env, actions: np.ndarray | None, names: tuple[str, ...], seed: int) -> _Replay:
    """Reset with ``seed`` and step the unwrapped env through ``actions``, never resetting."""
    env.action_space.seed(seed)
    env.reset(seed=seed)
    # The unwrapped step: wrappers keep their own counters, and nothing here may reset mid-replay.
    step, sample = env.unwrapped.step, env.action_space.sample
    keys = dict_keys(env)
    observations, rewards, terms = [], [], []
    nan = float("nan")
    for t in range(_REPLAY_STEPS):
        obs, reward, _, _, info = step(sample() if actions is None else actions[t])
        flat = np.asarray(obs, dtype=np.float64) if keys is None else keys.flatten(obs)
        observations.append(flat.ravel())
        rewards.append(float(reward))
        terms.append([info.get(k, nan) for k in names])
    return _Replay(
        np.asarray(observations), np.asarray(rewards), np.asarray(terms, dtype=np.float64)
    )


def _bind_weights(
    env: Env, kwargs: dict[str, Kwarg], terms: tuple[str, ...], seed: int
) -> dict[str, str]:
    """Tie each info term to the weight kwarg it is proportional to, by replaying with it changed.

    Returns:
        ``{term: kwarg}`` for the terms tied to exactly one weight kwarg.
    """
    inner = env.unwrapped
    weights = [
        kw
        for kw in kwargs.values()
        if kw.attribute is not None
        and is_weight_kwarg(kw.name, kw.value)
        and is_real_scalar(kw.value)
    ]
    if not weights or not terms:
        return {}
    actions = random_actions(env, _REPLAY_STEPS, np.random.default_rng(seed))
    base = _replay(env, actions, terms, seed)
    matches: dict[str, list[str]] = {t: [] for t in terms}
    for kw in weights:
        assert kw.attribute is not None
        value = float(kw.value)
        # Halving, not doubling: a cost clipped from above (Humanoid-v5's contact_cost_range)
        # stays below its clip, so the proportionality can show.
        high = value if value != 0 else 1.0
        low = 0.5 * high
        runs = {value: base}
        try:
            for trial in (high, low):
                if trial not in runs:
                    setattr(inner, kw.attribute, trial)
                    runs[trial] = _replay(env, actions, terms, seed)
        finally:
            setattr(inner, kw.attribute, kw.value)
        a, b = runs[high], runs[low]
        if not np.array_equal(a.observations, b.observations):
            continue  # the kwarg changes the dynamics: not a pure weight
        for i, term in enumerate(terms):
            ta, tb = a.terms[:, i], b.terms[:, i]
            scale = max(1.0, float(np.max(np.abs(ta))))
            if (
                np.any(ta != 0)
                and np.allclose(tb, 0.5 * ta, rtol=_RELATIVE_TOLERANCE, atol=1e-12 * scale)
                and np.allclose(
                    b.rewards - a.rewards,
                    tb - ta,
                    rtol=_RELATIVE_TOLERANCE,
                    atol=_RELATIVE_TOLERANCE * scale,
                )
            ):
                matches[term].append(kw.name)
    return {t: names[0] for t, names in matches.items() if len(names) == 1}


# --------------------------------------------------------------------------- env code may raise


def _failure(what: str, exc: BaseException) -> str:
    message = " ".join(str(exc).split())
    if len(message) > 200:
        message = message[:197] + "..."
    return f"{what}: the env raised {type(exc).__name__}" + (f": {message}" if message else "")


def _scalar(value: Any) -> float:
    array = np.asarray(value, dtype=np.float64)
    if array.size != 1:
        raise ValueError(f"returned {array.size} numbers for one goal pair, not one")
    return float(array.reshape(-1)[0])


def _tidy_number(value: float) -> float:
    """Twelve significant digits: 10.000000000000002 reads as 10.0, -0.0 as 0.0."""
    return float(f"{value:.12g}") + 0.0


# --------------------------------------------------------------------------- goal-conditioned

_GOAL_KEYS = ("achieved_goal", "desired_goal")
_GOAL_GRID = np.geomspace(1e-5, 1e3, 41)  # distances probed along each direction
_MAX_AXES = 16
_RANDOM_DIRECTIONS = 2
_BISECTIONS = 64
_FAR = 1e3  # a distance no goal threshold reaches: the other keys of a Dict goal sit this far


def _goal_function(env: Env) -> Callable[..., Any] | None:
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
    for digits in range(1, 18):
        value = float(f"{0.5 * (low + high):.{digits}g}")
        if low <= value <= high:
            return value
    return 0.5 * (low + high)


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
        return _tidy_number(shortest), None
    moved = zero.copy()

    def near(d: float) -> float:
        moved[0] = d
        return reward(moved.reshape(shape), desired)

    for candidate in dict.fromkeys((_tidy_number(shortest), shortest)):
        at = near(candidate)
        if at == reached and near(np.nextafter(candidate, np.inf)) == not_reached:
            return candidate, True
        if at == not_reached and near(np.nextafter(candidate, -np.inf)) == reached:
            return candidate, False
    return _tidy_number(shortest), None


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
            key=key, size=flat.size, kind=GoalKind.CONSTANT, reached=_tidy_number(at_goal)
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
                None if s is None else _tidy_number(_shortest_between(*s))
                for s in switches[:n_axes]
            )
            return GoalShape(
                key=key,
                size=flat.size,
                kind=GoalKind.SPARSE,
                reached=_tidy_number(reached),
                not_reached=_tidy_number(not_reached),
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
            reached=_tidy_number(reached),
            not_reached=_tidy_number(not_reached),
        )
    grid = _GOAL_GRID[None, :]
    # a few distances along the first axis: 1e-3, 1e-1 and 10
    picks = [int(np.argmin(np.abs(_GOAL_GRID - d))) for d in (1e-3, 1e-1, 1e1)]
    samples = tuple((float(f"{_GOAL_GRID[j]:.6g}"), _tidy_number(table[0, j])) for j in picks)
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
                scale=_tidy_number(linear),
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
                scale=_tidy_number(rate),
            )
    return GoalShape(
        key=key,
        size=flat.size,
        kind=GoalKind.DENSE,
        form=GoalForm.DISTANCE_FUNCTION if one_d else GoalForm.OTHER,
        samples=((0.0, _tidy_number(at_goal)), *samples),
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


def _goal_reward(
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
    tolerance = _RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(data.rewards))))
    try:
        steps, mismatches, residual = _goal_check(compute, data, leaves, tolerance)
    except Exception as exc:  # the env's own code
        problems.append(_failure("comparing compute_reward with the reward over the rollout", exc))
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
            unreached = _tidy_number(unreached)
    except Exception as exc:  # the env's own code
        problems.append(_failure("probing compute_reward with goals at chosen distances", exc))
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
                gain = _tidy_number(part.reached - unreached)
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
                f"{_tidy_number(first.reached - goal.unreached):+g} for each key k of {names} "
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


# --------------------------------------------------------------------------- info values

_MAX_FIT_KEYS = 10  # every subset up to this many keys; beyond, subsets of up to 3 and all


def _weighted_sum(
    rewards: np.ndarray, values: np.ndarray, keys: tuple[str, ...], columns: tuple[int, ...]
) -> WeightedSum:
    """Least squares ``rewards ≈ values[:, columns] @ w + c``; weights and constant tidied, the
    residual taken with the tidied numbers (a fit that needs 10.000000000000002 is a fit of 10).
    """
    design = np.column_stack((values[:, list(columns)], np.ones(rewards.size)))
    solution = np.linalg.lstsq(design, rewards, rcond=None)[0]
    weights = [_tidy_number(w) for w in solution[:-1]]
    tolerance = _RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(rewards))))
    constant = _tidy(float(solution[-1]), tolerance)
    residual = rewards - values[:, list(columns)] @ np.asarray(weights) - constant
    if np.max(np.abs(residual)) > tolerance:  # the tidied numbers lose the fit: keep the exact
        weights, constant = [float(w) for w in solution[:-1]], float(solution[-1])
        residual = rewards - design @ solution
    return WeightedSum(
        keys=tuple(keys[i] for i in columns),
        weights=tuple(weights),
        constant=constant,
        max_abs_residual=float(np.max(np.abs(residual))),
    )


def _info_fit(data: RandomRollout) -> InfoFit | None:
    """Which weighted sums of the scalar info values equal the reward (`InfoFit`); None when
    the rollout recorded no scalar info value."""
    if not data.info_keys:
        return None
    rewards = data.rewards
    tolerance = _RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(rewards))))
    values = np.nan_to_num(data.info_values, nan=0.0)
    constants: dict[str, float] = {}
    duplicates: dict[str, str] = {}
    kept: list[int] = []
    for i, key in enumerate(data.info_keys):
        column = values[:, i]
        if np.all(column == column[0]):
            constants[key] = float(column[0])
            continue
        twin = next((j for j in kept if np.array_equal(values[:, j], column)), None)
        if twin is not None:
            duplicates[key] = data.info_keys[twin]
            continue
        kept.append(i)
    keys = tuple(data.info_keys[i] for i in kept)
    columns = values[:, kept]
    full = _weighted_sum(rewards, columns, keys, tuple(range(len(keys))))
    fits: list[WeightedSum] = []
    if full.max_abs_residual <= tolerance:
        n = len(keys)
        sizes = range(n + 1) if n <= _MAX_FIT_KEYS else (*range(4), n)
        for size in sizes:
            for subset in itertools.combinations(range(n), size):
                fit = _weighted_sum(rewards, columns, keys, subset)
                if fit.max_abs_residual <= tolerance:
                    fits.append(fit)
            if fits:
                break

    def rank(fit: WeightedSum) -> tuple:
        unit = sum(w != 1 for w in fit.weights)
        return (fit.constant != 0, unit, [keys.index(k) for k in fit.keys])

    fits.sort(key=rank)
    return InfoFit(
        keys=keys,
        ok=bool(fits),
        fits=tuple(fits),
        closest=None if fits else full,
        duplicates=duplicates,
        constants=constants,
    )


def _sum_text(fit: WeightedSum) -> str:
    parts = []
    for key, weight in zip(fit.keys, fit.weights, strict=True):
        term = key if weight == 1 else f"−{key}" if weight == -1 else f"{weight:g}·{key}"
        parts.append(term)
    text = " + ".join(parts).replace("+ −", "− ")
    if fit.constant:
        sign = "+" if fit.constant > 0 else "−"
        text = f"{text} {sign} {abs(fit.constant):g}" if text else f"{fit.constant:g}"
    return text or "0"


def _info_note(fit: InfoFit, steps: int) -> str:
    if fit.ok:
        best, *others = fit.fits
        text = f"reward = {_sum_text(best)} at every one of {steps} steps"
        if others:
            text += " (equally: " + "; ".join(f"reward = {_sum_text(f)}" for f in others) + ")"
    else:
        text = (
            "no weighted sum of the info values (" + ", ".join(fit.keys) + ") plus a constant "
            f"equals the reward (least squares over all of them leaves up to "
            f"{fit.closest.max_abs_residual:.3g})"
            if fit.closest is not None and fit.keys
            else "the info values are constant over the rollout"
        )
    if fit.duplicates:
        text += "; " + ", ".join(f"{k} equals {v}" for k, v in fit.duplicates.items())
    if fit.constants:
        text += "; constant over the rollout: " + ", ".join(
            f"{k} = {v:g}" for k, v in fit.constants.items()
        )
    return text


# --------------------------------------------------------------------------- the report


def _termination(
    env: Env,
    data: RandomRollout,
    kwargs: dict[str, Kwarg],
    limit: int | None,
    episodes: int | None,
) -> Termination:
    terminated, truncated = [data.terminated], [data.truncated]
    if episodes is not None:
        # Continue the same policy (same generator) until ``episodes`` episodes have ended.
        ended = int(np.count_nonzero(data.terminated | data.truncated))
        budget = episodes * (limit or data.rewards.size)
        step, reset, sample = env.step, env.reset, env.action_space.sample
        if data.terminated[-1] or data.truncated[-1]:
            reset()
        while ended < episodes and budget > 0:
            chunk = min(budget, 1_000)
            budget -= chunk
            actions = random_actions(env, chunk, data.rng)
            term_flags = np.zeros(chunk, dtype=bool)
            trunc_flags = np.zeros(chunk, dtype=bool)
            for t in range(chunk):
                _, _, term, trunc, _ = step(sample() if actions is None else actions[t])
                if term or trunc:
                    term_flags[t], trunc_flags[t] = term, trunc
                    ended += 1
                    reset()
                    if ended >= episodes:
                        break
            terminated.append(term_flags)
            truncated.append(trunc_flags)
    done_terminated = np.concatenate(terminated)
    done_truncated = np.concatenate(truncated)
    starts, lengths = episode_bounds(done_terminated | done_truncated)
    ends = (starts + lengths - 1)[:episodes]
    early = done_terminated[ends] & ~done_truncated[ends]
    unhealthy = kwargs.get("terminate_when_unhealthy")
    noise = kwargs.get("reset_noise_scale")
    return Termination(
        terminate_when_unhealthy=None if unhealthy is None else bool(unhealthy.value),
        healthy_ranges={
            name: plain(kw.value)
            for name, kw in kwargs.items()
            if name.startswith("healthy_") and name.endswith("_range")
        },
        max_episode_steps=limit,
        reset_noise_scale=None if noise is None else float(noise.value),
        episodes=int(ends.size),
        early_termination_fraction=float(early.mean()) if ends.size else float("nan"),
    )


# --------------------------------------------------------------------------- declared ranges


def _declared_range(env: Env, physics: Physics | None) -> tuple[tuple[float, float], str] | None:
    """A per-step reward range the env's family declares: dm_control's suite, whose tasks all
    return rewards in [0, 1], found as a ``dm_control.suite`` task held next to the physics."""
    if physics is None or not physics.path:
        return None
    holder: Any = env.unwrapped
    for part in filter(None, physics.path.rpartition(".")[0].split(".")):
        holder = getattr(holder, part, None)
    for name in ("_task", "task"):
        task = getattr(holder, name, None)
        if task is not None and type(task).__module__.startswith("dm_control.suite"):
            return (0.0, 1.0), "dm_control's suite"
    return None


def _range_text(stats: TermStats, steps: int) -> str:
    return f"reward observed in [{stats.min:.4g}, {stats.max:.4g}] over {steps} steps"


def _summary(
    kind: RewardKind,
    data: RandomRollout,
    reward_stats: TermStats,
    sum_check: SumCheck,
    goal: GoalReward | None,
    fit: InfoFit | None,
    declared: tuple[tuple[float, float], str] | None,
) -> str:
    steps = int(data.rewards.size)
    if kind is RewardKind.GOAL:
        assert goal is not None
        return goal.note
    if kind is RewardKind.TERMS:
        return sum_check.note or ""
    if kind is RewardKind.INFO:
        assert fit is not None
        return (
            "the env reports info values, not reward terms ("
            + ", ".join(data.info_keys)
            + "); "
            + _info_note(fit, steps)
            + "."
        )
    constant = reward_stats.min == reward_stats.max
    text = "the env reports no reward terms in info"
    if data.all_info_keys:
        text += " (its info: " + ", ".join(data.all_info_keys) + ")"
    text += "; " + (
        f"the reward was {reward_stats.min:.4g} at every one of {steps} steps"
        if constant
        else _range_text(reward_stats, steps)
    )
    if declared is not None:
        (low, high), who = declared
        inside = low <= reward_stats.min and reward_stats.max <= high
        where = "within" if inside else "OUTSIDE"
        text += f", {where} [{low:g}, {high:g}], the per-step range {who} declares"
    if fit is not None and fit.keys and not constant and fit.closest is not None:
        text += (
            "; no weighted sum of " + ", ".join(fit.keys) + " plus a constant equals it "
            f"(the closest leaves up to {fit.closest.max_abs_residual:.3g})"
        )
    return text + "."


def _kind(
    goal: GoalReward | None,
    candidates: tuple[str, ...],
    sum_check: SumCheck,
    fit: Callable[[], InfoFit | None],
) -> tuple[RewardKind, InfoFit | None]:
    """The kind of the reward, and the info fit when it was needed (``fit`` computes it)."""
    if goal is not None:
        return RewardKind.GOAL, None
    unused = [k for k in candidates if k not in sum_check.terms and k not in sum_check.aliases]
    if candidates and sum_check.ok and not unused:
        return RewardKind.TERMS, None
    fitted = fit()
    if fitted is not None and fitted.ok and any(f.keys for f in fitted.fits):
        return RewardKind.INFO, fitted
    return (RewardKind.TERMS, None) if candidates else (RewardKind.NONE, fitted)


def _report(env: Env, data: RandomRollout, seed: int, episodes: int | None) -> RewardReport:
    problems: list[str] = [] if data.stopped is None else [f"the rollout: {data.stopped}"]
    try:
        kwargs = constructor_arguments(env)
    except TypeError:  # not a MujocoEnv: no constructor kwargs to read
        kwargs = {}
    candidate_columns = [i for i, k in enumerate(data.info_keys) if is_reward_like(k)]
    candidates = tuple(data.info_keys[i] for i in candidate_columns)
    columns, constant, max_abs, ok = _decompose(
        data.rewards, data.info_values[:, candidate_columns], candidates
    )
    summed = tuple(candidates[i] for i in columns)
    aliases = _aliases(data, summed)
    sum_check = SumCheck(
        steps=int(data.rewards.size),
        terms=summed,
        max_abs_residual=max_abs,
        constant=constant,
        ok=ok,
        candidates=candidates,
        aliases=aliases,
        note=_note(summed, candidates, aliases, constant, ok, max_abs),
    )
    try:
        termination = _termination(env, data, kwargs, max_episode_steps(env), episodes)
    except Exception as exc:  # the env's own code, stepping on for more episodes
        problems.append(_failure("termination facts", exc))
        termination = Termination(
            terminate_when_unhealthy=None,
            healthy_ranges={},
            max_episode_steps=max_episode_steps(env),
            reset_noise_scale=None,
            episodes=0,
            early_termination_fraction=float("nan"),
        )
    weights = {
        name: plain(kw.value) for name, kw in kwargs.items() if is_weight_kwarg(name, kw.value)
    }
    goal = None
    compute = _goal_function(env) if data.obs_keys is not None else None
    if compute is not None:
        goal, found = _goal_reward(compute, data, seed)
        problems.extend(found)
    kind, fit = _kind(goal, candidates, sum_check, lambda: _info_fit(data))
    terms: tuple[RewardTerm, ...] = ()
    info_values: tuple[InfoValue, ...] = ()
    if kind is RewardKind.TERMS:
        try:
            bound = _bind_weights(env, kwargs, summed, seed)
        except Exception as exc:  # the env's own code, replaying with a changed weight
            problems.append(_failure("tying terms to weight kwargs", exc))
            bound = {}
        index = {k: i for i, k in enumerate(data.info_keys)}
        terms = tuple(
            RewardTerm(
                key=key,
                weight_kwarg=bound.get(key),
                weight=float(weights[bound[key]]) if key in bound else None,
                stats=_stats(data.info_values[:, index[key]]),
            )
            for key in summed
        )
    else:
        info_values = tuple(
            InfoValue(key=k, stats=_stats(data.info_values[:, i]))
            for i, k in enumerate(data.info_keys)
        )
    try:
        source = env_source(env)
    except TypeError:  # not a MujocoEnv: its code is not followed
        source = {}
    except Exception as exc:  # a property of the env's own code raised while being read
        problems.append(_failure("reading the env's source", exc))
        source = {}
    try:
        declared = _declared_range(env, find_physics(env))
    except Exception as exc:
        problems.append(_failure("looking for a declared reward range", exc))
        declared = None
    reward_stats = _stats(data.rewards)
    return RewardReport(
        terms=terms,
        weights=weights,
        sum_check=sum_check,
        termination=termination,
        reward_stats=reward_stats,
        source=source,
        kind=kind,
        summary=_summary(kind, data, reward_stats, sum_check, goal, fit, declared),
        goal=goal,
        info_values=info_values,
        info_fit=fit,
        info_keys=data.all_info_keys,
        declared_range=None if declared is None else declared[0],
        declared_by=None if declared is None else declared[1],
        not_computed=tuple(problems),
    )


def _check_args(env: Env, steps: int, episodes: int | None) -> None:
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    if episodes is not None and episodes < 1:
        raise ValueError(f"episodes must be at least 1 or None, got {episodes}")
    if find_physics(env) is None:
        raise TypeError(
            "env must hold MuJoCo physics (a MujocoEnv, a MujocoRobotEnv, a dm_control Physics "
            f"…); {type(env.unwrapped).__name__} holds no MjModel/MjData"
        )


def reward_report(
    env: Env, *, steps: int = 1_000, seed: int = 0, episodes: int | None = None
) -> RewardReport:
    """Reward terms, weights, the sums-to-reward check and termination facts of a MuJoCo env.

    A seeded uniform-random policy (`mjinspect.introspect.rollout.random_rollout`: the same actions
    and episodes as `mjinspect.introspect.rollout.rollout_stats` with the same seed) runs ``steps``
    steps on ``env``, resetting on ``terminated``/``truncated``; the module docstring says how
    terms, weights and termination facts are derived from it.

    Args:
        env: the env returned by ``gymnasium.make`` (wrappers included), or any env holding
            MuJoCo physics (`mjinspect.introspect.physics.find_physics`). It is stepped and reset
            (reset it again before further use); its reward-weight attributes are changed during the
            weight replays and restored afterwards.
        steps: rollout length for the sum check and the statistics; at least 1. The default
            ends at least one episode of every Gymnasium MuJoCo task (time limits ≤ 1000) and
            keeps Humanoid well under a second.
        seed: seeds the actions, the first reset and ``env.action_space``.
        episodes: if given, the rollout continues past ``steps`` (the extra steps count only for
            termination) until this many episodes have ended, or at most ``episodes`` times the
            time limit more steps, and the early-termination fraction is over the first
            ``episodes`` episodes; if ``None``, over the episodes that ended within ``steps``.

    Returns:
        `RewardReport`. ``kind`` says how the reward is explained and ``summary`` says it in one
        sentence. For kind ``terms``, ``terms`` are the info keys the sum check chose, with
        per-step statistics and the weight kwarg tied to each by experiment (else ``None``);
        otherwise ``terms`` is empty, ``info_values`` holds every scalar info value and
        ``goal``/``info_fit`` what was found. ``sum_check`` is computed for every kind.

    Raises:
        TypeError: the env holds no MuJoCo physics.
        ValueError: ``steps`` or ``episodes`` is below 1.
    """
    _check_args(env, steps, episodes)
    data = random_rollout(env, steps=steps, seed=seed, record_info=True)
    return _report(env, data, seed, episodes)


def reward_report_and_stats(
    env: Env, *, steps: int = 1_000, seed: int = 0, episodes: int | None = None
) -> tuple[RewardReport, RolloutStats]:
    """`reward_report` and `mjinspect.introspect.rollout.rollout_stats` from one rollout, for half
    the time.

    The result equals ``(reward_report(env, steps=steps, seed=seed, episodes=episodes),
    rollout_stats(env, steps=steps, seed=seed))`` except for the measured ``steps_per_second``.

    Args:
        env: as for `reward_report`.
        steps: as for both.
        seed: as for both.
        episodes: as for `reward_report`.

    Returns:
        ``(RewardReport, RolloutStats)``.

    Raises:
        TypeError: the env holds no MuJoCo physics.
        ValueError: ``steps`` or ``episodes`` is below 1.
    """
    _check_args(env, steps, episodes)
    data = random_rollout(env, steps=steps, seed=seed, record_info=True)
    stats = summarize(data, seed=seed)
    return _report(env, data, seed, episodes), stats
