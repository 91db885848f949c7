"""The lockstep engine: a run trained in a group, alone, or on the batch path gives the same
tables and record; group refusals and budgets."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from tabular_chain import Chain, chain_cfg, chain_stats, timed

from mjinspect.agents import tabular
from mjinspect.agents.tabular import lockstep

# --------------------------------------------------------------------------- the chain


@pytest.mark.parametrize("n_runs", [1, 3])
def test_trainer_qlearning_reaches_q_star_on_the_chain(n_runs):
    """Scalar path (1 run) and batch path (3 runs) through the whole trainer and discretizer."""
    chain = Chain(5)
    cfgs = [chain_cfg(alpha=a) for a in (0.5, 0.3, 0.7)[:n_runs]]
    group = lockstep.Lockstep(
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


def test_runs_that_finish_early_leave_the_others_unchanged():
    """An episode budget ends runs at different env steps: the group drops each as it finishes
    (compacting its per-run state), and every run is still the run it would be alone."""
    cfgs = [chain_cfg(alpha=0.5), chain_cfg(alpha=0.3), chain_cfg(alpha=0.7)]
    seeds = [0, 1, 2]
    calls: list[tuple[int, int, object]] = []
    group = lockstep.Lockstep([timed(Chain(5)) for _ in cfgs], cfgs, seeds, stats=chain_stats(5))
    together = group.train(episodes=30, on_episode=lambda *call: calls.append(call))
    assert len({res.env_steps for res in together}) == 3  # they finished at different steps
    for i, res in enumerate(together):
        assert [(ep, log) for run, ep, log in calls if run == i] == list(enumerate(res.episodes))
        assert any(log.terminated for log in res.episodes)
        for batch in (None, True):  # alone: the scalar path, then the batch path
            alone = lockstep.Lockstep(
                [timed(Chain(5))], [cfgs[i]], [seeds[i]], stats=chain_stats(5)
            )
            assert alone.train(episodes=30, batch=batch) == [res]
            np.testing.assert_array_equal(alone.table(0), group.table(i))


def test_budget_is_exactly_one_of_steps_and_episodes():
    env = timed(Chain(5))
    with pytest.raises(ValueError, match="exactly one"):
        lockstep.train_lockstep([env], [chain_cfg()], [0], stats=chain_stats(5))
    res = lockstep.train_lockstep([env], [chain_cfg()], [0], episodes=7, stats=chain_stats(5))[0]
    assert len(res.episodes) == 7
    assert res.env_steps == sum(e.length for e in res.episodes)


def test_lockstep_refuses_runs_that_differ_outside_lockstep_fields():
    with pytest.raises(ValueError, match="differ only in"):
        lockstep.Lockstep(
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
    from mjinspect.introspect.rollout import rollout_stats

    return rollout_stats(gym.make("HalfCheetah-v5"), steps=1000, seed=0)


def test_lone_run_equals_the_same_run_in_a_lockstep_group(cheetah_stats):
    base = dataclasses.replace(
        tabular.PRESETS["default"], stats_steps=1000, eval_interval=600, eval_episodes=1
    )
    cfgs = [dataclasses.replace(base, alpha=a) for a in (0.1, 0.5, 0.1)]
    seeds = [0, 0, 1]
    group = lockstep.Lockstep(_make("HalfCheetah-v5", 3), cfgs, seeds, stats=cheetah_stats)
    together = group.train(steps=1500)
    for i in (0, 2):
        alone = lockstep.Lockstep(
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
    group = lockstep.Lockstep(_make("Hopper-v5", 2), [cfg, cfg], [3, 4])
    together = group.train(steps=800)
    alone = lockstep.Lockstep(_make("Hopper-v5", 1), [cfg], [4])
    (res,) = alone.train(steps=800)
    assert _strip(res) == _strip(together[1])
    np.testing.assert_array_equal(alone.table(0), group.table(1))
    forced = lockstep.Lockstep(_make("Hopper-v5", 1), [cfg], [4]).train(steps=800, batch=True)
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
        group = lockstep.Lockstep(_make("InvertedPendulum-v5", 1), [cfg], [0])
        runs[mode] = (group.train(steps=1500)[0], group.table(0))
    layout_keys = ("action_table", "n_cols", "table_bytes", "layout_reason")
    assert runs["joint"][0].notes["action_table"] == "joint"
    assert runs["factored"][0].notes["action_table"] == "factored"
    assert _strip(runs["joint"][0], *layout_keys) == _strip(runs["factored"][0], *layout_keys)
    np.testing.assert_array_equal(runs["joint"][1], runs["factored"][1][:, 0, :])
