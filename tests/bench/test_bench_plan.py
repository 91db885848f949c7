"""Sweep plans: typed overrides and grids, runs and keys, groups, refusals naming the setting."""

from __future__ import annotations

import pytest
from benchtools import sweep

from mjinspect import bench
from mjinspect.agents import registry
from mjinspect.bench import errors
from mjinspect.bench.plan import coerce_setting


def plan(tmp_path, **kw):
    return bench.plan_sweep(results_dir=tmp_path, **{"algo": "qlearning", "steps": 5, **kw})


def test_the_paper_experiment_is_one_call(tmp_path):
    for algo in ("qlearning", "sarsa"):
        p = bench.plan_sweep(
            algo=algo, preset="paper", grid={"alpha": [0.01, 0.05, 0.1, 0.5, 1]},
            results_dir=tmp_path,
        )  # fmt: skip
        assert [r.config.alpha for r in p.runs] == [0.01, 0.05, 0.1, 0.5, 1.0]
        assert all(isinstance(r.config.alpha, float) for r in p.runs)  # 1 is the float 1.0
        assert {r.env_id for r in p.runs} == {"HalfCheetah-v5"}
        assert {r.budget for r in p.runs} == {registry.Budget(episodes=500)}
        cfg = p.runs[0].config
        assert (cfg.algo, cfg.gamma, cfg.k_obs, cfg.k_act) == (algo, 0.99, 2, 2)
        assert (cfg.obs_bounds, cfg.obs_clip, cfg.stats_steps) == ("minmax", 25.0, 10_000)
        assert cfg.epsilon_start == 0.99
        # one lockstep group: the five α share a process
        assert len(p.groups) == 1 and p.groups[0].preflight.bytes_per_run == 32 << 20


def test_typed_overrides_and_grids_make_the_product_of_the_grids(tmp_path):
    p = plan(
        tmp_path, seeds=(0, 1), overrides={"max_table_bytes": 64 << 20, "q_init": -1},
        grid={"alpha": [0.1, 0.5, 0.1], "k_obs": (2, 3)}, check=False,
    )  # fmt: skip
    assert [(r.overrides["alpha"], r.overrides["k_obs"], r.seed) for r in p.runs] == [
        (a, k, s) for a in (0.1, 0.5) for k in (2, 3) for s in (0, 1)
    ]  # 0.1 twice is swept once
    assert p.runs[0].overrides == {"max_table_bytes": 64 << 20, "q_init": -1.0, "alpha": 0.1,
                                   "k_obs": 2}  # fmt: skip
    assert (
        p.runs[0].label == "default max_table_bytes=67108864 q_init=-1.0 alpha=0.1 k_obs=2 seed 0"
    )
    assert len({r.key for r in p.runs}) == 8
    ddpg = bench.plan_sweep(algo="ddpg", steps=5, overrides={"critic_hidden": None},
                            grid={"hidden": [[32, 16], (400, 300)]}, results_dir=tmp_path,
                            check=False)  # fmt: skip
    assert [r.config.hidden for r in ddpg.runs] == [(32, 16), (400, 300)]


def test_a_typed_value_is_coerced_not_parsed():
    assert coerce_setting(1, float) == 1.0 and isinstance(coerce_setting(1, float), float)
    assert coerce_setting(2.0, int) == 2 and isinstance(coerce_setting(2.0, int), int)
    assert coerce_setting([1, 2], tuple[int, ...]) == (1, 2)
    assert coerce_setting(None, tuple[int, ...] | None) is None
    for value, hint in (("0.1", float), (2.5, int), (True, int), (1, bool), ("x", bool)):
        with pytest.raises(ValueError):
            coerce_setting(value, hint)


def test_the_key_does_not_depend_on_how_a_value_was_written(tmp_path):
    one = plan(tmp_path, overrides={"alpha": 1}, check=False).runs[0]
    other = plan(tmp_path, overrides={"alpha": 1.0}, check=False).runs[0]
    assert one.key == other.key and one.setting == other.setting == "default alpha=1.0"


@pytest.mark.parametrize(
    ("kw", "error", "message"),
    [
        ({"algo": None}, errors.NoAlgorithm, "choose an algorithm: one of qlearning"),
        ({"algo": "nope"}, errors.BenchError, "unknown algorithm 'nope'"),
        ({"preset": "nope"}, errors.BenchError, "unknown preset 'nope' for qlearning"),
        ({"episodes": 3}, errors.TwoBudgets, "episodes or steps, not both"),
        ({"steps": 0}, errors.TooSmall, "steps must be at least 1, got 0"),
        ({"seeds": ()}, errors.NoSeeds, "give at least one seed"),
        ({"seeds": (-1,)}, errors.BenchError, "seeds must be non-negative"),
        ({"overrides": {"alfa": 0.1}}, errors.UnknownSetting, "valid names are alpha, gamma,"),
        ({"overrides": {"algo": "sarsa"}}, errors.UnknownSetting, "unknown setting 'algo'"),
        ({"overrides": {"alpha": "0.1"}}, errors.BadSettingValue, "for alpha: expected float"),
        ({"overrides": {"obs_bounds": "max"}}, errors.BadSettingValue, "one of minmax|std"),
        ({"overrides": {"alpha": 2.0}}, errors.BenchError, "alpha must be in (0, 1]"),
        ({"grid": {"alpha": []}}, errors.EmptyGrid, "the grid of alpha has no values"),
        ({"grid": {"alpha": 0.1}}, errors.BadSettingValue, "a list of values to sweep"),
        ({"overrides": {"alpha": 0.1}, "grid": {"alpha": [0.2]}}, errors.SettingTwice, "alpha"),
    ],
)
def test_refusals_name_the_setting_not_a_flag(tmp_path, kw, error, message):
    with pytest.raises(error) as caught:
        plan(tmp_path, **kw)
    assert message in str(caught.value)
    assert "--" not in str(caught.value)  # the CLI says it with its flags
    assert not list(tmp_path.rglob("*.json"))


def test_typed_errors_carry_their_fields(tmp_path):
    with pytest.raises(errors.TooSmall) as small:
        plan(tmp_path, steps=-3)
    assert (small.value.setting, small.value.value, small.value.minimum) == ("steps", -3, 1)
    with pytest.raises(errors.UnknownSetting) as unknown:
        plan(tmp_path, overrides={"alfa": 1.0})
    assert unknown.value.name == "alfa" and "alpha" in unknown.value.valid
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(errors.Unwritable) as unwritable:
        bench.plan_sweep(algo="qlearning", results_dir=blocker / "x")
    assert unwritable.value.path == blocker / "x" and unwritable.value.reason


def test_recorded_runs_are_done_and_the_rest_todo(tmp_path):
    kw = dict(algo="qlearning", env_id="Swimmer-v5", steps=300,
              overrides={"stats_steps": 200, "eval_episodes": 0})  # fmt: skip
    sweep(tmp_path, seeds=(0,), **kw)
    p = bench.plan_sweep(results_dir=tmp_path, seeds=(0, 1), **kw)
    assert [r.seed for r in p.done] == [0] and [r.seed for r in p.todo] == [1]
    assert p.done[0].path(tmp_path).exists()
