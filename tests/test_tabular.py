"""Q-learning and SARSA: the TD core against exact solutions, the trainer, determinism."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.spaces import Box

from mjinspect.agents import tabular
from mjinspect.agents.discretize import TableTooLarge
from mjinspect.report import RolloutStats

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


class Chain(gym.Env):
    """States 0 … n-1 on a line, start at 0; action > 0.5 moves right, else left (not below 0).

    Every step pays -0.1 except the one reaching n-1, which pays +1 and terminates.
    """

    def __init__(self, n: int = 5) -> None:
        self.n = n
        self.observation_space = Box(0.0, n - 1.0, shape=(1,), dtype=np.float64)
        self.action_space = Box(-0.5, 1.5, shape=(1,), dtype=np.float64)  # k_act=2 → 0 and 1
        self.s = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.s = 0
        return np.array([0.0]), {}

    def step(self, action):
        self.s = self.s + 1 if float(action[0]) > 0.5 else max(self.s - 1, 0)
        done = self.s == self.n - 1
        reward = 1.0 if done else -0.1
        return np.array([float(self.s)]), reward, done, False, {"reward_step": reward}

    def exact(self, gamma: float) -> np.ndarray:
        """Q* of the non-terminal states (n-1 x 2) by value iteration."""
        q = np.zeros((self.n, 2))
        for _ in range(1000):
            v = q.max(axis=1)
            v[self.n - 1] = 0.0  # terminal
            new = np.zeros_like(q)
            for s in range(self.n - 1):
                for a, s2 in ((0, max(s - 1, 0)), (1, s + 1)):
                    r = 1.0 if s2 == self.n - 1 else -0.1
                    new[s, a] = r + gamma * v[s2]
            q = new
        return q[: self.n - 1]


def chain_stats(n: int) -> RolloutStats:
    return RolloutStats(
        steps=0,
        seed=0,
        mean=((n - 1) / 2,),
        std=(1.0,),
        min=(0.0,),
        max=(n - 1.0,),
        episode_lengths=(),
        episode_returns=(),
        steps_per_second=0.0,
    )


def chain_cfg(**kw) -> tabular.TabularConfig:
    base = dict(
        k_obs=5,
        obs_bounds="minmax",
        alpha=0.5,
        gamma=0.9,
        epsilon_schedule="constant",
        epsilon_start=1.0,
        epsilon_min=0.0,
        eval_interval=0,
        eval_episodes=1,
    )
    return tabular.TabularConfig(**{**base, **kw})


def timed(env: gym.Env, steps: int = 50) -> gym.Env:
    return gym.wrappers.TimeLimit(env, max_episode_steps=steps)


@pytest.mark.parametrize("n_runs", [1, 3])
def test_trainer_qlearning_reaches_q_star_on_the_chain(n_runs):
    """Scalar path (1 run) and batch path (3 runs) through the whole trainer and discretizer."""
    chain = Chain(5)
    cfgs = [chain_cfg(alpha=a) for a in (0.5, 0.3, 0.7)[:n_runs]]
    group = tabular.Lockstep(
        [timed(Chain(5)) for _ in cfgs], cfgs, list(range(n_runs)), stats=chain_stats(5)
    )
    assert group.discretization.layout.state_index == "mixed_radix"
    results = group.train(steps=4000)
    for i, res in enumerate(results):
        table = group.table(i)
        np.testing.assert_allclose(table[:4], chain.exact(0.9), atol=1e-5)
        assert res.env_steps == 4000
        # the greedy evaluation walks straight to the goal: 3 × -0.1 + 1
        assert res.evals[-1].lengths == [4]
        assert res.evals[-1].returns[0] == pytest.approx(0.7)
        assert res.notes["visits"]["distinct_states"] == 5
        assert res.notes["visits"]["collision_rate"] == 0.0


def test_trainer_sarsa_differs_from_qlearning_on_the_chain():
    kw = dict(epsilon_start=0.5, alpha=0.2)
    groups = {
        algo: tabular.Lockstep(
            [timed(Chain(5))], [chain_cfg(algo=algo, **kw)], [0], stats=chain_stats(5)
        )
        for algo in tabular.ALGOS
    }
    for g in groups.values():
        g.train(steps=3000)
    q_l, q_s = groups["qlearning"].table(0)[:4], groups["sarsa"].table(0)[:4]
    assert np.max(np.abs(q_l - q_s)) > 0.05  # SARSA prices in its own exploration
    assert np.all(q_s[:, 1] <= q_l[:, 1] + 1e-6)


def test_terminal_steps_do_not_bootstrap():
    """Q(n-2, right) is exactly the goal reward: its next state is never bootstrapped."""
    group = tabular.Lockstep([timed(Chain(3))], [chain_cfg(k_obs=3)], [0], stats=chain_stats(3))
    group.train(steps=2000)
    assert group.table(0)[1, 1] == pytest.approx(1.0, abs=1e-6)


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


def test_budget_is_exactly_one_of_steps_and_episodes():
    env = timed(Chain(5))
    with pytest.raises(ValueError, match="exactly one"):
        tabular.train_lockstep([env], [chain_cfg()], [0], stats=chain_stats(5))
    res = tabular.train_lockstep([env], [chain_cfg()], [0], episodes=7, stats=chain_stats(5))[0]
    assert len(res.episodes) == 7
    assert res.env_steps == sum(e.length for e in res.episodes)


def test_lockstep_refuses_runs_that_differ_outside_lockstep_fields():
    with pytest.raises(ValueError, match="differ only in"):
        tabular.Lockstep(
            [timed(Chain(5)), timed(Chain(5))],
            [chain_cfg(), chain_cfg(k_act=3)],
            [0, 1],
            stats=chain_stats(5),
        )


# --------------------------------------------------------------------------- MuJoCo runs


def _make(env_id: str, n: int) -> list[gym.Env]:
    return [gym.make(env_id) for _ in range(n)]


def _strip(res, *keys):
    notes = {k: v for k, v in res.notes.items() if k not in keys}
    return res.episodes, res.evals, res.env_steps, notes


@pytest.fixture(scope="module")
def cheetah_stats():
    from mjinspect.stats import rollout_stats

    return rollout_stats(gym.make("HalfCheetah-v5"), steps=1000, seed=0)


def test_lone_run_equals_the_same_run_in_a_lockstep_group(cheetah_stats):
    base = dataclasses.replace(
        tabular.PRESETS["default"], stats_steps=1000, eval_interval=600, eval_episodes=1
    )
    cfgs = [dataclasses.replace(base, alpha=a) for a in (0.1, 0.5, 0.1)]
    seeds = [0, 0, 1]
    group = tabular.Lockstep(_make("HalfCheetah-v5", 3), cfgs, seeds, stats=cheetah_stats)
    together = group.train(steps=1500)
    for i in (0, 2):
        alone = tabular.Lockstep(
            _make("HalfCheetah-v5", 1), [cfgs[i]], [seeds[i]], stats=cheetah_stats
        )
        (res,) = alone.train(steps=1500)  # scalar path
        assert _strip(res) == _strip(together[i])
        np.testing.assert_array_equal(alone.table(0), group.table(i))
    # α changes the values (early on, with every visited value negative and unvisited ones 0,
    # both pick the same untried actions, so the returns can agree)
    assert not np.array_equal(group.table(0), group.table(1))
    assert _strip(together[0]) != _strip(together[2])  # the seed matters
    # the reward terms of HalfCheetah-v5 sum to its reward
    for ep in together[0].episodes:
        assert sum(ep.reward_terms.values()) == pytest.approx(ep.ret)
    assert [p.env_steps for p in together[0].evals] == [1000, 1500]


@pytest.mark.parametrize(
    "state_index, action_table", [("hashed", "joint"), ("hashed", "factored"), ("auto", "factored")]
)
def test_other_layouts_give_the_same_run_alone_and_batched(state_index, action_table):
    cfg = dataclasses.replace(
        tabular.PRESETS["default"],
        stats_steps=300,
        state_index=state_index,
        action_table=action_table,
        hash_rows=512,
        eval_episodes=1,
    )
    group = tabular.Lockstep(_make("Hopper-v5", 2), [cfg, cfg], [3, 4])
    together = group.train(steps=800)
    alone = tabular.Lockstep(_make("Hopper-v5", 1), [cfg], [4])
    (res,) = alone.train(steps=800)
    assert _strip(res) == _strip(together[1])
    np.testing.assert_array_equal(alone.table(0), group.table(1))
    forced = tabular.Lockstep(_make("Hopper-v5", 1), [cfg], [4]).train(steps=800, batch=True)
    assert _strip(forced[0]) == _strip(res)
    visits = res.notes["visits"]
    assert res.notes["state_index"] == ("hashed" if state_index == "hashed" else "mixed_radix")
    assert visits["distinct_rows"] <= visits["distinct_states"]
    if state_index == "hashed":
        # 512 rows for hundreds of visited states: collisions must show
        assert visits["collision_rate"] > 0


def test_factored_equals_joint_with_one_action_dimension():
    """InvertedPendulum has one action dimension: the factored table is the joint one."""
    runs = {}
    for mode in ("joint", "factored"):
        cfg = dataclasses.replace(
            tabular.PRESETS["default"], stats_steps=500, action_table=mode, eval_episodes=1
        )
        group = tabular.Lockstep(_make("InvertedPendulum-v5", 1), [cfg], [0])
        runs[mode] = (group.train(steps=1500)[0], group.table(0))
    layout_keys = ("action_table", "n_cols", "table_bytes", "layout_reason")
    assert runs["joint"][0].notes["action_table"] == "joint"
    assert runs["factored"][0].notes["action_table"] == "factored"
    assert _strip(runs["joint"][0], *layout_keys) == _strip(runs["factored"][0], *layout_keys)
    np.testing.assert_array_equal(runs["joint"][1], runs["factored"][1][:, 0, :])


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
