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
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium
import numpy as np

from mjinspect.agents.common import EpisodeHook, EpisodeLog, EvalPoint, TrainResult
from mjinspect.agents.ddpg.buffer import Batch, ReplayBuffer
from mjinspect.agents.ddpg.checkpoint import Checkpoint, Checkpointer, Progress, fingerprint
from mjinspect.agents.ddpg.mlp import ACTIVATIONS, MLP, Activation, Adam
from mjinspect.agents.ddpg.noise import GaussianNoise, OrnsteinUhlenbeckNoise, ou_stationary_std
from mjinspect.agents.registry import AgentVersion

# Recorded in every run record (see `mjinspect.agents.registry.AgentVersion`).
AGENT_VERSION = 3
AGENT_HISTORY = (
    AgentVersion(
        2,
        same_results=True,
        change="a faster training step: Adam in cache-sized blocks with the target network's "
        "soft update inside them, and the critic's single output back-propagated by a broadcast "
        "multiply instead of a one-column sgemm; every element goes through the same operations "
        "in the same order as before",
    ),
    AgentVersion(
        3,
        same_results=False,
        change="a faster training step: Adam in ten element-wise passes instead of thirteen (the "
        "moments kept without their (1-β) factors, the step's constants gathered into two "
        "scalars) and in larger blocks, and the actor's dQ/da taken through the critic's action "
        "columns only; the same update up to float32 rounding, which changes what a seed learns",
    ),
)

NoiseKind = Literal["ou", "gaussian"]
NOISE_KINDS: tuple[str, ...] = ("ou", "gaussian")

_INT_FIELDS = (
    "batch_size",
    "buffer_size",
    "learning_starts",
    "train_freq",
    "gradient_steps",
    "eval_interval",
    "eval_episodes",
)
_FLOAT_FIELDS = (
    "dropout",
    "actor_lr",
    "critic_lr",
    "gamma",
    "tau",
    "noise_theta",
    "noise_mu",
    "noise_sigma",
    "noise_dt",
    "critic_weight_decay",
)


