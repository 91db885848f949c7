"""Training one tabular run (`train`): the scalar loop for a joint table, the batch loop, as a
lockstep group of one, for a factored table."""

from __future__ import annotations

from gymnasium import Env

from mjinspect.agents.common import EpisodeHook, SuccessRule, TrainResult
from mjinspect.agents.tabular.batch import BatchLoop
from mjinspect.agents.tabular.config import TabularConfig
from mjinspect.agents.tabular.discretize import discretization
from mjinspect.agents.tabular.run import RunState, check_budget, longest_episode
from mjinspect.agents.tabular.scalar import scalar_loop
from mjinspect.agents.tabular.tables import Tables


def train(
    env: Env,
    cfg: TabularConfig,
    *,
    seed: int,
    steps: int | None = None,
    episodes: int | None = None,
    on_episode: EpisodeHook | None = None,
    success: SuccessRule | None = None,
) -> TrainResult:
    """Train one run.

    Args:
        env: the env.
        cfg: the config (``cfg.algo`` picks Q-learning or SARSA).
        seed: seeds the run's one generator.
        steps, episodes: the budget (exactly one).
        on_episode: called after each training episode with ``(episode, log)``.
        success: how training and evaluation episodes' success is read from ``info`` (the env
            family's key and protocol, handed in by `mjinspect.bench`); None: not measured. A
            call argument, not a config field, so it is no part of a run's key.

    Returns:
        The `TrainResult`; ``notes`` holds the discretization and visits.
    """
    check_budget(steps, episodes)
    disc = discretization(env, cfg)
    run = RunState(env, cfg, seed, disc, longest_episode(env), success)
    tables = Tables(disc, [cfg])
    if tables.joint:
        scalar_loop(run, tables, steps=steps, episodes=episodes, on_episode=on_episode)
    else:
        # factored tables take the numpy batch loop, as a lockstep group of one
        hook = None if on_episode is None else (lambda _run, ep, log: on_episode(ep, log))
        BatchLoop([run], tables, steps=steps, episodes=episodes, on_episode=hook).run()
    return run.finish(tables.greedy_of(0))
