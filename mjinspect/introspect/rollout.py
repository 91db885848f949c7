"""Rollout statistics of a Gymnasium MuJoCo env under a seeded uniform-random policy.

`rollout_stats` steps the env (as returned by ``gymnasium.make``, wrappers and all) with actions
drawn uniformly from its action space and returns, per observation index, the mean, standard
deviation, minimum and maximum over every observation the policy saw, plus the length and return
of every episode that ended inside the rollout. A ``Dict`` observation (nested keys too) is
flattened into one vector in its space's key order (`mjinspect.introspect.physics.ObsKeys`), and
each flat index names the key it belongs to and its index within that key. It is the one place
mjinspect measures what a random policy sees: the discretizing agents take their observation bounds
from it, the observation layout marks an index *dead* when its minimum equals its maximum, and
`random_policy_return` gives the random baseline that trained agents are compared against.

Determinism: one ``numpy.random.default_rng(seed)`` draws every action, the first reset is
``env.reset(seed=seed)`` (later resets continue the env's own seeded generator) and
``env.action_space.seed(seed)`` seeds the fallback sampler, so one seed gives identical numbers.
"""

from __future__ import annotations

import enum
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from gymnasium import Env
from gymnasium.spaces import Box, Dict

from mjinspect.introspect.physics import ObsKeys
from mjinspect.introspect.report import RolloutStats, TermStats

__all__ = [
    "RandomRollout",
    "dict_keys",
    "episode_bounds",
    "is_real_scalar",
    "random_actions",
    "random_policy_return",
    "random_rollout",
    "rollout_stats",
    "summarize",
]


def random_actions(env: Env, steps: int, rng: np.random.Generator) -> np.ndarray | None:
    """Draw ``steps`` uniform-random actions for ``env`` at once.

    Args:
        env: any Gymnasium env.
        steps: how many actions to draw.
        rng: the generator that draws them.

    Returns:
        Array ``(steps x action_dim)`` of the action space's dtype, uniform in ``[low, high]``;
        ``None`` when the action space is not a bounded ``Box`` (the caller then falls back to
        ``env.action_space.sample()``, which ``action_space.seed`` makes deterministic).
    """
    space = env.action_space
    if not isinstance(space, Box) or not (
        np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    ):
        return None
    low = space.low.astype(np.float64).ravel()
    high = space.high.astype(np.float64).ravel()
    actions = rng.uniform(low, high, size=(steps, low.size))
    return actions.astype(space.dtype, copy=False).reshape((steps, *space.shape))