@dataclass(frozen=True)
class DDPGConfig:
    """Hyper-parameters of one DDPG run. Every field is checked in ``__post_init__``."""

    hidden: tuple[int, ...] = (400, 300)
    """Hidden layer widths of the actor, and of the critic unless ``critic_hidden`` is given."""
    critic_hidden: tuple[int, ...] | None = None
    """Hidden layer widths of the critic; ``None`` means the same as ``hidden``."""
    activation: Activation = "relu"
    """Hidden activation of both networks: ``"relu"`` or ``"tanh"``."""
    dropout: float = 0.0
    """Dropout probability after every hidden layer of both networks (in their own updates only)."""
    tanh_output: bool = True
    """Squash the actor's output with tanh; if False the output is linear and clipped to [-1, 1]
    before it is executed (the critic's actor-update gradient sees the unclipped output)."""
    actor_lr: float = 1e-3
    """Adam learning rate of the actor."""
    critic_lr: float = 1e-3
    """Adam learning rate of the critic."""
    gamma: float = 0.99
    """Discount factor γ of the TD target."""
    tau: float = 0.005
    """Soft target update fraction: ``θ' ← τ θ + (1 − τ) θ'`` after every gradient step."""
    batch_size: int = 256
    """Mini-batch size of both the critic and the actor update."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity (transitions); capped at the step budget when one is given."""
    learning_starts: int = 10_000
    """Env steps of uniform random actions before the first update."""
    train_freq: int = 1
    """Update every ``train_freq`` env steps."""
    gradient_steps: int = 1
    """Gradient steps (critic + actor + target update) per update."""
    noise: NoiseKind = "gaussian"
    """Exploration noise added to the actor's [-1, 1] output: ``"ou"`` or ``"gaussian"``."""
    noise_theta: float = 0.15
    """OU mean-reversion rate θ (unused by Gaussian noise)."""
    noise_mu: float = 0.0
    """Noise mean μ (OU: asymptotic mean and reset value)."""
    noise_sigma: float = 0.1
    """Noise scale σ (Gaussian: std; OU: diffusion)."""
    noise_dt: float = 1.0
    """OU time step dt of ``x += θ(μ − x)dt + σ√dt ε`` (unused by Gaussian noise)."""
    eval_interval: int = 5000
    """Env steps between deterministic evaluations, plus one at the end (0: only the final one)."""
    eval_episodes: int = 5
    """Episodes per evaluation, on a separate env instance, without noise or dropout (0: none)."""
    critic_weight_decay: float = 0.0
    """L2 penalty coefficient on the critic's weights (Lillicrap et al. used 1e-2)."""
    final_layer_init: float | None = None
    """If set, the last layer of both networks is initialised uniform in ±this (Lillicrap: 3e-3);
    otherwise PyTorch's nn.Linear init, ±1/√fan_in, is used everywhere."""
    note: str = ""
    """Where these values come from; copied to ``TrainResult.notes["config_note"]``."""

    def __post_init__(self) -> None:
        for name in _INT_FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"DDPGConfig.{name} must be an int, got {value!r}")
            object.__setattr__(self, name, int(value))
        for name in _FLOAT_FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise TypeError(f"DDPGConfig.{name} must be a number, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("hidden", "critic_hidden"):
            value = getattr(self, name)
            if value is None and name == "critic_hidden":
                continue
            if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
                raise TypeError(f"DDPGConfig.{name} must be a tuple of ints, got {value!r}")
            widths = tuple(value)
            is_int = [isinstance(w, (int, np.integer)) and not isinstance(w, bool) for w in widths]
            if not all(is_int):
                raise TypeError(f"DDPGConfig.{name} must be a tuple of ints, got {value!r}")
            if not all(w > 0 for w in widths):
                raise ValueError(f"DDPGConfig.{name} widths must be positive, got {value!r}")
            object.__setattr__(self, name, tuple(int(w) for w in widths))
        if not isinstance(self.tanh_output, bool):
            raise TypeError(f"DDPGConfig.tanh_output must be a bool, got {self.tanh_output!r}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(
                f"DDPGConfig.activation must be one of {ACTIVATIONS}, got {self.activation!r}"
            )
        if self.noise not in NOISE_KINDS:
            raise ValueError(f"DDPGConfig.noise must be one of {NOISE_KINDS}, got {self.noise!r}")
        checks = {
            "dropout": 0.0 <= self.dropout < 1.0,
            "actor_lr": self.actor_lr > 0,
            "critic_lr": self.critic_lr > 0,
            "gamma": 0.0 <= self.gamma <= 1.0,
            "tau": 0.0 < self.tau <= 1.0,
            "batch_size": self.batch_size > 0,
            "buffer_size": self.buffer_size > 0,
            "learning_starts": self.learning_starts >= 0,
            "train_freq": self.train_freq > 0,
            "gradient_steps": self.gradient_steps >= 0,
            "noise_sigma": self.noise_sigma >= 0,
            "noise_theta": self.noise_theta > 0,
            "noise_dt": self.noise_dt > 0,
            "eval_interval": self.eval_interval >= 0,
            "eval_episodes": self.eval_episodes >= 0,
            "critic_weight_decay": self.critic_weight_decay >= 0,
        }
        if self.noise == "ou" and not self.noise_theta * self.noise_dt < 2.0:
            raise ValueError(
                "DDPGConfig.noise_theta * noise_dt must be < 2 for a stationary OU process, got "
                f"{self.noise_theta * self.noise_dt!r}"
            )
        for name, ok in checks.items():
            if not ok:
                raise ValueError(f"DDPGConfig.{name} is out of range: {getattr(self, name)!r}")
        if self.final_layer_init is not None:
            if isinstance(self.final_layer_init, bool) or not self.final_layer_init > 0:
                raise ValueError(
                    "DDPGConfig.final_layer_init must be None or > 0, "
                    f"got {self.final_layer_init!r}"
                )
            object.__setattr__(self, "final_layer_init", float(self.final_layer_init))

    @property
    def critic_widths(self) -> tuple[int, ...]:
        """The critic's hidden widths after applying the ``critic_hidden is None`` default."""
        return self.hidden if self.critic_hidden is None else self.critic_hidden


_PAPER_NOTE = (
    "Paper preset (Sec. 'Experiments', HalfCheetah): OU noise θ=0.15, μ=0, σ=0.3, buffer "
    "M'=10000, batch n=100, hidden [32, 16], Adam, actor with a linear output (its 'former "
    "architecture'). The paper prints γ=0.4 and τ=0.99, which cannot both be meant: with its own "
    "update θ' ← τθ + (1−τ)θ', τ=0.99 makes the targets copies of the online nets one step late "
    "(no target network in effect), and γ=0.4 is a horizon of 1/(1−γ) ≈ 1.7 steps. This preset "
    "uses γ=0.99 (the value the paper uses for its other agents on the same task, and DDPG's "
    "usual value) and τ=0.01, reading the printed 0.99 as the fraction of the target *kept* "
    "(Polyak-averaging convention, θ' ← 0.99θ' + 0.01θ). The literal values are the "
    "'paper_literal' preset. Not stated in the paper, chosen here: learning rates 1e-3 (Keras' "
    "Adam default), ReLU hidden activations, OU dt=1 (its discrete-time form), "
    "learning_starts=100, "
    "one gradient step per env step; the paper trained the actor with mini-batch 1, here both "
    "nets use n=100."
)

_PAPER = DDPGConfig(
    hidden=(32, 16),
    activation="relu",
    dropout=0.0,
    tanh_output=False,
    actor_lr=1e-3,
    critic_lr=1e-3,
    gamma=0.99,
    tau=0.01,
    batch_size=100,
    buffer_size=10_000,
    learning_starts=100,
    train_freq=1,
    gradient_steps=1,
    noise="ou",
    noise_theta=0.15,
    noise_mu=0.0,
    noise_sigma=0.3,
    noise_dt=1.0,
    note=_PAPER_NOTE,
)

PRESETS: dict[str, DDPGConfig] = {
    "paper": _PAPER,
    "paper_deep": dataclasses.replace(
        _PAPER,
        hidden=(32, 64, 32, 16),
        dropout=0.2,
        tanh_output=True,
        note="The paper's later architecture: hidden [32, 64, 32, 16], dropout 0.2 after every "
        "hidden layer, tanh actor output; everything else as the 'paper' preset. " + _PAPER_NOTE,
    ),
    "paper_literal": dataclasses.replace(
        _PAPER,
        gamma=0.4,
        tau=0.99,
        note="The 'paper' preset with the paper's printed γ=0.4 and τ=0.99 taken literally "
        "(τ as the fraction of the online weights copied into the targets per step).",
    ),
    "default": DDPGConfig(
        hidden=(400, 300),
        activation="relu",
        dropout=0.0,
        tanh_output=True,
        actor_lr=1e-3,
        critic_lr=1e-3,
        gamma=0.99,
        tau=0.005,
        batch_size=256,
        buffer_size=1_000_000,
        learning_starts=10_000,
        train_freq=1,
        gradient_steps=1,
        noise="gaussian",
        noise_mu=0.0,
        noise_sigma=0.1,
        note="rl-baselines3-zoo's MuJoCo defaults for DDPG/TD3 (hyperparams/ddpg.yml, "
        "'&mujoco-defaults'): net_arch [400, 300], learning_rate 1e-3 (actor and critic), "
        "batch_size 256, learning_starts 10000, normal action noise σ=0.1, train_freq 1, "
        "gradient_steps 1; with stable-baselines3's DDPG defaults for the rest: buffer 1e6, "
        "τ=0.005, γ=0.99, critic on concatenated (obs, action), no weight decay.",
    ),
}


# Default training budgets per preset, for `mjinspect bench` when none is given: the paper trained
# 10 episodes of 1000 steps; for "default", 100k steps (rl-zoo trains 1M, which at ~100 steps/s
# with [400, 300] nets is ~3 h per run on this machine).
DEFAULT_BUDGETS: dict[str, dict[str, int]] = {
    "paper": {"episodes": 10},
    "paper_deep": {"episodes": 10},
    "paper_literal": {"episodes": 10},
    "default": {"steps": 100_000},
}


def soft_update(
    target: np.ndarray, source: np.ndarray, tau: float, *, scratch: np.ndarray | None = None
) -> None:
    """In place ``target ← (1 − τ) target + τ source`` (flat parameter arrays of equal shape)."""
    target *= 1.0 - tau
    if scratch is None:
        target += tau * source
    else:
        np.multiply(source, tau, out=scratch)
        target += scratch


class DDPGAgent:
    """Actor, critic, their targets and optimizers, and the DDPG update on a mini-batch.

    Args:
        obs_dim: observation size.
        act_dim: action size.
        cfg: hyper-parameters.
        rng: generator for the initial weights.
        dtype: ``np.float32`` for training; ``np.float64`` for exact tests.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        cfg: DDPGConfig,
        *,
        rng: np.random.Generator,
        dtype: type[np.floating] = np.float32,
    ) -> None:
        self.cfg = cfg
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        self.dtype = np.dtype(dtype)
        self.actor = MLP(
            obs_dim,
            cfg.hidden,
            act_dim,
            rng=rng,
            activation=cfg.activation,
            dropout=cfg.dropout,
            tanh_output=cfg.tanh_output,
            final_layer_init=cfg.final_layer_init,
            dtype=dtype,
        )
        self.critic = MLP(
            obs_dim + act_dim,
            cfg.critic_widths,
            1,
            rng=rng,
            activation=cfg.activation,
            dropout=cfg.dropout,
            tanh_output=False,
            final_layer_init=cfg.final_layer_init,
            dtype=dtype,
        )
        self.target_actor = self.actor.clone()
        self.target_critic = self.critic.clone()
        self.actor_opt = Adam(self.actor.params, self.actor.grads, lr=cfg.actor_lr)
        self.critic_opt = Adam(self.critic.params, self.critic.grads, lr=cfg.critic_lr)
        # one block of either optimizer (see `mjinspect.agents.ddpg.mlp.Adam`)
        longest = max(b.stop - b.start for b in self.actor_opt.blocks + self.critic_opt.blocks)
        self._soft_scratch = np.zeros(longest, dtype=self.dtype)
        self._buffers: dict[int, dict[str, np.ndarray]] = {}

    def _scratch(self, batch: int) -> dict[str, np.ndarray]:
        bufs = self._buffers.get(batch)
        if bufs is None:
            d = self.dtype
            bufs = {
                "y": np.zeros((batch, 1), dtype=d),
                "grad_q": np.zeros((batch, 1), dtype=d),
                "actor_grad_q": np.full((batch, 1), -1.0 / batch, dtype=d),
            }
            self._buffers[batch] = bufs
        return bufs

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic action μ(s) in [-1, 1] for one observation (no noise, no dropout).

        Args:
            obs: shape ``(obs_dim,)``.

        Returns:
            A new array, shape ``(act_dim,)``.
        """
        a = self.actor.predict(obs.reshape(1, -1))[0]
        if not self.cfg.tanh_output:
            np.clip(a, -1.0, 1.0, out=a)
        return a

    def td_target(self, batch: Batch) -> np.ndarray:
        """``y = r + γ (1 − terminated) Q'(s', μ'(s'))``, shape ``(batch x 1)`` (reused buffer)."""
        y = self._scratch(batch.obs.shape[0])["y"]
        next_action = self.target_actor.forward(batch.next_obs)
        if not self.cfg.tanh_output:
            np.clip(next_action, -1.0, 1.0, out=next_action)
        q_next = self.target_critic.forward(batch.next_obs, next_action)
        np.subtract(1.0, batch.terminated, out=y)
        y *= self.cfg.gamma
        y *= q_next
        y += batch.rewards
        return y

    def critic_loss(self, batch: Batch) -> float:
        """``mean((Q(s, a) − y)²)`` without dropout and without changing anything."""
        y = self.td_target(batch)
        q = self.critic.forward(batch.obs, batch.actions)
        return float(np.mean(np.square(q - y)))

    def update_critic(
        self, batch: Batch, *, rng: np.random.Generator, soft_update_target: bool = False
    ) -> float:
        """One Adam step on the critic's TD loss.

        Args:
            batch: the mini-batch.
            rng: the run's generator (dropout).
            soft_update_target: also soft-update the target critic, block by block inside the
                Adam step while each block is in cache (what ``update_targets`` does for it).

        Returns:
            The loss on this batch before the step (with dropout if the config has it).
        """
        n = batch.obs.shape[0]
        grad_q = self._scratch(n)["grad_q"]
        y = self.td_target(batch)
        q = self.critic.forward(batch.obs, batch.actions, dropout_rng=rng)
        np.subtract(q, y, out=grad_q)
        loss = float(np.dot(grad_q[:, 0], grad_q[:, 0])) / n
        grad_q *= 2.0 / n
        self.critic.backward(grad_q)
        if self.cfg.critic_weight_decay > 0:
            for w, g in zip(self.critic.weights, self.critic.weight_grads, strict=True):
                g += self.cfg.critic_weight_decay * w
        self.critic_opt.step(then=self._soft_update_critic if soft_update_target else None)
        return loss

    def update_actor(
        self, batch: Batch, *, rng: np.random.Generator, soft_update_target: bool = False
    ) -> float:
        """One Adam step on the actor's loss ``−mean(Q(s, μ(s)))``.

        Args:
            batch: the mini-batch.
            rng: the run's generator (dropout).
            soft_update_target: also soft-update the target actor inside the Adam step (see
                ``update_critic``).

        Returns:
            ``mean(Q(s, μ(s)))`` on this batch before the step.
        """
        n = batch.obs.shape[0]
        action = self.actor.forward(batch.obs, dropout_rng=rng)
        q = self.critic.forward(batch.obs, action)
        mean_q = float(q.sum()) / n
        grad_action = self.critic.backward(
            self._scratch(n)["actor_grad_q"],
            param_grads=False,
            input_grad=slice(self.obs_dim, None),
        )
        assert grad_action is not None
        self.actor.backward(grad_action)
        self.actor_opt.step(then=self._soft_update_actor if soft_update_target else None)
        return mean_q

    def _soft_update_actor(self, block: slice) -> None:
        self._soft_update(self.target_actor.params, self.actor.params, block)

    def _soft_update_critic(self, block: slice) -> None:
        self._soft_update(self.target_critic.params, self.critic.params, block)

    def _soft_update(self, target: np.ndarray, source: np.ndarray, block: slice) -> None:
        scratch = self._soft_scratch[: block.stop - block.start]
        soft_update(target[block], source[block], self.cfg.tau, scratch=scratch)

    def update_targets(self) -> None:
        """Soft update of both target networks with ``cfg.tau``."""
        for block in self.actor_opt.blocks:
            self._soft_update_actor(block)
        for block in self.critic_opt.blocks:
            self._soft_update_critic(block)

    def update(self, batch: Batch, *, rng: np.random.Generator) -> tuple[float, float]:
        """Critic step, actor step, target update. Returns (critic loss, mean Q of the actor).

        Each target network is soft-updated inside its online network's Adam step, block by block
        (see `mjinspect.agents.ddpg.mlp.Adam`), not after both steps: the same arithmetic on the
        same values, since the actor's update, the only work between the two places, reads no
        target network; so the result is bit-identical.
        """
        critic_loss = self.update_critic(batch, rng=rng, soft_update_target=True)
        mean_q = self.update_actor(batch, rng=rng, soft_update_target=True)
        return critic_loss, mean_q


class ActionScale:
    """Maps [-1, 1] actions to a Box's bounds: ``low + (a + 1)(high − low)/2``.

    Args:
        space: a bounded Box action space.

    Raises:
        ValueError: a bound is infinite.
    """

    def __init__(self, space: gymnasium.spaces.Box) -> None:
        low = np.asarray(space.low, dtype=np.float64)
        high = np.asarray(space.high, dtype=np.float64)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError(f"DDPG needs a bounded action space, got {space}")
        self.low = low
        self.half_range = (high - low) / 2.0
        self.dtype = space.dtype

    def __call__(self, a: np.ndarray) -> np.ndarray:
        """The env action for ``a`` in [-1, 1], in the space's dtype."""
        return (self.low + (a + 1.0) * self.half_range).astype(self.dtype)


def _evaluation_env(env: gymnasium.Env) -> tuple[gymnasium.Env, str]:
    """A separate instance of the same task, and how it was made.

    Prefers the env's full spec (id, kwargs, time limit and recorded wrappers); if a wrapper cannot
    be recreated from it, the registered task with the same kwargs and time limit; without a spec,
    a deep copy.
    """
    spec = env.spec
    if spec is None:
        return copy.deepcopy(env), "deep copy of the training env (it has no spec)"
    try:
        return gymnasium.make(spec), "gymnasium.make(env.spec)"
    except (ValueError, gymnasium.error.Error):
        made = gymnasium.make(spec.id, max_episode_steps=spec.max_episode_steps, **spec.kwargs)
        return made, (
            "gymnasium.make(env.spec.id, max_episode_steps=..., **env.spec.kwargs): the training "
            "env has wrappers that cannot be recreated from its spec"
        )


def evaluate(
    agent: DDPGAgent,
    env: gymnasium.Env,
    *,
    episodes: int,
    scale: ActionScale,
    env_steps: int,
    seed: int | None = None,
) -> EvalPoint:
    """Run deterministic episodes (no noise, no dropout) and record returns and lengths.

    Args:
        agent: the agent whose actor acts.
        env: the evaluation env (not the training env).
        episodes: number of episodes.
        scale: [-1, 1] → action bounds.
        env_steps: training env steps so far, recorded in the ``EvalPoint``.
        seed: seed for the first reset (later resets continue the env's own RNG).
    """
    returns: list[float] = []
    lengths: list[int] = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed if k == 0 else None)
        ret, length, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(scale(agent.act(obs)))
            ret += float(reward)
            length += 1
            done = terminated or truncated
        returns.append(ret)
        lengths.append(length)
    return EvalPoint(env_steps=env_steps, returns=returns, lengths=lengths)


