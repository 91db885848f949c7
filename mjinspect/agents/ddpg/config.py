"""DDPG's hyper-parameters (`DDPGConfig`, every field checked), its presets (`PRESETS`: the
paper's, read and literal, and rl-baselines3-zoo's MuJoCo defaults) and their default budgets."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mjinspect.agents.ddpg.mlp import ACTIVATIONS, Activation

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


# --------------------------------------------------------------------------- goal-conditioned

GoalInputs = Literal["observation_goal", "sorted_keys"]
GOAL_INPUTS: tuple[str, ...] = ("observation_goal", "sorted_keys")
RelabelSplit = Literal["random", "fixed"]
RELABEL_SPLITS: tuple[str, ...] = ("random", "fixed")


@dataclass(frozen=True)
class HERConfig(DDPGConfig):
    """DDPG with hindsight experience replay on a goal env (Andrychowicz et al. 2017).

    Every `DDPGConfig` field means what it means there, with one exception: when ``cycle_episodes``
    is > 0, ``train_freq`` is not read (the updates come in cycles, see ``cycle_episodes``). The
    defaults of the fields added here are stable-baselines3 2.x's ``HerReplayBuffer`` (file
    ``stable_baselines3/her/her_replay_buffer.py``: ``n_sampled_goal=4``,
    ``goal_selection_strategy="future"``) on top of its DDPG, which neither normalises nor clips:
    so a plain `DDPGConfig` on a goal env trains as `as_her` makes it, SB3's DDPG with
    ``HerReplayBuffer`` and that config's values.
    """

    n_sampled_goal: int = 4
    """k of the *future* strategy: a sampled transition's goal is replaced, with probability
    ``1 − 1/(1 + k)`` (0.8 for k = 4), by the goal achieved at a later step of its episode
    (Andrychowicz et al. 2017, Sec. 4.5; baselines' ``her/her_sampler.py``, ``replay_k``);
    0: none."""
    relabel_split: RelabelSplit = "fixed"
    """``"fixed"``: exactly ``int(future_p · batch_size)`` rows of each mini-batch are relabelled,
    as stable-baselines3 2.x's ``HerReplayBuffer.sample`` does; ``"random"``: each row with
    probability ``future_p``, as baselines' ``her/her_sampler.py`` does."""
    normalize: bool = False
    """Normalise observation and goal with running mean and std (baselines' ``her/normalizer.py``)
    before the networks see them."""
    norm_clip_obs: float = 200.0
    """Raw observation and goal entries are clipped to ±this before normalising and before their
    statistics are updated (baselines' ``her/ddpg.py``, ``clip_obs=200``)."""
    norm_clip: float = 5.0
    """Normalised values are clipped to ±this (baselines' ``Normalizer(default_clip_range=5)``)."""
    norm_eps: float = 0.01
    """The normaliser's std is at least this (baselines' ``Normalizer(eps=1e-2)``)."""
    clip_target: bool = False
    """Clip the TD target to the range a discounted sum of the env's rewards can have,
    ``[r_min/(1−γ), r_max/(1−γ)]`` with ``r_min``, ``r_max`` the rewards ``compute_reward``
    gives for missing and for reaching a goal: Fetch's −1/0 give baselines' ``[−1/(1−γ), 0]``
    (``her/ddpg.py``: ``clip_return=1/(1−γ)``, ``clip_pos_returns=True``)."""
    action_l2: float = 0.0
    """Coefficient of ``mean(μ(s)²)`` added to the actor's loss, on its [-1, 1] output (baselines'
    ``action_l2``)."""
    random_eps: float = 0.0
    """Probability of replacing an exploring action by a uniform random one, per step, after the
    noise (baselines' ``random_eps``)."""
    cycle_episodes: int = 0
    """0: update as `DDPGConfig` says (``gradient_steps`` updates every ``train_freq`` env steps,
    each followed by a soft target update). > 0: baselines' cycles: after every this many
    training episodes, ``gradient_steps`` critic and actor steps, then one soft target update with
    ``tau`` (baselines' ``rollout_batch_size``, ``n_batches``, ``polyak = 1 − tau``)."""
    inputs: GoalInputs = "sorted_keys"
    """What the networks read: ``"observation_goal"`` is (observation, desired goal), as baselines'
    actor and critic; ``"sorted_keys"`` is the Dict's arrays in sorted key order (achieved_goal,
    desired_goal, observation), as stable-baselines3's ``MultiInputPolicy`` flattens them."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.n_sampled_goal, bool) or not isinstance(self.n_sampled_goal, int):
            raise TypeError(f"HERConfig.n_sampled_goal must be an int, got {self.n_sampled_goal!r}")
        if isinstance(self.cycle_episodes, bool) or not isinstance(self.cycle_episodes, int):
            raise TypeError(f"HERConfig.cycle_episodes must be an int, got {self.cycle_episodes!r}")
        for name in ("norm_clip_obs", "norm_clip", "norm_eps", "action_l2", "random_eps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise TypeError(f"HERConfig.{name} must be a number, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("normalize", "clip_target"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"HERConfig.{name} must be a bool, got {getattr(self, name)!r}")
        if self.relabel_split not in RELABEL_SPLITS:
            raise ValueError(
                f"HERConfig.relabel_split must be one of {RELABEL_SPLITS}, "
                f"got {self.relabel_split!r}"
            )
        if self.inputs not in GOAL_INPUTS:
            raise ValueError(f"HERConfig.inputs must be one of {GOAL_INPUTS}, got {self.inputs!r}")
        checks = {
            "n_sampled_goal": self.n_sampled_goal >= 0,
            "norm_clip_obs": self.norm_clip_obs > 0,
            "norm_clip": self.norm_clip > 0,
            "norm_eps": self.norm_eps > 0,
            "action_l2": self.action_l2 >= 0,
            "random_eps": 0.0 <= self.random_eps <= 1.0,
            "cycle_episodes": self.cycle_episodes >= 0,
        }
        for name, ok in checks.items():
            if not ok:
                raise ValueError(f"HERConfig.{name} is out of range: {getattr(self, name)!r}")

    @property
    def future_p(self) -> float:
        """Probability that a sampled transition's goal is relabelled: ``1 − 1/(1 + k)``."""
        return 1.0 - 1.0 / (1.0 + self.n_sampled_goal)


def as_her(cfg: DDPGConfig) -> HERConfig:
    """``cfg`` itself if it is a `HERConfig`; else its values with the added fields at their
    defaults (stable-baselines3's ``HerReplayBuffer`` on its DDPG)."""
    if isinstance(cfg, HERConfig):
        return cfg
    return HERConfig(**{f.name: getattr(cfg, f.name) for f in dataclasses.fields(DDPGConfig)})


_HER = HERConfig(
    hidden=(256, 256, 256),
    activation="relu",
    tanh_output=True,
    actor_lr=1e-3,
    critic_lr=1e-3,
    gamma=0.98,
    tau=0.05,
    batch_size=256,
    buffer_size=1_000_000,
    learning_starts=0,
    train_freq=1,
    gradient_steps=40,
    noise="gaussian",
    noise_mu=0.0,
    noise_sigma=0.2,
    eval_interval=2000,
    eval_episodes=10,
    n_sampled_goal=4,
    relabel_split="random",
    normalize=True,
    norm_clip_obs=200.0,
    norm_clip=5.0,
    norm_eps=0.01,
    clip_target=True,
    action_l2=1.0,
    random_eps=0.3,
    cycle_episodes=2,
    inputs="observation_goal",
    note="Plappert et al. 2018 (arXiv:1802.09464, Sec. 2 and Appendix) as OpenAI baselines' "
    "her/experiment/config.py DEFAULT_PARAMS runs it, without its MPI workers (one worker, "
    "rollout_batch_size 2): actor and critic 3x256 ReLU, tanh actor output, Adam lr 1e-3 both, "
    "batch 256, gamma 0.98, polyak 0.95 (tau 0.05), buffer 1e6 transitions, action_l2 1.0, "
    "Gaussian noise 0.2 and a uniform random action with probability 0.3, future strategy k=4, "
    "observation and goal normalised (clip_obs 200, clip 5, eps 0.01), TD target clipped to "
    "[-1/(1-gamma), 0]; cycles of 2 episodes, then 40 gradient steps, then one target update "
    "(n_batches 40); 10 deterministic evaluation episodes (n_test_rollouts 10). Not as baselines: "
    "PyTorch's nn.Linear initialisation (baselines: TensorFlow's Glorot uniform), the actor's "
    "step uses the critic its own step has just updated (baselines computes both gradients "
    "before either step), and the episodes of a cycle run one after the other.",
)

_HER_SB3 = HERConfig(
    hidden=(400, 300),
    activation="relu",
    tanh_output=True,
    actor_lr=1e-3,
    critic_lr=1e-3,
    gamma=0.99,
    tau=0.005,
    batch_size=256,
    buffer_size=1_000_000,
    learning_starts=100,
    train_freq=1,
    gradient_steps=1,
    noise="gaussian",
    noise_mu=0.0,
    noise_sigma=0.1,
    eval_interval=2000,
    eval_episodes=10,
    n_sampled_goal=4,
    relabel_split="fixed",
    normalize=False,
    clip_target=False,
    action_l2=0.0,
    random_eps=0.0,
    cycle_episodes=0,
    inputs="sorted_keys",
    note="stable-baselines3 2.x DDPG('MultiInputPolicy', env, replay_buffer_class="
    "HerReplayBuffer) with its defaults (stable_baselines3/ddpg/ddpg.py, "
    "her/her_replay_buffer.py): net_arch [400, 300] ReLU, learning_rate 1e-3, gamma 0.99, "
    "tau 0.005, batch 256, buffer 1e6, learning_starts 100, train_freq 1, gradient_steps 1, "
    "n_sampled_goal 4, goal_selection_strategy 'future' (goals relabelled when sampled: "
    "int(0.8 * 256) = 204 rows of each batch), the "
    "Dict's arrays concatenated in sorted key order (achieved_goal, desired_goal, observation); "
    "no normalisation, no target clipping, no action L2. The one value not SB3's default: "
    "Gaussian action noise sigma 0.1, because SB3's DDPG has no action noise by default and "
    "would not explore. Evaluation: 10 deterministic episodes every 2000 env steps.",
)

HER_PRESETS: dict[str, HERConfig] = {"her": _HER, "her-sb3": _HER_SB3}
PRESETS.update(HER_PRESETS)

# FetchReach is solved within 20k env steps (the target; rl-baselines3-zoo trains
# her.yml's FetchReach for 20k); harder goal tasks need a budget of their own.
DEFAULT_BUDGETS.update({"her": {"steps": 20_000}, "her-sb3": {"steps": 20_000}})