def episode_bounds(done: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and length of each episode that ended inside a rollout.

    Args:
        done: ``(steps,)`` bool, True at the step that ended an episode (terminated or truncated).

    Returns:
        ``(starts, lengths)``, both ``(n_completed,)`` int: the index of each completed
        episode's first step and its number of steps. A last, unfinished episode is left out.
    """
    ends = np.flatnonzero(done)
    starts = np.concatenate(([0], ends[:-1] + 1)) if ends.size else np.zeros(0, dtype=np.int64)
    return starts.astype(np.int64), (ends - starts + 1).astype(np.int64)


@dataclass(frozen=True)
class RandomRollout:
    """The raw arrays of one seeded random-policy rollout (see `random_rollout`)."""

    observations: np.ndarray  # (n_resets + steps) x obs_dim, float64: the resets, then the steps
    rewards: np.ndarray  # (steps,) float64
    terminated: np.ndarray  # (steps,) bool
    truncated: np.ndarray  # (steps,) bool
    info_keys: tuple[str, ...]  # the real scalar keys of the first step's info
    info_values: np.ndarray  # steps x len(info_keys), float64, NaN where a step lacked the key
    seconds: float  # wall clock of the stepping loop alone
    rng: np.random.Generator  # the action generator, to continue the same policy
    # how observations were flattened: None for a plain array, else the Dict space's keys
    obs_keys: ObsKeys | None = None
    infos: tuple[dict, ...] = ()  # every step's info dict, when recorded
    all_info_keys: tuple[str, ...] = ()  # every key of the first step's info, scalar or not
    stopped: str | None = None  # why the rollout ended before its steps (the env raised)

    @property
    def step_observations(self) -> np.ndarray:
        """``(steps x obs_dim)``: the observation each step returned, aligned with ``rewards``."""
        return self.observations[self.observations.shape[0] - self.rewards.size :]


def is_real_scalar(value: object) -> bool:
    """Whether an info value is one real number (bools, enums such as dm_env's ``StepType``, and
    arrays are not)."""
    return (
        isinstance(value, (numbers.Real, np.number))
        and not isinstance(value, (bool, np.bool_, enum.Enum))
        and np.ndim(value) == 0
    )


def _flat_obs(obs: object) -> np.ndarray:
    try:
        return np.asarray(obs, dtype=np.float64).ravel()
    except (TypeError, ValueError) as exc:
        raise TypeError(f"needs array observations, got {type(obs).__name__}: {exc}") from exc


def dict_keys(env: Env) -> ObsKeys | None:
    """The leaves of ``env``'s ``Dict`` observation space; None for any other space.

    Raises:
        TypeError: a ``Dict`` space with a leaf that is not a ``Box``.
    """
    if not isinstance(env.observation_space, Dict):
        return None
    return ObsKeys(env.observation_space)


def _flattener(keys: ObsKeys | None) -> Callable[[object], np.ndarray]:
    if keys is None:
        return _flat_obs

    def flatten(obs: object) -> np.ndarray:
        try:
            return keys.flatten(obs)
        except ValueError as exc:
            raise TypeError(f"an observation does not match its Dict space: {exc}") from exc

    return flatten


def random_rollout(env: Env, *, steps: int, seed: int, record_info: bool = False) -> RandomRollout:
    """Step ``env`` ``steps`` times with the seeded uniform-random policy.

    The first reset is ``env.reset(seed=seed)``; later resets (after ``terminated`` or
    ``truncated``, except after the very last step) take no seed. Actions come from
    ``numpy.random.default_rng(seed)``, drawn up front (`random_actions`), or from the
    ``action_space.seed(seed)``-seeded sampler when the space is not a bounded ``Box``.

    Args:
        env: a Gymnasium env with array observations or a ``Dict`` of them (flattened in the
            space's key order).
        steps: number of steps; at least 1.
        seed: the one seed of the rollout.
        record_info: also record every real scalar ``info`` value, per step, and every step's
            info dict.

    Returns:
        `RandomRollout`; ``info_keys``, ``infos`` and ``all_info_keys`` are empty unless
        ``record_info``. When the env raises in a step or reset after the first step, the
        rollout keeps the steps made before it (fewer than ``steps``) and ``stopped`` says why.

    Raises:
        ValueError: ``steps`` is below 1.
        TypeError: the observations are neither arrays nor a ``Dict`` of ``Box`` leaves.
        Exception: whatever the env raised in its first reset or step.
    """
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    obs_keys = dict_keys(env)
    flat = _flattener(obs_keys)
    rng = np.random.default_rng(seed)
    env.action_space.seed(seed)
    actions = random_actions(env, steps, rng)
    first = flat(env.reset(seed=seed)[0])
    step_obs = np.empty((steps, first.size), dtype=np.float64)
    rewards = np.empty(steps, dtype=np.float64)
    terminated = np.zeros(steps, dtype=bool)
    truncated = np.zeros(steps, dtype=bool)
    keys: tuple[str, ...] = ()
    all_keys: tuple[str, ...] = ()
    values = np.empty((steps, 0), dtype=np.float64)
    infos: list[dict] = []
    reset_obs = [first]
    step, reset, sample = env.step, env.reset, env.action_space.sample
    nan = float("nan")
    last = steps - 1
    start = time.perf_counter()
    made, stopped = 0, None
    try:
        for t in range(steps):
            obs, reward, term, trunc, info = step(sample() if actions is None else actions[t])
            step_obs[t] = obs if obs_keys is None else flat(obs)
            rewards[t] = reward
            if record_info:
                if t == 0:
                    all_keys = tuple(str(k) for k in info)
                    keys = tuple(k for k, v in info.items() if is_real_scalar(v))
                    values = np.empty((steps, len(keys)), dtype=np.float64)
                values[t] = [info.get(k, nan) for k in keys]
                infos.append(info)
            made = t + 1
            if term or trunc:
                terminated[t] = term
                truncated[t] = trunc
                if t < last:
                    reset_obs.append(flat(reset()[0]))
    except Exception as exc:  # the env's own step or reset: keep the steps made before it
        if made == 0:
            raise
        message = " ".join(str(exc).split())[:200]
        stopped = f"the env raised {type(exc).__name__} after {made} of {steps} steps: {message}"
    seconds = time.perf_counter() - start
    observations = np.concatenate((np.asarray(reset_obs, dtype=np.float64), step_obs[:made]))
    return RandomRollout(
        observations,
        rewards[:made],
        terminated[:made],
        truncated[:made],
        keys,
        values[:made],
        seconds,
        rng,
        obs_keys=obs_keys,
        infos=tuple(infos[:made]),
        all_info_keys=all_keys,
        stopped=stopped,
    )


def summarize(rollout: RandomRollout, *, seed: int) -> RolloutStats:
    """`RolloutStats` of a `RandomRollout` (what `rollout_stats` returns for it)."""
    obs = rollout.observations
    starts, lengths = episode_bounds(rollout.terminated | rollout.truncated)
    if starts.size:
        # reduceat's last segment runs to the end: cut off the unfinished episode first.
        completed = rollout.rewards[: starts[-1] + lengths[-1]]
        returns = np.add.reduceat(completed, starts)
    else:
        returns = np.zeros(0)
    steps = int(rollout.rewards.size)
    low, high = obs.min(axis=0), obs.max(axis=0)
    mean, std = obs.mean(axis=0), obs.std(axis=0)
    # A constant column is exact: summation rounding must not give it a 1e-17 spread.
    dead = low == high
    mean[dead], std[dead] = low[dead], 0.0
    key: tuple[str, ...] = ()
    key_index: tuple[int, ...] = ()
    if rollout.obs_keys is not None:
        key = tuple(str(k.name) for k in rollout.obs_keys.keys for _ in range(k.size))
        key_index = tuple(i for k in rollout.obs_keys.keys for i in range(k.size))
    return RolloutStats(
        steps=steps,
        seed=seed,
        mean=tuple(mean.tolist()),
        std=tuple(std.tolist()),
        min=tuple(low.tolist()),
        max=tuple(high.tolist()),
        episode_lengths=tuple(lengths.tolist()),
        episode_returns=tuple(returns.tolist()),
        steps_per_second=steps / rollout.seconds if rollout.seconds > 0 else float("inf"),
        key=key,
        key_index=key_index,
        stopped=rollout.stopped,
    )


def rollout_stats(env: Env, *, steps: int = 10_000, seed: int = 0) -> RolloutStats:
    """Per-index observation statistics and episode returns under a seeded random policy.

    The policy draws each action uniformly from ``env.action_space`` (one
    ``numpy.random.default_rng(seed)`` draws them all up front). The env is reset with
    ``env.reset(seed=seed)`` first, then without a seed whenever a step returns ``terminated`` or
    ``truncated`` (so the ``TimeLimit`` wrapper of ``gymnasium.make`` ends episodes), for exactly
    ``steps`` steps in all. The same env, steps and seed give identical numbers.

    Statistics run over every observation the policy saw: each reset observation and each step
    observation, ``steps + resets`` rows in all, accumulated in float64. ``std`` is the
    population standard deviation (``ddof=0``). An index with ``min == max`` never changed: it
    is dead under this policy (Ant-v4's zero contact-force block, for example).

    A ``Dict`` observation is flattened in its space's key order
    (`mjinspect.introspect.physics.ObsKeys`, whatever order the returned dict lists its keys in);
    ``key[i]`` and ``key_index[i]`` then say which key flat index ``i`` belongs to and where within
    it (``"a/b"`` for a nested key).

    Args:
        env: a Gymnasium env, typically ``gymnasium.make(...)``, whose observations are arrays
            (every ``MujocoEnv``'s are) or a ``Dict`` of ``Box`` leaves (Gymnasium-Robotics'
            goal envs, shimmy's dm_control envs).
        steps: number of env steps, across as many episodes as needed; at least 1.
        seed: seeds the action generator, the first reset and ``env.action_space``.

    Returns:
        `RolloutStats` with ``mean``, ``std``, ``min``, ``max`` (and, for a ``Dict``
        observation, ``key`` and ``key_index``) of length ``obs_dim``, the
        lengths and returns of the episodes that ended inside the rollout (a last, unfinished
        episode is not counted), and env steps per second over the stepping loop alone.

    Raises:
        ValueError: ``steps`` is below 1.
        TypeError: the env's observations are neither arrays nor a ``Dict`` of ``Box`` leaves.
    """
    return summarize(random_rollout(env, steps=steps, seed=seed), seed=seed)


def random_policy_return(stats: RolloutStats) -> TermStats | None:
    """Mean, std (``ddof=0``), min and max of the random policy's completed-episode returns.

    Args:
        stats: the result of `rollout_stats`.

    Returns:
        `TermStats` over ``stats.episode_returns``, or ``None`` when no episode ended inside the
        rollout (then there is no random baseline to compare with: roll out more steps).
    """
    if not stats.episode_returns:
        return None
    returns = np.asarray(stats.episode_returns, dtype=np.float64)
    return TermStats(
        mean=float(returns.mean()),
        std=float(returns.std()),
        min=float(returns.min()),
        max=float(returns.max()),
    )