def _noise(
    cfg: DDPGConfig, act_dim: int, rng: np.random.Generator
) -> OrnsteinUhlenbeckNoise | GaussianNoise:
    """The exploration noise ``cfg.noise`` names, drawing from the run's generator."""
    if cfg.noise == "ou":
        return OrnsteinUhlenbeckNoise(
            act_dim,
            theta=cfg.noise_theta,
            mu=cfg.noise_mu,
            sigma=cfg.noise_sigma,
            dt=cfg.noise_dt,
            rng=rng,
        )
    return GaussianNoise(act_dim, mu=cfg.noise_mu, sigma=cfg.noise_sigma, rng=rng)


def check_spaces(env: gymnasium.Env) -> None:
    """Raise ValueError unless ``env`` has a 1-D Box observation and a 1-D Box action space."""
    obs_space, act_space = env.observation_space, env.action_space
    if not isinstance(obs_space, gymnasium.spaces.Box) or len(obs_space.shape) != 1:
        raise ValueError(
            f"DDPG needs a 1-D Box observation space, got {type(obs_space).__name__} "
            f"{getattr(obs_space, 'shape', None) or ''}".rstrip()
        )
    if not isinstance(act_space, gymnasium.spaces.Box) or len(act_space.shape) != 1:
        raise ValueError(f"DDPG needs a 1-D Box action space, got {act_space}")


