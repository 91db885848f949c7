"""Termination and reset facts of an env, from its kwargs in use and random-policy episodes.

``terminate_when_unhealthy``, every ``healthy_*_range`` kwarg, ``reset_noise_scale`` (the values
in use, read as for the weights: `mjinspect.introspect.reward.terms`), ``max_episode_steps`` from
the spec or the ``TimeLimit`` wrapper, and the fraction of random-policy episodes that end by
termination rather than truncation.
"""

from __future__ import annotations

import numpy as np
from gymnasium import Env

from mjinspect.introspect.constructor import Kwarg, plain
from mjinspect.introspect.report import Termination
from mjinspect.introspect.rollout import RandomRollout, episode_bounds, random_actions

__all__ = ["termination_facts"]


def termination_facts(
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
