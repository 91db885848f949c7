"""DDPG: noise, replay buffer, the update's pieces, determinism, smoke runs and a learning check."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from mjinspect.agents import ddpg, registry
from mjinspect.agents.ddpg import mlp, training
from mjinspect.agents.ddpg.buffer import Batch, ReplayBuffer
from mjinspect.agents.ddpg.mlp import Adam
from mjinspect.agents.ddpg.noise import GaussianNoise, OrnsteinUhlenbeckNoise, ou_stationary_std

# A small, quick configuration for runs inside tests.
SMALL = dataclasses.replace(
    ddpg.PRESETS["default"],
    hidden=(32, 32),
    batch_size=32,
    buffer_size=10_000,
    learning_starts=100,
    eval_interval=200,
    eval_episodes=2,
)


# --- noise ---------------------------------------------------------------------------------------


def _ou_samples(*, theta, mu, sigma, dt, n_steps, burn_in, dims=200, seed=0):
    noise = OrnsteinUhlenbeckNoise(
        dims,
        theta=theta,
        mu=mu,
        sigma=sigma,
        dt=dt,
        rng=np.random.default_rng(seed),
        dtype=np.float64,
    )
    for _ in range(burn_in):
        noise.sample()
    return np.stack([noise.sample() for _ in range(n_steps)])


def test_ou_dt1_matches_the_exact_discrete_stationary_std():
    theta, sigma = 0.15, 0.3
    x = _ou_samples(theta=theta, mu=0.5, sigma=sigma, dt=1.0, n_steps=2000, burn_in=100)
    exact = ou_stationary_std(theta=theta, sigma=sigma, dt=1.0)
    continuous = sigma / math.sqrt(2 * theta)
    # The test can tell the two apart: they differ by 3.8 % and the estimate is within 2 %.
    assert abs(exact / continuous - 1) > 0.035
    assert abs(x.std() / exact - 1) < 0.02
    assert abs(x.mean() - 0.5) < 0.05  # μ is the asymptotic mean (the paper's "− μ" typo is not)
    # Successive samples are correlated with coefficient 1 − θ dt.
    c = x - x.mean()
    lag1 = float(np.sum(c[1:] * c[:-1]) / np.sum(c[:-1] ** 2))
    assert abs(lag1 - (1 - theta)) < 0.02


def test_ou_small_dt_approaches_sigma_over_sqrt_2theta():
    theta, sigma, dt = 0.15, 0.3, 0.05
    x = _ou_samples(theta=theta, mu=0.0, sigma=sigma, dt=dt, n_steps=3000, burn_in=700, dims=300)
    assert abs(x.std() / (sigma / math.sqrt(2 * theta)) - 1) < 0.05


def test_ou_reset_and_seeding():
    kw = dict(theta=0.15, mu=0.2, sigma=0.3, dt=1.0)
    a = OrnsteinUhlenbeckNoise(3, rng=np.random.default_rng(5), **kw)
    b = OrnsteinUhlenbeckNoise(3, rng=np.random.default_rng(5), **kw)
    first = [a.sample() for _ in range(10)]
    np.testing.assert_array_equal(first, [b.sample() for _ in range(10)])
    a.reset()
    np.testing.assert_array_equal(a.state, np.full(3, 0.2, dtype=np.float32))
    assert first[0].dtype == np.float32


def test_gaussian_noise_statistics():
    noise = GaussianNoise(4, mu=0.1, sigma=0.2, rng=np.random.default_rng(0))
    x = np.stack([noise.sample() for _ in range(20_000)])
    assert abs(x.mean() - 0.1) < 0.005
    assert abs(x.std() - 0.2) < 0.005
    c = x - x.mean()
    assert abs(float(np.sum(c[1:] * c[:-1]) / np.sum(c**2))) < 0.02  # uncorrelated in time


# --- replay buffer -------------------------------------------------------------------------------


def _fill(buf: ReplayBuffer, values) -> None:
    for i in values:
        buf.add(np.full(2, i), np.full(1, -i), float(i), np.full(2, i + 1), i % 3 == 0)


def test_buffer_wraps_around_overwriting_the_oldest():
    buf = ReplayBuffer(5, 2, 1)
    _fill(buf, range(3))
    assert len(buf) == 3 and buf.pos == 3
    _fill(buf, range(10, 14))  # slots 3, 4, then wraps: 12 and 13 overwrite 0 and 1
    assert len(buf) == 5 and buf.pos == 2
    np.testing.assert_array_equal(buf.rewards[:, 0], [12, 13, 2, 10, 11])
    np.testing.assert_array_equal(buf.next_obs[:, 0], [13, 14, 3, 11, 12])
    np.testing.assert_array_equal(buf.actions[:, 0], [-12, -13, -2, -10, -11])
    np.testing.assert_array_equal(buf.terminated[:, 0], [1, 0, 0, 0, 0])


def test_buffer_samples_only_valid_rows_consistently_and_reproducibly():
    buf = ReplayBuffer(100, 2, 1)
    _fill(buf, range(10))
    batch = buf.sample(4000, np.random.default_rng(0))
    assert set(np.unique(batch.rewards[:, 0])) == set(range(10))  # every valid row, nothing else
    counts = np.bincount(batch.rewards[:, 0].astype(int))
    assert counts.min() > 300  # roughly uniform (400 expected each)
    # The columns of a row stay together.
    np.testing.assert_array_equal(batch.obs[:, 0], batch.rewards[:, 0])
    np.testing.assert_array_equal(batch.next_obs[:, 0], batch.rewards[:, 0] + 1)
    np.testing.assert_array_equal(batch.actions[:, 0], -batch.rewards[:, 0])
    np.testing.assert_array_equal(batch.terminated[:, 0], batch.rewards[:, 0] % 3 == 0)
    again = buf.sample(4000, np.random.default_rng(0)).rewards.copy()
    np.testing.assert_array_equal(again, batch.rewards)
    assert batch.obs.dtype == np.float32
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(3, 1, 1).sample(2, np.random.default_rng(0))


# --- the update ----------------------------------------------------------------------------------


def _random_batch(rng, n, obs_dim=3, act_dim=2, dtype=np.float64, terminated=None) -> Batch:
    term = rng.random((n, 1)) < 0.3 if terminated is None else terminated
    return Batch(
        obs=rng.standard_normal((n, obs_dim)).astype(dtype),
        actions=rng.uniform(-1, 1, (n, act_dim)).astype(dtype),
        rewards=rng.standard_normal((n, 1)).astype(dtype),
        next_obs=rng.standard_normal((n, obs_dim)).astype(dtype),
        terminated=term.astype(dtype),
    )


def test_td_target_bootstraps_unless_terminated():
    rng = np.random.default_rng(0)
    cfg = dataclasses.replace(SMALL, gamma=0.9)
    agent = ddpg.DDPGAgent(3, 2, cfg, rng=rng, dtype=np.float64)
    batch = _random_batch(rng, 16)
    y = agent.td_target(batch).copy()
    # By hand, from the target networks' parameters.
    h = batch.next_obs
    for w, b in zip(agent.target_actor.weights[:-1], agent.target_actor.biases[:-1], strict=True):
        h = np.maximum(h @ w + b, 0)
    a_next = np.tanh(h @ agent.target_actor.weights[-1] + agent.target_actor.biases[-1])
    h = np.concatenate([batch.next_obs, a_next], axis=1)
    for w, b in zip(agent.target_critic.weights[:-1], agent.target_critic.biases[:-1], strict=True):
        h = np.maximum(h @ w + b, 0)
    q_next = h @ agent.target_critic.weights[-1] + agent.target_critic.biases[-1]
    expected = batch.rewards + 0.9 * (1 - batch.terminated) * q_next
    np.testing.assert_allclose(y, expected, rtol=1e-12)
    done = batch.terminated[:, 0] == 1
    assert done.any() and (~done).any()
    np.testing.assert_array_equal(y[done], batch.rewards[done])


def test_critic_update_lowers_the_critic_loss_on_a_fixed_batch():
    rng = np.random.default_rng(1)
    agent = ddpg.DDPGAgent(3, 2, SMALL, rng=rng)
    batch = _random_batch(rng, 32, dtype=np.float32)
    before = agent.critic_loss(batch)
    actor_before = agent.actor.params.copy()
    targets_before = agent.target_critic.params.copy()
    losses = [agent.update_critic(batch, rng=rng) for _ in range(300)]
    after = agent.critic_loss(batch)
    assert losses[0] == pytest.approx(before, rel=1e-5)
    assert after < 0.5 * before
    np.testing.assert_array_equal(agent.actor.params, actor_before)  # only the critic moved
    np.testing.assert_array_equal(agent.target_critic.params, targets_before)


def test_actor_update_raises_q_of_its_actions():
    rng = np.random.default_rng(2)
    agent = ddpg.DDPGAgent(3, 2, SMALL, rng=rng)
    batch = _random_batch(rng, 32, dtype=np.float32)
    critic_before = agent.critic.params.copy()
    qs = [agent.update_actor(batch, rng=rng) for _ in range(50)]
    assert qs[-1] > qs[0]
    np.testing.assert_array_equal(agent.critic.params, critic_before)


def test_actor_gradient_is_the_chain_rule_through_the_critic():
    rng = np.random.default_rng(3)
    agent = ddpg.DDPGAgent(3, 2, SMALL, rng=rng, dtype=np.float64)
    obs = rng.standard_normal((6, 3))

    def objective() -> float:
        return -float(agent.critic.forward(obs, agent.actor.forward(obs).copy()).mean())

    agent.critic.forward(obs, agent.actor.forward(obs))
    grad_action = agent.critic.backward(
        np.full((6, 1), -1 / 6), param_grads=False, input_grad=slice(3, None)
    )
    agent.actor.backward(grad_action)
    analytic = agent.actor.grads.copy()
    numeric = np.zeros_like(analytic)
    for j in range(analytic.size):
        orig = agent.actor.params[j]
        agent.actor.params[j] = orig + 1e-6
        plus = objective()
        agent.actor.params[j] = orig - 1e-6
        minus = objective()
        agent.actor.params[j] = orig
        numeric[j] = (plus - minus) / 2e-6
    np.testing.assert_allclose(analytic, numeric, atol=1e-8)
    assert np.abs(analytic).max() > 1e-4


def test_soft_update_math():
    target = np.array([1.0, 2.0, 3.0], dtype=np.float32)
    source = np.array([3.0, 2.0, -1.0], dtype=np.float32)
    ddpg.soft_update(target, source, 0.25, scratch=np.empty(3, np.float32))
    np.testing.assert_allclose(target, [1.5, 2.0, 2.0])
    ddpg.soft_update(target, source, 1.0)
    np.testing.assert_array_equal(target, source)

    rng = np.random.default_rng(0)
    agent = ddpg.DDPGAgent(3, 2, dataclasses.replace(SMALL, tau=0.1), rng=rng)
    np.testing.assert_array_equal(agent.target_actor.params, agent.actor.params)
    agent.actor.params += 1.0
    start = agent.target_actor.params.copy()
    agent.update_targets()
    np.testing.assert_allclose(agent.target_actor.params, start + 0.1, atol=1e-6)


def test_update_with_the_soft_updates_inside_the_adam_steps_is_bit_identical_to_one_after():
    cfg = dataclasses.replace(SMALL, hidden=(40, 30), tau=0.05, dropout=0.1)
    fused, apart = (ddpg.DDPGAgent(3, 2, cfg, rng=np.random.default_rng(4)) for _ in range(2))
    for agent in (fused, apart):  # small blocks, so each network's step runs over several
        agent.actor_opt = Adam(agent.actor.params, agent.actor.grads, lr=1e-3, block=500)
        agent.critic_opt = Adam(agent.critic.params, agent.critic.grads, lr=1e-3, block=500)
    batches, fused_rng, apart_rng = (np.random.default_rng(k) for k in (5, 6, 6))
    for _ in range(3):
        batch = _random_batch(batches, 16, dtype=np.float32)
        got = fused.update(batch, rng=fused_rng)
        want = (apart.update_critic(batch, rng=apart_rng), apart.update_actor(batch, rng=apart_rng))
        apart.update_targets()
        assert got == want
    for net in ("actor", "critic", "target_actor", "target_critic"):
        np.testing.assert_array_equal(getattr(fused, net).params, getattr(apart, net).params)
    assert len(fused.critic_opt.blocks) > 1
    assert not np.array_equal(fused.target_critic.params, fused.critic.params)


def test_action_scaling_maps_unit_box_to_bounds():
    space = gym.spaces.Box(low=np.array([-3.0, 0.0]), high=np.array([3.0, 2.0]), dtype=np.float32)
    scale = ddpg.ActionScale(space)
    np.testing.assert_allclose(scale(np.array([-1.0, -1.0])), [-3.0, 0.0])
    np.testing.assert_allclose(scale(np.array([1.0, 1.0])), [3.0, 2.0])
    np.testing.assert_allclose(scale(np.array([0.0, 0.5])), [0.0, 1.5])
    with pytest.raises(ValueError, match="bounded"):
        ddpg.ActionScale(gym.spaces.Box(-np.inf, np.inf, (1,)))


# --- config and presets --------------------------------------------------------------------------


def test_config_types_do_not_lie():
    with pytest.raises(TypeError, match="learning_starts"):
        ddpg.DDPGConfig(learning_starts=25e3)
    with pytest.raises(TypeError, match="hidden"):
        ddpg.DDPGConfig(hidden=(32.0, 16))
    with pytest.raises(ValueError, match="noise"):
        ddpg.DDPGConfig(noise="pink")
    with pytest.raises(ValueError, match="tau"):
        ddpg.DDPGConfig(tau=0.0)
    cfg = ddpg.DDPGConfig(hidden=[32, 64, 32, 16], gamma=1)
    assert cfg.hidden == (32, 64, 32, 16) and isinstance(cfg.gamma, float)
    assert cfg.critic_widths == cfg.hidden
    for preset in ddpg.PRESETS.values():
        for f in dataclasses.fields(preset):
            if f.type == "int":
                assert type(getattr(preset, f.name)) is int, f.name


def test_presets_record_the_paper_values_and_the_reading_of_gamma_tau():
    paper = ddpg.PRESETS["paper"]
    assert (paper.hidden, paper.batch_size, paper.buffer_size) == ((32, 16), 100, 10_000)
    assert (paper.noise, paper.noise_theta, paper.noise_mu, paper.noise_sigma) == (
        "ou",
        0.15,
        0.0,
        0.3,
    )
    assert (paper.gamma, paper.tau) == (0.99, 0.01)
    assert "0.4" in paper.note and "0.99" in paper.note
    literal = ddpg.PRESETS["paper_literal"]
    assert (literal.gamma, literal.tau) == (0.4, 0.99)
    deep = ddpg.PRESETS["paper_deep"]
    assert deep.hidden == (32, 64, 32, 16) and deep.dropout == 0.2 and deep.tanh_output
    default = ddpg.PRESETS["default"]
    assert (default.hidden, default.tau, default.batch_size) == ((400, 300), 0.005, 256)
    assert "rl-baselines3-zoo" in default.note


# --- training runs -------------------------------------------------------------------------------


def test_same_seed_gives_a_bit_identical_result_and_another_seed_does_not():
    cfg = dataclasses.replace(SMALL, noise="ou", dropout=0.1)
    runs = [ddpg.train(gym.make("InvertedPendulum-v5"), cfg, seed=s, steps=400) for s in (3, 3, 4)]
    assert runs[0] == runs[1]
    assert runs[0].episodes != runs[2].episodes
    assert runs[0].notes["gradient_steps"] == 400 - 100 + 1


def test_blocks_and_the_soft_updates_inside_them_do_not_change_a_run(monkeypatch):
    # Version 2's speedups compute the same arithmetic in another order of blocks (see
    # ddpg.AGENT_HISTORY): with them taken out (whole-vector Adam passes, both soft updates after
    # the actor's step, a matmul over the critic's single output) a seeded run must give the
    # same result, bit for bit.
    cfg = dataclasses.replace(SMALL, hidden=(300, 200), noise="ou", dropout=0.1)  # several blocks
    now = ddpg.train(gym.make("InvertedPendulum-v5"), cfg, seed=5, steps=250)
    assert len(ddpg.DDPGAgent(4, 1, cfg, rng=np.random.default_rng(0)).actor_opt.blocks) > 1

    def update_unfused(self, batch, *, rng):
        losses = self.update_critic(batch, rng=rng), self.update_actor(batch, rng=rng)
        self.update_targets()
        return losses

    whole = Adam.__init__
    monkeypatch.setattr(Adam, "__init__", lambda self, *a, **k: whole(self, *a, **k, block=0))
    monkeypatch.setattr(ddpg.DDPGAgent, "update", update_unfused)
    monkeypatch.setattr(mlp, "_matmul_into", lambda a, b, out: np.matmul(a, b, out=out))
    assert ddpg.train(gym.make("InvertedPendulum-v5"), cfg, seed=5, steps=250) == now


def test_the_history_says_which_records_the_installed_agent_computes_again():
    spec = registry.get("ddpg")
    assert spec.version == ddpg.AGENT_VERSION == ddpg.AGENT_HISTORY[-1].version
    assert [h.version for h in ddpg.AGENT_HISTORY] == list(range(2, ddpg.AGENT_VERSION + 1))
    assert spec.same_results(ddpg.AGENT_VERSION)
    assert not spec.same_results(2) and not spec.same_results(1)  # version 3 rounds differently


# the HER presets train on goal envs: tests/agents/test_her.py
@pytest.mark.parametrize("preset", sorted(set(ddpg.PRESETS) - set(ddpg.HER_PRESETS)))
def test_every_preset_trains(preset):
    cfg = dataclasses.replace(
        ddpg.PRESETS[preset], learning_starts=50, batch_size=16, eval_interval=100, eval_episodes=1
    )
    result = ddpg.train(gym.make("HalfCheetah-v5", max_episode_steps=100), cfg, seed=0, steps=120)
    assert result.notes["gradient_steps"] == 71
    assert math.isfinite(result.notes["last_critic_loss"])
    assert math.isfinite(result.notes["last_actor_mean_q"])
    assert result.notes["config_note"] == ddpg.PRESETS[preset].note
    assert [e.env_steps for e in result.evals] == [100, 120]


class _Recorder(gym.Wrapper):
    """Records the actions the env receives."""

    def __init__(self, env):
        super().__init__(env)
        self.actions: list[np.ndarray] = []

    def step(self, action):
        self.actions.append(np.array(action))
        return self.env.step(action)


@pytest.mark.parametrize("env_id", ["InvertedPendulum-v5", "HalfCheetah-v5"])
def test_smoke_run(env_id):
    env = _Recorder(gym.make(env_id, max_episode_steps=150))
    hook_calls = []
    result = ddpg.train(
        env, SMALL, seed=0, steps=300, on_episode=lambda i, log: hook_calls.append((i, log))
    )
    assert result.env_steps == 300
    assert len(env.actions) == 300
    low, high = env.action_space.low, env.action_space.high
    acts = np.stack(env.actions)
    assert np.all(acts >= low) and np.all(acts <= high)
    assert acts.min() < 0.5 * low.min() and acts.max() > 0.5 * high.max()  # scaled, not [-1, 1]
    assert [i for i, _ in hook_calls] == list(range(len(result.episodes)))
    assert sum(e.length for e in result.episodes) <= 300
    assert [e.env_steps for e in result.evals] == [200, 300]
    assert all(len(e.returns) == 2 for e in result.evals)
    assert 0 < result.evals[0].wall_time_s < result.evals[1].wall_time_s
    for ep in result.episodes:
        assert ep.reward_terms and all(k.startswith("reward_") for k in ep.reward_terms)
        assert sum(ep.reward_terms.values()) == pytest.approx(ep.ret, rel=1e-6, abs=1e-6)
    if env_id == "HalfCheetah-v5":  # never terminates: every episode is a time-limit truncation
        assert [e.length for e in result.episodes] == [150, 150]
        assert not any(e.terminated for e in result.episodes)
    else:
        assert any(e.terminated for e in result.episodes)
    assert math.isfinite(result.notes["last_critic_loss"])


def test_truncated_transitions_are_stored_as_not_terminal(monkeypatch):
    flags: list[bool] = []

    class Spy(ReplayBuffer):
        def add(self, obs, action, reward, next_obs, terminated):
            flags.append(terminated)
            super().add(obs, action, reward, next_obs, terminated)

    monkeypatch.setattr(training, "ReplayBuffer", Spy)  # the buffer train makes
    cfg = dataclasses.replace(SMALL, eval_episodes=0)
    result = ddpg.train(gym.make("HalfCheetah-v5", max_episode_steps=20), cfg, seed=0, steps=60)
    assert len(result.episodes) == 3 and not any(flags)  # three truncations, none terminal
    flags.clear()
    result = ddpg.train(gym.make("InvertedPendulum-v5"), cfg, seed=0, steps=60)
    assert sum(flags) == sum(e.terminated for e in result.episodes) >= 1


def test_budget_by_episodes_and_errors():
    result = ddpg.train(
        gym.make("InvertedPendulum-v5"),
        dataclasses.replace(SMALL, eval_episodes=0),
        seed=0,
        episodes=3,
    )
    assert len(result.episodes) == 3 and result.evals == []
    assert result.env_steps == sum(e.length for e in result.episodes)
    assert result.notes["gradient_steps"] == 0 and result.notes["last_critic_loss"] is None
    with pytest.raises(ValueError, match="budget"):
        ddpg.train(gym.make("InvertedPendulum-v5"), SMALL, seed=0)


_LEARNING_RUN = """
import dataclasses, json
import gymnasium as gym
import numpy as np
from mjinspect.agents import ddpg
cfg = dataclasses.replace(
    ddpg.PRESETS["default"], hidden=(128, 128), batch_size=64, learning_starts=1000, tau=0.02,
    eval_interval=1000, eval_episodes=3,
)
result = ddpg.train(gym.make("InvertedPendulum-v5"), cfg, seed=0, steps=10_000)
print(json.dumps([float(np.mean(e.returns)) for e in result.evals]))
"""


def test_learns_inverted_pendulum_quickly():
    # A cheap learning check that can fail: an untrained actor balances the pole for ~5-20 steps
    # (the zero action: 23 on average), a learned one for the full 1000. Smaller nets than the
    # default preset and a faster target update (τ = 0.02) to learn within 10k steps; with these
    # settings seeds 0-3 all reached 1000 by 10k steps. The real check (default preset, 30k steps,
    # 3 seeds) is `benchmarks/bench_ddpg.py learn`.
    # It runs in a subprocess with one BLAS thread: OpenBLAS threads these 64x128x128 matmuls, and
    # on a busy 2-core machine that made the run ~7x slower (56 s instead of 8 s); the thread
    # count can only be set before numpy is loaded.
    env = {
        **os.environ,
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    out = subprocess.run(
        [sys.executable, "-c", _LEARNING_RUN],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )
    means = json.loads(out.stdout.strip().splitlines()[-1])
    assert len(means) == 10
    assert means[0] < 100
    assert max(means) >= 500