def train(
    env: gymnasium.Env,
    cfg: DDPGConfig,
    *,
    seed: int,
    steps: int | None = None,
    episodes: int | None = None,
    on_episode: EpisodeHook | None = None,
    checkpoint: Checkpoint | None = None,
) -> TrainResult:
    """Train DDPG on ``env`` until ``steps`` env steps or ``episodes`` episodes, whichever is first.

    Args:
        env: a Gymnasium env with a 1-D Box observation and a bounded Box action space (made with
            ``gymnasium.make``, so it carries its TimeLimit).
        cfg: hyper-parameters (see ``PRESETS``).
        seed: seeds the run's one generator, the env's first reset and its action space.
        steps: env-step budget.
        episodes: training-episode budget.
        on_episode: called with (episode index, log) after each training episode.
        checkpoint: save the state there every ``checkpoint.every`` env steps (at an episode end)
            and resume from it if it holds a state of this same run (same env, config, seed and
            budget); the caller deletes it once the result is safe.

    Returns:
        Per-episode logs (return, length, terminated, sums of ``reward_*`` info terms), evaluation
        points every ``cfg.eval_interval`` env steps and at the end, and notes on the run.

    Raises:
        ValueError: if neither budget is given or the spaces are not supported.
    """
    if steps is None and episodes is None:
        raise ValueError("train needs a budget: steps=..., episodes=..., or both")
    if steps is not None and steps < 0 or episodes is not None and episodes < 0:
        raise ValueError(f"budgets must be >= 0, got steps={steps}, episodes={episodes}")
    check_spaces(env)
    obs_space, act_space = env.observation_space, env.action_space
    obs_dim, act_dim = obs_space.shape[0], act_space.shape[0]
    scale = ActionScale(act_space)

    rng = np.random.default_rng(seed)
    agent = DDPGAgent(obs_dim, act_dim, cfg, rng=rng)
    capacity = cfg.buffer_size if steps is None else max(1, min(cfg.buffer_size, steps))
    buffer = ReplayBuffer(capacity, obs_dim, act_dim)
    noise = _noise(cfg, act_dim, rng)
    do_eval = cfg.eval_episodes > 0
    eval_seed = int(rng.integers(2**31 - 1))
    eval_env, eval_env_how = _evaluation_env(env) if do_eval else (None, "no evaluation")

    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    obs32 = np.asarray(obs, dtype=np.float32)
    noise.reset()
    run = Progress()
    ep_return, ep_length = 0.0, 0
    ep_terms: dict[str, float] = {}

    def run_eval() -> None:
        assert eval_env is not None
        reached = run.elapsed()
        point = evaluate(
            agent,
            eval_env,
            episodes=cfg.eval_episodes,
            scale=scale,
            env_steps=run.n_steps,
            seed=None if run.eval_seeded else eval_seed,
        )
        point.wall_time_s = reached
        run.result.evals.append(point)
        run.eval_seeded = True

    saver = None
    if checkpoint is not None:
        saver = Checkpointer(
            checkpoint,
            fingerprint(
                env, cfg, seed=seed, steps=steps, episodes=episodes, agent_version=AGENT_VERSION
            ),
            agent=agent,
            buffer=buffer,
            noise=noise,
            rng=rng,
            env=env,
            eval_env=eval_env,
        )
    if saver is not None and saver.restore(run):
        # the checkpoint was taken at an episode end, before the reset: carry on from there
        obs, _ = env.reset()
        obs32 = np.asarray(obs, dtype=np.float32)
        noise.reset()
        due = do_eval and cfg.eval_interval > 0 and run.n_steps % cfg.eval_interval == 0
        if due and (not run.result.evals or run.result.evals[-1].env_steps != run.n_steps):
            run_eval()

    try:
        while (steps is None or run.n_steps < steps) and (
            episodes is None or len(run.result.episodes) < episodes
        ):
            # random actions until learning starts, so the first batches sample a broad spread
            if run.n_steps < cfg.learning_starts:
                action = rng.uniform(-1.0, 1.0, size=act_dim).astype(np.float32)
            else:
                action = agent.act(obs32)
                action += noise.sample()
                np.clip(action, -1.0, 1.0, out=action)
            next_obs, reward, terminated, truncated, info = env.step(scale(action))
            run.n_steps += 1
            next32 = np.asarray(next_obs, dtype=np.float32)
            buffer.add(obs32, action, float(reward), next32, bool(terminated))
            ep_return += float(reward)
            ep_length += 1
            for key, value in info.items():
                if key.startswith("reward_"):
                    ep_terms[key] = ep_terms.get(key, 0.0) + float(value)

            if run.n_steps >= cfg.learning_starts and run.n_steps % cfg.train_freq == 0:
                for _ in range(cfg.gradient_steps):
                    batch = buffer.sample(cfg.batch_size, rng)
                    run.critic_loss, run.mean_q = agent.update(batch, rng=rng)
                    run.n_updates += 1

            if terminated or truncated:
                log = EpisodeLog(
                    ret=ep_return,
                    length=ep_length,
                    terminated=bool(terminated),
                    reward_terms=ep_terms,
                    env_steps=run.n_steps,
                )
                run.result.episodes.append(log)
                if on_episode is not None:
                    on_episode(len(run.result.episodes) - 1, log)
                ep_return, ep_length, ep_terms = 0.0, 0, {}
                if saver is not None and saver.due(run.n_steps):
                    saver.save(run)
                obs, _ = env.reset()
                obs32 = np.asarray(obs, dtype=np.float32)
                noise.reset()
            else:
                obs32 = next32

            if do_eval and cfg.eval_interval > 0 and run.n_steps % cfg.eval_interval == 0:
                run_eval()
        if do_eval and (not run.result.evals or run.result.evals[-1].env_steps != run.n_steps):
            run_eval()
    finally:
        if eval_env is not None:
            eval_env.close()

    result = run.result
    result.env_steps = run.n_steps
    result.notes = _notes(cfg, run, eval_seed=eval_seed, eval_env_how=eval_env_how)
    return result


