"""Which training loop an env gets: HER on a goal env, the flat loop on a 1-D Box observation.

`train` and `check_spaces` are the package's (`mjinspect.agents.ddpg.train`), the ones
`mjinspect.agents.registry` runs. A goal env (`mjinspect.agents.ddpg.goalenv.is_goal_env`: Fetch,
Shadow Hand, the Maze envs) trains with hindsight experience replay whatever the config: a
`HERConfig` as it says, a plain `DDPGConfig` read by `as_her`, i.e. as stable-baselines3's DDPG
with ``HerReplayBuffer`` would run those values (future strategy, k = 4, no normalisation, no
target clipping); the ``her`` preset is Plappert et al.'s setting. A `HERConfig` on an env that is
not a goal env is refused.
"""

from __future__ import annotations

import gymnasium

from mjinspect.agents.common import EpisodeHook, SuccessRule, TrainResult
from mjinspect.agents.ddpg import training
from mjinspect.agents.ddpg.checkpoint import Checkpoint
from mjinspect.agents.ddpg.config import DDPGConfig, HERConfig, as_her
from mjinspect.agents.ddpg.goalenv import is_goal_env
from mjinspect.agents.ddpg.her_training import train_her


def check_spaces(env: gymnasium.Env) -> None:
    """Raise ValueError unless ``env`` is a goal env or has a 1-D Box observation, and has a 1-D
    Box action space."""
    if not is_goal_env(env):
        training.check_spaces(env)
        return
    act_space = env.action_space
    if not isinstance(act_space, gymnasium.spaces.Box) or len(act_space.shape) != 1:
        raise ValueError(f"DDPG needs a 1-D Box action space, got {act_space}")


def check_config(env: gymnasium.Env, cfg: DDPGConfig) -> None:
    """`check_spaces`, and refuse a `HERConfig` on an env that is not a goal env."""
    check_spaces(env)
    if isinstance(cfg, HERConfig) and not is_goal_env(env):
        raise ValueError(
            "a HER setting needs a goal env (a Dict observation with observation, achieved_goal "
            f"and desired_goal, and compute_reward); got {env.observation_space}: use a preset "
            "without HER (default, paper)"
        )


def train(
    env: gymnasium.Env,
    cfg: DDPGConfig,
    *,
    seed: int,
    steps: int | None = None,
    episodes: int | None = None,
    on_episode: EpisodeHook | None = None,
    checkpoint: Checkpoint | None = None,
    success: SuccessRule | None = None,
) -> TrainResult:
    """Train DDPG on ``env``: with HER on a goal env (`train_her`, the config read by `as_her`),
    else the flat loop (`mjinspect.agents.ddpg.training.train`); same arguments and result.

    Raises:
        ValueError: no budget, unsupported spaces, or a `HERConfig` on an env without goals.
    """
    check_config(env, cfg)
    kw = {"seed": seed, "steps": steps, "episodes": episodes, "on_episode": on_episode}
    kw["success"] = success  # the env family's rule, handed in by mjinspect.bench
    if is_goal_env(env):
        result = train_her(env, as_her(cfg), checkpoint=checkpoint, **kw)
        if not isinstance(cfg, HERConfig):
            result.notes["config_read_as"] = (
                "a plain DDPG config on a goal env: trained with HER as stable-baselines3's DDPG "
                "with HerReplayBuffer(n_sampled_goal=4, goal_selection_strategy='future')"
            )
        return result
    return training.train(env, cfg, checkpoint=checkpoint, **kw)
