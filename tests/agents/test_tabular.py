"""Q-learning and SARSA: the TD core against exact solutions, learning on a tiny env, `train`, the
schedule and the config (runs trained together: test_lockstep.py)."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest
from tabular_chain import Chain, chain_cfg, chain_stats, timed

from mjinspect.agents import tabular
from mjinspect.agents.tabular.discretize import TableTooLarge
from mjinspect.agents.tabular.lockstep import Lockstep

# --------------------------------------------------------------------------- exact solutions


def q_star(P: np.ndarray, R: np.ndarray, gamma: float) -> np.ndarray:
    """Value iteration to machine precision: ``P`` (S x A x S), ``R`` (S x A)."""
    q = np.zeros_like(R)
    for _ in range(5000):
        new = R + gamma * P @ q.max(axis=1)
        if np.max(np.abs(new - q)) < 1e-13:
            break
        q = new
    return new


def q_of_policy(P: np.ndarray, R: np.ndarray, gamma: float, pi: np.ndarray) -> np.ndarray:
    """Exact Q of a stochastic policy ``pi`` (S x A), by one linear solve."""
    S, A = R.shape
    M = (P[:, :, :, None] * pi[None, None, :, :]).reshape(S * A, S * A)
    return np.linalg.solve(np.eye(S * A) - gamma * M, R.reshape(-1)).reshape(S, A)


def eps_greedy(q: np.ndarray, eps: float) -> np.ndarray:
    S, A = q.shape
    pi = np.full((S, A), eps / A)
    pi[np.arange(S), q.argmax(axis=1)] += 1.0 - eps
    return pi


def q_sarsa_limit(P: np.ndarray, R: np.ndarray, gamma: float, eps: float) -> np.ndarray:
    """The fixed point SARSA with a fixed ε converges to: Q = Q of ε-greedy(Q)."""
    q = np.zeros_like(R)
    for _ in range(100):
        new = q_of_policy(P, R, gamma, eps_greedy(q, eps))
        if np.array_equal(new.argmax(axis=1), q.argmax(axis=1)) and np.allclose(new, q):
            return new
        q = new
    raise AssertionError("ε-greedy policy iteration did not settle")


# A 3-state, 2-action continuing MDP with stochastic transitions. In state 2, action 1 pays
# more on average but risks a penalty when taken at random, so the ε-greedy values differ
# from the optimal ones.
P = np.array(
    [
        [[0.2, 0.8, 0.0], [1.0, 0.0, 0.0]],
        [[0.1, 0.0, 0.9], [0.7, 0.3, 0.0]],
        [[0.5, 0.0, 0.5], [0.0, 0.0, 1.0]],
    ]
)
R = np.array([[0.0, 0.2], [0.0, 0.1], [1.0, 1.4]])
GAMMA = 0.8


def drive_core(*, sarsa: bool, eps: float, steps: int, n_runs: int, seed: int) -> np.ndarray:
    """Run the vectorized TD core on the array MDP; returns the tables ``(n_runs x S x A)``."""
    S, A = R.shape
    rng = np.random.default_rng(seed)
    q = np.zeros((n_runs * S, A), dtype=np.float32)
    base = np.arange(n_runs) * S
    cum = P.cumsum(axis=2)
    s = np.zeros(n_runs, dtype=np.intp)
    ones = np.ones(n_runs)
    a = tabular.joint_select(q, base + s, rng.random(n_runs) < eps, rng.integers(A, size=n_runs))
    for t in range(steps):
        s_next = (rng.random(n_runs)[:, None] > cum[s, a]).sum(axis=1)
        alpha = min(0.5, 200.0 / (t + 400.0))  # Robbins-Monro: sum = inf, sum of squares < inf
        a = tabular.joint_td_step(
            q,
            base + s,
            a,
            R[s, a],
            GAMMA * ones,  # a continuing task: no step terminates
            base + s_next,
            rng.random(n_runs) < eps,
            rng.integers(A, size=n_runs),
            alpha * ones,
            sarsa=sarsa,
        )
        s = s_next
    return q.reshape(n_runs, S, A)


def test_qlearning_core_converges_to_q_star():
    target = q_star(P, R, GAMMA)
    learned = drive_core(sarsa=False, eps=0.3, steps=20_000, n_runs=32, seed=0).mean(axis=0)
    np.testing.assert_allclose(learned, target, atol=0.05)


def test_sarsa_core_converges_to_its_eps_greedy_value():
    eps = 0.3
    target = q_sarsa_limit(P, R, GAMMA, eps)
    optimal = q_star(P, R, GAMMA)
    assert np.max(np.abs(target - optimal)) > 0.5  # the test can tell the two apart
    learned = drive_core(sarsa=True, eps=eps, steps=20_000, n_runs=32, seed=1).mean(axis=0)
    np.testing.assert_allclose(learned, target, atol=0.05)
    assert np.max(np.abs(learned - optimal)) > 0.4


# --------------------------------------------------------------------------- a tiny env
# A lone run's table is read through a `Lockstep` group of one, which trains it as `tabular.train`
# does (the scalar loop for a joint table; `test_train_is_a_lockstep_group_of_one` checks it).


def test_trainer_sarsa_differs_from_qlearning_on_the_chain():
    kw = dict(epsilon_start=0.5, alpha=0.2)
    groups = {
        algo: Lockstep([timed(Chain(5))], [chain_cfg(algo=algo, **kw)], [0], stats=chain_stats(5))
        for algo in tabular.ALGOS
    }
    for g in groups.values():
        g.train(steps=3000)
    q_l, q_s = groups["qlearning"].table(0)[:4], groups["sarsa"].table(0)[:4]
    assert np.max(np.abs(q_l - q_s)) > 0.05  # SARSA prices in its own exploration
    assert np.all(q_s[:, 1] <= q_l[:, 1] + 1e-6)


def test_terminal_steps_do_not_bootstrap():
    """Q(n-2, right) is exactly the goal reward: its next state is never bootstrapped."""
    group = Lockstep([timed(Chain(3))], [chain_cfg(k_obs=3)], [0], stats=chain_stats(3))
    group.train(steps=2000)
    assert group.table(0)[1, 1] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize(
    "env_id, action_table", [("InvertedPendulum-v5", "joint"), ("Hopper-v5", "factored")]
)
def test_train_is_a_lockstep_group_of_one(env_id, action_table):
    """`train` of a joint table (the scalar loop) and of a factored one (the batch loop)."""
    cfg = dataclasses.replace(
        tabular.PRESETS["default"],
        stats_steps=300,
        eval_interval=400,
        eval_episodes=1,
        action_table=action_table,
    )
    logs = []
    alone = tabular.train(
        gym.make(env_id), cfg, seed=5, steps=900, on_episode=lambda i, log: logs.append((i, log))
    )
    (grouped,) = Lockstep([gym.make(env_id)], [cfg], [5]).train(steps=900)
    assert alone == grouped and alone.notes == grouped.notes
    assert alone.notes["action_table"] == action_table
    assert len(alone.evals) >= 2 and alone.evals[-1].env_steps == 900
    assert logs == list(enumerate(alone.episodes)) and len(logs) > 1
    with pytest.raises(ValueError, match="exactly one"):
        tabular.train(timed(Chain(5)), chain_cfg(), seed=0)


# --------------------------------------------------------------------------- schedule, config


def test_epsilon_schedule_is_the_tutorial_schedule_the_paper_meant():
    cfg = tabular.TabularConfig()
    eps = [tabular.epsilon(cfg, e) for e in range(500)]
    assert eps[:25] == [0.99] * 25
    assert eps[25] == pytest.approx(1 - math.log10(26 / 25))
    assert all(a >= b for a, b in zip(eps, eps[1:], strict=False))
    assert min(eps) == 0.1 and eps[197] > 0.1 and eps[199] == 0.1
    # the formula as printed goes negative after one update
    assert math.log10((math.exp(0.99) + 1) / 25) < 0
    const = dataclasses.replace(cfg, epsilon_schedule="constant", epsilon_start=0.3)
    assert {tabular.epsilon(const, e) for e in (0, 10, 400)} == {0.3}


@pytest.mark.parametrize(
    "field, value", [("alpha", 0.0), ("gamma", 1.5), ("k_obs", 1), ("epsilon_min", 2.0)]
)
def test_config_refuses_out_of_range_values(field, value):
    with pytest.raises(ValueError, match=field):
        tabular.TabularConfig(**{field: value})


def test_humanoid_runs_hashed_and_factored_and_refuses_exact_states():
    env = gym.make("Humanoid-v5")
    cfg = dataclasses.replace(tabular.PRESETS["default"], stats_steps=200)
    disc = tabular.discretization(env, cfg)
    assert env.observation_space.shape == (348,)
    assert (disc.layout.state_index, disc.layout.action_table) == ("hashed", "factored")
    assert disc.layout.n_cols == 17 * 2
    with pytest.raises(TableTooLarge, match="max_table_bytes"):
        tabular.discretization(env, dataclasses.replace(cfg, state_index="mixed_radix"))
    with pytest.raises(TableTooLarge, match="max_table_bytes"):
        tabular.discretization(env, dataclasses.replace(cfg, max_table_bytes=1 << 20))
