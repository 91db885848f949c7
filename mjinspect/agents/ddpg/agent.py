"""The DDPG learner: actor, critic, their target copies and Adam optimizers, and the update on a
mini-batch (`DDPGAgent`); the soft target update (`soft_update`); and the map from the actor's
[-1, 1] actions to the env's bounds (`ActionScale`)."""

from __future__ import annotations

import gymnasium
import numpy as np

from mjinspect.agents.ddpg.buffer import Batch
from mjinspect.agents.ddpg.config import DDPGConfig
from mjinspect.agents.ddpg.mlp import MLP, Adam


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
        target_clip: clip the TD target to ``[low, high]`` (HER's target clipping, Plappert et
            al. 2018; baselines' ``her/ddpg.py``); None: no clipping.
        action_l2: coefficient of ``mean(μ(s)²)`` (over the batch and the action entries) added
            to the actor's loss (baselines' ``action_l2``); 0: none.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        cfg: DDPGConfig,
        *,
        rng: np.random.Generator,
        dtype: type[np.floating] = np.float32,
        target_clip: tuple[float, float] | None = None,
        action_l2: float = 0.0,
    ) -> None:
        self.cfg = cfg
        self.target_clip = (
            None if target_clip is None else (float(target_clip[0]), float(target_clip[1]))
        )
        self.action_l2 = float(action_l2)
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
        """``y = r + γ (1 − terminated) Q'(s', μ'(s'))``, clipped to ``target_clip`` if one is
        given; shape ``(batch x 1)`` (reused buffer)."""
        y = self._scratch(batch.obs.shape[0])["y"]
        next_action = self.target_actor.forward(batch.next_obs)
        if not self.cfg.tanh_output:
            np.clip(next_action, -1.0, 1.0, out=next_action)
        q_next = self.target_critic.forward(batch.next_obs, next_action)
        np.subtract(1.0, batch.terminated, out=y)
        y *= self.cfg.gamma
        y *= q_next
        y += batch.rewards
        if self.target_clip is not None:
            np.clip(y, self.target_clip[0], self.target_clip[1], out=y)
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
        loss = self.critic_gradient(batch, rng=rng)
        if self.cfg.critic_weight_decay > 0:
            for w, g in zip(self.critic.weights, self.critic.weight_grads, strict=True):
                g += self.cfg.critic_weight_decay * w
        self.critic_opt.step(then=self._soft_update_critic if soft_update_target else None)
        return loss

    def critic_gradient(self, batch: Batch, *, rng: np.random.Generator | None) -> float:
        """Write d/dθ of ``mean((Q(s, a) − y)²)`` into ``critic.grads`` (``y`` held fixed: it is
        computed by the target networks) and return the loss; no weight decay, no step.

        Args:
            batch: the mini-batch.
            rng: the run's generator (dropout); None: no dropout.
        """
        n = batch.obs.shape[0]
        grad_q = self._scratch(n)["grad_q"]
        y = self.td_target(batch)
        q = self.critic.forward(batch.obs, batch.actions, dropout_rng=rng)
        np.subtract(q, y, out=grad_q)
        loss = float(np.dot(grad_q[:, 0], grad_q[:, 0])) / n
        grad_q *= 2.0 / n
        self.critic.backward(grad_q)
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
        mean_q = self.actor_gradient(batch, rng=rng)
        self.actor_opt.step(then=self._soft_update_actor if soft_update_target else None)
        return mean_q

    def actor_gradient(self, batch: Batch, *, rng: np.random.Generator | None) -> float:
        """Write d/dθ of the actor's loss ``−mean(Q(s, μ(s))) + action_l2 · mean(μ(s)²)`` into
        ``actor.grads`` and return ``mean(Q(s, μ(s)))``; no step.

        Args:
            batch: the mini-batch (its ``obs`` only).
            rng: the run's generator (dropout); None: no dropout.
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
        if self.action_l2 > 0:
            # d/da of l2 · mean over (n x act_dim) of a², on the actor's own output
            grad_action += (2.0 * self.action_l2 / (n * self.act_dim)) * action
        self.actor.backward(grad_action)
        return mean_q

    def actor_loss(self, batch: Batch) -> float:
        """``−mean(Q(s, μ(s))) + action_l2 · mean(μ(s)²)`` without dropout or any change: the
        loss `actor_gradient` differentiates (a linear output is not clipped here either)."""
        action = self.actor.forward(batch.obs)
        penalty = self.action_l2 * float(np.mean(np.square(action)))
        return -float(np.mean(self.critic.forward(batch.obs, action))) + penalty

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
