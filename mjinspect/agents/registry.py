"""Algorithm name → config class, presets, default budgets and train functions.

`mjinspect.bench` reaches every agent through this table, so Q-learning, SARSA and DDPG are run,
recorded and resumed the same way. Every agent module provides ``Config``-style frozen dataclass,
``PRESETS`` (preset name → config) and ``train(env, cfg, *, seed, steps, episodes, on_episode)``;
an agent that can train several runs of one env together also provides ``train_lockstep`` and the
config fields its runs may differ in (``LOCKSTEP_FIELDS``).

The table imports the agents' packages; they import `mjinspect.agents.common` (where
`AgentVersion` lives, named here too) and never this module.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from gymnasium import Env

from mjinspect.agents import ddpg, tabular
from mjinspect.agents.common import AgentVersion, TrainResult


@dataclass(frozen=True)
class Budget:
    """How long a run trains: exactly one of ``episodes`` and ``steps``."""

    episodes: int | None = None
    steps: int | None = None


@dataclass(frozen=True)
class Preflight:
    """What an agent needs before training, computed once per env and sweep group.

    Attributes:
        bytes_per_run: memory of one run's learned tables (0 when not tracked).
        shared: data computed once and handed to ``train_lockstep`` (tabular: rollout stats).
    """

    bytes_per_run: int = 0
    shared: Any = None


@dataclass(frozen=True)
class AlgoSpec:
    """One registered algorithm.

    Attributes:
        name: the ``--algo`` name.
        config_cls: its frozen config dataclass.
        presets: preset name → config (with ``fixed`` fields already set for this algorithm).
        budgets: preset name → default budget when neither ``--episodes`` nor ``--steps`` is given.
        train: ``train(env, cfg, *, seed, steps, episodes, on_episode) -> TrainResult``.
        train_lockstep: ``(envs, cfgs, seeds, *, steps, episodes, on_episode, stats)`` or None.
        lockstep_fields: config fields the runs of one lockstep group may differ in.
        fixed: config fields set by the algorithm name, not by ``--set``/``--grid``.
        preflight: ``(env, cfg) -> Preflight``; raises ``ValueError`` for a setting that cannot
            run (e.g. a table over the memory cap). None if the agent needs none.
        group_key: config → the values one lockstep group must share.
    """

    name: str
    config_cls: type
    presets: Mapping[str, Any]
    budgets: Mapping[str, Budget]
    train: Callable[..., TrainResult]
    train_lockstep: Callable[..., list[TrainResult]] | None = None
    lockstep_fields: frozenset[str] = frozenset()
    fixed: Mapping[str, Any] = field(default_factory=dict)
    preflight: Callable[[Env, Any], Preflight] | None = None
    group_key: Callable[[Any], tuple[Any, ...]] | None = None
    # (path, every) → the object `train` takes as checkpoint=; None: the agent cannot resume
    checkpoint: Callable[[Any, int], Any] | None = None
    version: int = 1
    """The agent's version, recorded in every run record as ``agent_version`` (see
    `AgentVersion`)."""
    history: tuple[AgentVersion, ...] = ()
    """What changed at each version after the first, oldest first."""
    keeps_goal_dict: bool = False
    """Whether the agent takes a goal Dict observation (``observation``/``achieved_goal``/
    ``desired_goal``) as it is, to train goal-conditioned (DDPG with HER); otherwise
    `mjinspect.bench` flattens every Dict of arrays before the agent sees it. Every agent's
    ``train`` also takes ``success=`` (a `mjinspect.agents.common.SuccessRule` or None)."""

    def same_results(self, version: int) -> bool:
        """Whether this agent computes, for one seed on one machine, the very records that agent
        ``version`` computed (every change since kept them bit for bit)."""
        return all(h.same_results for h in self.history if h.version > version)

    def settable_fields(self) -> tuple[str, ...]:
        """Config fields ``--set``/``--grid`` may change."""
        return tuple(
            f.name for f in dataclasses.fields(self.config_cls) if f.name not in self.fixed
        )


def _tabular(name: str) -> AlgoSpec:
    def preflight(env: Env, cfg: tabular.TabularConfig) -> Preflight:
        disc = tabular.discretization(env, cfg)
        return Preflight(bytes_per_run=disc.layout.table_bytes, shared=disc.stats)

    return AlgoSpec(
        name=name,
        config_cls=tabular.TabularConfig,
        presets={k: dataclasses.replace(v, algo=name) for k, v in tabular.PRESETS.items()},
        budgets={k: Budget(**v) for k, v in tabular.DEFAULT_BUDGETS.items()},
        train=tabular.train,
        train_lockstep=tabular.train_lockstep,
        lockstep_fields=tabular.LOCKSTEP_FIELDS,
        fixed={"algo": name},
        preflight=preflight,
        group_key=tabular.group_key,
    )


# Used when the agent module does not name default budgets itself.
_DDPG_BUDGET = Budget(steps=100_000)


def _ddpg(name: str) -> AlgoSpec:
    own = ddpg.DEFAULT_BUDGETS

    def preflight(env: Env, cfg: Any) -> Preflight:
        ddpg.check_config(env, cfg)  # one line before training, not a traceback in a worker
        return Preflight()

    return AlgoSpec(
        name=name,
        # the fields --set/--grid may change: DDPGConfig's, which every preset has (the HER
        # presets' own fields, ddpg.HERConfig's, come with the preset)
        config_cls=ddpg.DDPGConfig,
        presets=dict(ddpg.PRESETS),
        budgets={k: Budget(**own[k]) if k in own else _DDPG_BUDGET for k in ddpg.PRESETS},
        train=ddpg.train,
        checkpoint=ddpg.Checkpoint,
        version=ddpg.AGENT_VERSION,
        history=ddpg.AGENT_HISTORY,
        preflight=preflight,
        keeps_goal_dict=True,
    )


_FACTORIES: dict[str, Callable[[str], AlgoSpec]] = {
    "qlearning": _tabular,
    "sarsa": _tabular,
    "ddpg": _ddpg,
}


def names() -> tuple[str, ...]:
    """Every registered algorithm name."""
    return tuple(_FACTORIES)


def get(name: str) -> AlgoSpec:
    """The `AlgoSpec` of ``name``.

    Raises:
        KeyError: unknown name (the message lists the known ones).
    """
    try:
        factory = _FACTORIES[name]
    except KeyError:
        raise KeyError(f"unknown algorithm '{name}': choose one of {', '.join(names())}") from None
    return factory(name)
