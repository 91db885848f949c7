"""Put a target's whole report together: model, observation, action, reward and rollout stats.

This is the library entry point behind ``mjinspect describe``; renderers take its ``EnvReport``.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Collection
from enum import StrEnum

import gymnasium as gym
import numpy as np

from mjinspect.introspect.action import action_report
from mjinspect.introspect.constructor import constructor_kwargs
from mjinspect.introspect.limits import effective_steps, episode_limits, with_rollout
from mjinspect.introspect.model import model_report
from mjinspect.introspect.physics import count_substeps
from mjinspect.introspect.report import EnvReport
from mjinspect.introspect.targets import Loaded
from mjinspect.introspect.versions import versions


class Section(StrEnum):
    """A part of the report ``describe`` can compute (the model is always described)."""

    MODEL = "model"
    OBSERVATION = "observation"
    ACTION = "action"
    REWARD = "reward"
    STATS = "stats"


SECTIONS: tuple[Section, ...] = tuple(Section)


def parse_sections(sections: Collection[str]) -> frozenset[Section]:
    """``sections`` as `Section` members; a name that is none of them raises."""
    try:
        return frozenset(Section(s) for s in sections)
    except ValueError:
        unknown = sorted(str(s) for s in sections if s not in SECTIONS)
        raise ValueError(
            f"unknown report section {', '.join(map(repr, unknown))}; "
            f"choose from {', '.join(SECTIONS)}"
        ) from None


def env_substeps(loaded: Loaded, seed: int) -> int | None:
    """MuJoCo steps per ``env.step``, counted on one real step (then the env is reset with
    ``seed``); None when the env's step raises."""
    from mjinspect.introspect.physics import find_physics

    env = loaded.env
    assert env is not None and loaded.physics is not None
    space = env.action_space
    try:
        loaded.reset(seed)
        # the physics the env steps after its reset (a dm_control composer task compiles anew)
        physics = find_physics(env) or loaded.physics
        if isinstance(space, gym.spaces.Box):
            action = np.clip(np.zeros(space.shape), space.low, space.high).astype(space.dtype)
        else:
            space.seed(seed)
            action = space.sample()
        n = count_substeps(env, physics, action).n
    except Exception:  # noqa: BLE001 - the env's own step: reported as unknown
        n = None
    finally:
        with contextlib.suppress(Exception):
            loaded.reset(seed)
    return n


def describe_loaded(
    loaded: Loaded,
    *,
    steps: int = 1_000,
    seed: int = 0,
    sections: Collection[str] = SECTIONS,
) -> EnvReport:
    """Describe an already loaded target (see ``describe``)."""
    sections = parse_sections(sections)
    env = loaded.env
    target = loaded.target
    skip = loaded.frame_skip
    if env is not None and loaded.physics is not None:
        substeps = env_substeps(loaded, seed)
        target = dataclasses.replace(target, physics=loaded.physics.where, substeps=substeps)
        skip = substeps if substeps is not None else skip
    if env is None:
        model = model_report(loaded.model, frame_skip=skip)
        return EnvReport(target=target, versions=versions(), model=model)
    limits = episode_limits(env, seed=seed)
    model = model_report(
        loaded.model, frame_skip=skip, max_episode_steps=None, episode_limits=limits
    )

    # Imported where needed so that the model section alone does not pay for them.
    stats = observation = reward = None
    if Section.REWARD in sections:
        from mjinspect.introspect.reward import reward_report_and_stats

        # one seeded rollout serves the reward check and the per-index statistics
        reward, stats = reward_report_and_stats(env, steps=steps, seed=seed)
    elif Section.STATS in sections or Section.OBSERVATION in sections:
        from mjinspect.introspect.rollout import rollout_stats

        stats = rollout_stats(env, steps=steps, seed=seed)
    if Section.OBSERVATION in sections:
        from mjinspect.introspect.observation import observation_report

        observation = observation_report(
            env, stats=stats, seed=seed, step_seconds=model.options.dt
        )
    if stats is not None and limits:
        held = with_rollout(limits, stats.episode_lengths)
        options = dataclasses.replace(
            model.options, episode_limits=held, max_episode_steps=effective_steps(held)
        )
        model = dataclasses.replace(model, options=options)
    if reward is not None and reward.termination is not None and limits:
        # one limit on the page: the reward section's termination says the options' limit
        steps = model.options.max_episode_steps
        termination = dataclasses.replace(reward.termination, max_episode_steps=steps)
        reward = dataclasses.replace(reward, termination=termination)
    action = None
    if Section.ACTION in sections:
        action = action_report(env, model, seed=seed, physics=loaded.physics)
    from mjinspect.introspect.families import package_versions

    return EnvReport(
        target=target,
        versions=versions() | package_versions(env.spec),
        model=model,
        observation=observation,
        action=action,
        reward=reward,
        stats=stats if Section.STATS in sections else None,
        constructor=constructor_kwargs(env),
    )