def _notes(cfg: DDPGConfig, run: Progress, *, eval_seed: int, eval_env_how: str) -> dict[str, Any]:
    """What the run record says about how this run was trained."""
    ou_std = (
        ou_stationary_std(theta=cfg.noise_theta, sigma=cfg.noise_sigma, dt=cfg.noise_dt)
        if cfg.noise == "ou"
        else math.nan
    )
    return {
        "algorithm": "DDPG",
        "config": dataclasses.asdict(cfg),
        "config_note": cfg.note,
        "critic_input": "observation and action concatenated at the critic's input layer",
        "td_target": "y = r + gamma * (1 - terminated) * Q'(s', mu'(s')); time-limit "
        "truncations bootstrap",
        "noise": (
            "Ornstein-Uhlenbeck x += theta*(mu - x)*dt + sigma*sqrt(dt)*N(0,1), reset to mu "
            f"each episode; stationary std {ou_std:.4g}"
            if cfg.noise == "ou"
            else f"Gaussian N({cfg.noise_mu}, {cfg.noise_sigma}^2) per step"
        )
        + ", added in [-1, 1] units, then clipped to [-1, 1]",
        "action_scaling": "env action = low + (a + 1) * (high - low) / 2 for a in [-1, 1]",
        "dropout": "in the critic's and the actor's own update passes only"
        if cfg.dropout > 0
        else "none",
        "random_steps": min(cfg.learning_starts, run.n_steps),
        "gradient_steps": run.n_updates,
        "last_critic_loss": run.critic_loss,
        "last_actor_mean_q": run.mean_q,
        "eval_seed": eval_seed,
        "eval_env": eval_env_how,
    }
