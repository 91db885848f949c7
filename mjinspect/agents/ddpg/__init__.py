"""Deep Deterministic Policy Gradient (Lillicrap et al., 2016) in numpy: float32, batched.

One actor μ(s) and one critic Q(s, a), each with a target copy updated softly
(``θ' ← τ θ + (1 − τ) θ'``), trained from a ring replay buffer:

* critic: minimise ``mean((Q(s, a) − y)²)`` with ``y = r + γ (1 − terminated) Q'(s', μ'(s'))``.
  Only ``terminated`` stops the bootstrap; a time-limit truncation bootstraps from its real final
  observation, because the task itself did not end there.
* actor: maximise ``mean(Q(s, μ(s)))``; the gradient is dQ/da back-propagated through the critic
  (input gradient only, no critic weight gradients) and then through the actor.

The critic reads the observation and the action concatenated at its input layer, as the paper's
Keras critic does (``Concatenate(obs 17, action 6) → Dense(32)``: 23·32 + 32 = 768 parameters in
its table) and as stable-baselines3 does; Lillicrap et al. instead feed the action into the second
hidden layer.

The actor works in [-1, 1] action units: its output (tanh, or a linear output clipped to [-1, 1])
plus exploration noise, clipped to [-1, 1], is what the buffer stores, and
``low + (a + 1)(high − low)/2`` is what the env receives. Before ``learning_starts`` env steps the
actions are uniform in [-1, 1] and no update is made.

Dropout (the paper's deeper nets use p = 0.2) is applied in the forward passes that are being
trained, i.e. the critic in its update and the actor in its update; target networks, the critic
inside the actor update, action selection and evaluation run without dropout.

Everything random (initial weights, noise, dropout, buffer sampling, random actions, the
evaluation env's seed) draws from one ``np.random.default_rng(seed)``; the training env is reset
with ``seed`` once and its ``action_space`` is seeded with ``seed``. One seed gives a bit-identical
``TrainResult`` on one machine, for one BLAS build and thread count: a threaded matmul may round
differently, and OpenBLAS picks its kernels per CPU model. Measured: the default preset's seed 0 on
HalfCheetah-v5, with the same versions of every library, evaluated 4731 at 100k steps on one
machine and 4564 on another. Run records name the CPU and BLAS kernel (``machine``).

A long run can checkpoint (``train(..., checkpoint=Checkpoint(path, every))``) and, once killed,
resume from its last checkpoint to the same ``TrainResult`` as an uninterrupted run: see
`mjinspect.agents.ddpg.checkpoint`.

On a goal env (a ``Dict`` observation with ``observation``, ``achieved_goal`` and
``desired_goal``, and ``compute_reward``) the same agent trains with hindsight experience replay
(Andrychowicz et al. 2017; Plappert et al. 2018): `mjinspect.agents.ddpg.dispatch` chooses the
loop, `her_training` runs it, `her_buffer` stores episodes and relabels goals with the *future*
strategy, `normalizer` keeps running statistics, `goalenv` reads the goal spaces; presets
``her`` (baselines' HER) and ``her-sb3`` (stable-baselines3's DDPG with ``HerReplayBuffer``).

The modules, one concept each: `config` (`DDPGConfig`, `PRESETS`, `DEFAULT_BUDGETS`), `mlp` (the
networks and Adam), `agent` (`DDPGAgent`, `soft_update`, `ActionScale`), `noise`, `buffer` (the
replay buffer), `checkpoint`, `training` (`train`, `evaluate`) and `version` (`AGENT_VERSION`,
`AGENT_HISTORY`). The names below are the agent's API, as `mjinspect.agents.registry` reads it.
"""

from __future__ import annotations

from mjinspect.agents.ddpg.agent import ActionScale, DDPGAgent, soft_update
from mjinspect.agents.ddpg.checkpoint import Checkpoint
from mjinspect.agents.ddpg.config import (
    DEFAULT_BUDGETS,
    HER_PRESETS,
    NOISE_KINDS,
    PRESETS,
    DDPGConfig,
    HERConfig,
    NoiseKind,
    as_her,
)
from mjinspect.agents.ddpg.dispatch import check_config, check_spaces, train
from mjinspect.agents.ddpg.goalenv import is_goal_env
from mjinspect.agents.ddpg.training import evaluate
from mjinspect.agents.ddpg.version import AGENT_HISTORY, AGENT_VERSION

__all__ = [
    "AGENT_HISTORY",
    "AGENT_VERSION",
    "DEFAULT_BUDGETS",
    "HER_PRESETS",
    "NOISE_KINDS",
    "PRESETS",
    "ActionScale",
    "Checkpoint",
    "DDPGAgent",
    "DDPGConfig",
    "HERConfig",
    "NoiseKind",
    "as_her",
    "check_config",
    "check_spaces",
    "evaluate",
    "is_goal_env",
    "soft_update",
    "train",
]
