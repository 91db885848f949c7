"""Tabular Q-learning and SARSA on discretized observations and actions (the paper's baselines).

**One temporal-difference core.** Both algorithms make the same step: from the row of the next
state ``s'`` pick the next action ``a'`` ε-greedily, then move ``Q(s, a)`` toward
``r + γ · [not terminated] · B`` by the learning rate α, where the bootstrap ``B`` is
``max_a Q(s', a)`` (Q-learning, off-policy) or ``Q(s', a')`` (SARSA, on-policy). ``a'`` is chosen
*before* the update, as SARSA requires; Q-learning uses the same order (its target does not depend
on ``a'``, and any behaviour policy that keeps visiting every pair converges to Q*). Episodes cut
by the time limit (``truncated``) bootstrap as usual; only ``terminated`` ends the return. Ties in
the greedy choice go to the lowest index. With a factored action table (see
`mjinspect.agents.tabular.discretize`) every dimension's ``Q_i(s, a_i)`` moves toward the same
target, whose bootstrap is the mean over dimensions of ``max_k Q_i(s', k)`` or ``Q_i(s', a'_i)``.

**Exploration schedule.** The paper prints ``ε ← log10((e^ε + 1) / 25)`` starting at ε = 0.99,
which is negative after one update (log10(3.69 / 25) ≈ -0.83). It is a garbled copy of the
adaptive schedule of a widely copied CartPole Q-learning tutorial (M. Thiele, "CartPole with
Q-Learning", dev.to/n1try, with ``ada_divisor = 25``, ``min_epsilon = 0.1``):
``ε_e = max(ε_min, min(ε_start, 1 - log10((e + 1) / 25)))`` for episode ``e = 0, 1, …`` — the
``e`` is the episode number, not Euler's number, and the ``1 -`` was lost. That is what
``epsilon_schedule="log10"`` implements: ε stays at ``epsilon_start`` for the first 25 episodes,
then falls by 1 per decade of episodes and reaches ``epsilon_min`` = 0.1 after about
25 · 10^0.9 ≈ 199 episodes (of the paper's 500). ``"constant"`` keeps ε = ``epsilon_start``. ε is
fixed within an episode. Exploring takes a uniformly random action (every dimension random).

**Randomness.** One ``numpy.random.default_rng(seed)`` per run draws, in order of use: the seed of
the first training ``env.reset`` and of every evaluation episode's (later training resets
continue the env's own seeded generator, as Gymnasium intends); at each episode start one uniform
and one random action for the episode's first action; and every 256 of the run's env steps a
block of uniforms (explore when below ε) and random actions, the action after env step ``t``
using entry ``t mod 256``. A run's numbers therefore depend only on its seed and config, never on
which runs share its process, and the same seed gives the same run.

**Evaluation.** Every ``eval_interval`` training env steps (at the first episode end after each
multiple) and once at the end, ``eval_episodes`` greedy episodes (ε = 0) on the run's env, recorded
apart from the training returns.

**Budget.** ``episodes=N`` trains N whole episodes; ``steps=N`` stops after exactly N env steps
(the unfinished last episode is not logged; its steps count).

**Code.** One module per concept: `config` (`TabularConfig`, the presets, `epsilon`), `td` (the
TD core above, as numpy calls over a batch of runs), `discretize` (buckets, state index, action
grid and table layout, and `discretization`, which sets them up for one env and config), `run`
(`RunState`: one run's generator, logs and evaluations), `tables` (`Tables`: the runs' stacked Q
tables), `scalar` (`scalar_loop`: a lone run's TD step on Python scalars), `batch` (`BatchLoop`:
runs in lockstep, each step one numpy call across them), `lockstep` (`Lockstep`,
`train_lockstep`: several runs of one env trained together) and `training` (`train`: one run, on
the scalar loop, or on the batch loop for a factored table). The loops do the same float
operations in the same order, so a run's record does not depend on the path or the group that
trained it. The names below are the agent's API, as `mjinspect.agents.registry` reads it.
"""

from __future__ import annotations

from mjinspect.agents.tabular.config import (
    ALGOS,
    DEFAULT_BUDGETS,
    PRESETS,
    Algo,
    TabularConfig,
    epsilon,
)
from mjinspect.agents.tabular.discretize import Discretization, TableTooLarge, discretization
from mjinspect.agents.tabular.lockstep import (
    LOCKSTEP_FIELDS,
    Lockstep,
    LockstepHook,
    group_key,
    train_lockstep,
)
from mjinspect.agents.tabular.td import (
    factored_select,
    factored_td_step,
    joint_select,
    joint_td_step,
)
from mjinspect.agents.tabular.training import train

__all__ = [
    "ALGOS",
    "DEFAULT_BUDGETS",
    "LOCKSTEP_FIELDS",
    "PRESETS",
    "Algo",
    "Discretization",
    "Lockstep",
    "LockstepHook",
    "TableTooLarge",
    "TabularConfig",
    "discretization",
    "epsilon",
    "factored_select",
    "factored_td_step",
    "group_key",
    "joint_select",
    "joint_td_step",
    "train",
    "train_lockstep",
]
