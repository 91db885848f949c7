"""The reference benchmark judged from records: evaluation curves, targets, published numbers."""

from __future__ import annotations

import json

import pytest

from mjinspect import bench, reference
from mjinspect.agents.common import checkpoint_summary_path
from mjinspect.errors import UserError


def rec(seed, curve, *, env="HalfCheetah-v5", algo="ddpg", preset="default", steps=None,
        times=None, overrides=None, wall=1.0):  # fmt: skip
    """A minimal run record: ``curve`` maps env steps to that evaluation's episode returns."""
    return {
        "schema": bench.RECORD_SCHEMA,
        "key": f"k{seed}",
        "env_id": env,
        "env_kwargs": {},
        "algo": algo,
        "preset": preset,
        "overrides": overrides or {},
        "seed": seed,
        "budget": {"episodes": None, "steps": steps or max(curve)},
        "evaluations": [
            {"env_steps": s, "returns": list(rs), "lengths": [1] * len(rs)}
            for s, rs in sorted(curve.items())
        ],
        "env_steps": max(curve),
        "timing": {"wall_time_s": wall, "evaluation_wall_time_s": times},
    }


def external(seed, curve, times, *, library="stable-baselines3", beside=None):
    return {
        "beside": None if beside is None else {"key": beside},
        "schema": reference.EXTERNAL_SCHEMA,
        "library": library,
        "env_id": "HalfCheetah-v5",
        "algo": "ddpg",
        "preset": "default",
        "seed": seed,
        "evaluations": [
            {"env_steps": s, "returns": list(rs), "lengths": [1], "wall_time_s": t}
            for (s, rs), t in zip(sorted(curve.items()), times, strict=True)
        ],
    }


def test_curves_average_episodes_then_seeds():
    a = rec(0, {10: [1.0, 3.0], 20: [10.0, 10.0]}, times=[5.0, 9.0])
    b = rec(1, {10: [4.0, 4.0], 20: [2.0, 4.0], 30: [100.0]}, times=None, wall=50.0)
    assert reference.eval_means(a) == {10: 2.0, 20: 10.0}
    assert reference.eval_wall_times(a) == {10: 5.0, 20: 9.0}
    assert reference.eval_wall_times(b) == {}  # an old record without evaluation times
    assert reference.eval_wall_times(b, upper_bounds=True) == {30: 50.0}  # where it ended
    p = reference.at_steps([b, a], 10)
    assert p.returns == (2.0, 4.0) and p.seeds == (0, 1) and p.mean == 3.0
    assert p.std == pytest.approx(2**0.5) and p.wall_times == (5.0,) and p.wall_mean == 5.0
    assert p.bounded == 0
    last = reference.at_steps([a, b], 30)
    assert last.returns == (100.0,) and last.wall_times == (50.0,) and last.bounded == 1
    assert reference.at_steps([a], 15) is None
    # the best point of the across-seed mean, over points every run has: 20 → (10 + 3) / 2
    assert reference.max_average_eval([a, b]) == (6.5, 20)
    assert reference.first_reaching(a, 10.0) == 20 and reference.first_reaching(a, 11) is None


def test_matching_keeps_one_task_algorithm_and_preset_without_overrides():
    keep = rec(0, {10: [1.0]}, steps=10)
    other = [
        rec(0, {10: [1.0]}, env="Hopper-v5"),
        rec(0, {10: [1.0]}, algo="sarsa"),
        rec(0, {10: [1.0]}, preset="paper"),
        rec(0, {10: [1.0]}, overrides={"hidden": [32, 16]}),
    ]
    found = reference.matching([keep, *other], env_id="HalfCheetah-v5", algo="ddpg",
                               preset="default")  # fmt: skip
    assert found == [keep]
    assert reference.matching([keep], env_id="HalfCheetah-v5", algo="ddpg", preset="default",
                              steps=20) == []  # fmt: skip


def _target(**kw):
    base = dict(name="t", env="HalfCheetah-v5", algo="ddpg", preset="default", measure="eval_at",
                steps=None, at=20, at_least=None, seeds=1, against=None)  # fmt: skip
    return reference.Target(**{**base, **kw})


def test_reaches_is_met_only_when_every_seed_reaches_it():
    runs = [rec(0, {10: [500.0], 20: [1000.0]}), rec(1, {10: [1000.0], 20: [990.0]})]
    t = _target(measure="reaches", at=None, at_least=1000.0, seeds=2)
    j = reference.judge(t, runs)
    assert j.status == "met" and "2 of 2 seeds" in j.measured and "first at 0k, 0k" in j.measured
    runs[1] = rec(1, {10: [999.0]})
    assert reference.judge(t, runs).status == "missed"
    assert reference.judge(t, runs[:1]).status == "pending"  # 2 seeds needed
    assert reference.judge(t, []).status == "pending"


def test_eval_at_compares_the_mean_over_seeds_with_the_bar():
    runs = [rec(0, {20: [6000.0]}), rec(1, {20: [8100.0]})]
    j = reference.judge(_target(at_least=7000.0, seeds=2), runs)
    assert j.status == "met" and "7050 ± 1485 at 0k steps over 2 runs" in j.measured
    assert "over 1 run, reached" in reference.judge(_target(at_least=7000.0), runs[:1]).measured
    assert reference.judge(_target(at_least=7100.0, seeds=2), runs).status == "missed"
    assert reference.judge(_target(at_least=7000.0, seeds=3), runs).status == "pending"
    assert reference.judge(_target(at=30, at_least=1.0), runs).status == "pending"


def test_side_by_side_pairs_name_both_seeds_times_and_returns():
    ours = [rec(0, {20: [5000.0, 5100.0]}, times=[500.0]), rec(1, {20: [5200.0]}, times=[900.0])]
    theirs = [
        external(7, {20: [4000.0]}, [800.0], beside="k1"),
        external(8, {20: [4100.0]}, [700.0]),  # not beside any run of ours
        external(9, {20: [4200.0]}, [600.0], beside="k0"),
    ]
    pairs = reference.side_by_side_pairs(theirs, ours, 20)
    assert pairs == [
        reference.SidePair(1, 900.0, 5200.0, 7, 800.0, 4000.0),
        reference.SidePair(0, 500.0, 5050.0, 9, 600.0, 4200.0),
    ]
    assert reference.side_by_side_pairs(theirs, ours, 40) == []  # no such point recorded


def test_against_needs_a_higher_return_and_less_wall_time_side_by_side():
    ours = [rec(0, {20: [5000.0]}, times=[500.0]), rec(1, {20: [5200.0]}, times=[900.0])]
    t = _target(against="stable-baselines3")
    assert reference.judge(t, ours, []).status == "pending"
    # paired with our seed 0, which ran at the same time: faster there, and a higher mean return
    paired = [external(0, {20: [4000.0]}, [800.0], beside="k0")]
    j = reference.judge(t, ours, paired)
    assert j.status == "met" and "stable-baselines3: 4000" in j.measured
    assert "run side by side: ours 500 s vs 800 s" in j.measured
    # beside our seed 1, which took 900 s: slower side by side
    assert reference.judge(t, ours, [external(0, {20: [4000.0]}, [800.0], beside="k1")]).status \
        == "missed"  # fmt: skip
    assert reference.judge(t, ours, [external(0, {20: [5200.0]}, [800.0], beside="k0")]).status \
        == "missed"  # fmt: skip
    unpaired = reference.judge(t, ours, [external(0, {20: [4000.0]}, [800.0])])
    assert unpaired.status == "pending" and "not compared" in unpaired.measured
    # another library's runs do not count
    other = [external(0, {20: [1.0]}, [1.0], library="other", beside="k0")]
    assert reference.judge(t, ours, other).status == "pending"


def test_runs_recorded_before_evaluation_times_give_an_upper_bound():
    slow = reference.at_steps([rec(0, {20: [5000.0]}, wall=900.0)], 20)
    assert slow.wall_times == (900.0,) and slow.bounded == 1
    j = reference.judge(_target(at_least=1.0), [rec(0, {20: [5000.0]}, wall=900.0)])
    assert j.status == "met" and "upper bound" in j.measured


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('[[target]]\nname="a"\nenv="E"\nalgo="ddpg"\nmeasure="eval_at"\nat=1\nat_least=1\nx=1',
         "unknown key(s) x"),
        ('[[target]]\nname="a"\nenv="E"\nalgo="ddpg"', "needs measure"),
        ('[[target]]\nname="a"\nenv="E"\nalgo="ddpg"\nmeasure="best"\nat_least=1',
         "measure must be one of eval_at, reaches"),
        ('[[target]]\nname="a"\nenv="E"\nalgo="ddpg"\nmeasure="eval_at"\nat_least=1',
         "needs at = ENV_STEPS"),
        ('[[target]]\nname="a"\nenv="E"\nalgo="ddpg"\nmeasure="reaches"', "at_least or against"),
        ("[[target]\n", "cannot read sweep file"),
    ],
)  # fmt: skip
def test_bad_targets_are_one_clear_error(tmp_path, text, message):
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(UserError, match=message.replace("(", r"\(").replace(")", r"\)")):
        reference.load_targets(path)


def test_the_reference_file_targets_load():
    targets = reference.load_targets("benchmarks/reference.toml")
    assert {t.env for t in targets} >= {"InvertedPendulum-v5", "HalfCheetah-v5"}
    assert any(t.against == "stable-baselines3" for t in targets)


def test_published_numbers_carry_their_source():
    pub = reference.published()
    cheetah = {p.label: p.value for p in pub if p.family == "HalfCheetah"}
    assert cheetah == {"DDPG": 3305.60, "Our DDPG": 8577.29}
    for p in pub:
        assert p.source.url.startswith("https://") and p.source.citation
        assert p.source.metric == "max_average_eval" and p.algo == "ddpg"


def test_sweep_progress_counts_recorded_runs(tmp_path):
    sweeps = tmp_path / "s.toml"
    sweeps.write_text(
        '[[sweep]]\nname = "tiny"\nalgo = "qlearning"\nenv = "InvertedPendulum-v5"\n'
        "seeds = [0, 1, 2]\nepisodes = 2\nset = { stats_steps = 300, eval_episodes = 0 }\n"
    )
    results = tmp_path / "results"
    (before,) = reference.sweep_progress(sweeps, results)
    assert (before.name, before.planned, before.recorded) == ("tiny", 3, 0)
    plan = bench.plan_sweep(algo="qlearning", env_id="InvertedPendulum-v5", episodes=2, seeds=(1,),
                            sets=["stats_steps=300", "eval_episodes=0"], results_dir=results)  # fmt: skip
    bench.run_sweep(plan, command="test")
    (after,) = reference.sweep_progress(sweeps, results)
    assert (after.planned, after.recorded) == (3, 1)
    assert "qlearning" in after.what and "2 episodes" in after.what
    # core time: the record's wall time; the two runs left are estimated at it
    (record,) = bench.load_records(results)
    wall = record["timing"]["wall_time_s"]
    assert before.recorded_wall_s == 0 and before.left_unknown == 3
    assert before.left_text == "no recorded run to estimate from"
    assert after.recorded_wall_s == pytest.approx(wall)
    assert (after.left_same_task, after.left_other_tasks, after.left_unknown) == (2, 0, 0)
    assert after.left_wall_s == pytest.approx(2 * wall)
    assert after.left_text.startswith("≈ ") and "2 from the same task" in after.left_text


def test_sweep_progress_leaves_out_what_a_checkpoint_already_trained(tmp_path):
    sweeps = tmp_path / "s.toml"
    sweeps.write_text(
        '[[sweep]]\nname = "tiny"\nalgo = "qlearning"\nenv = "InvertedPendulum-v5"\n'
        "seeds = [0, 1, 2]\nsteps = 400\nset = { stats_steps = 300, eval_episodes = 0 }\n"
    )
    results = tmp_path / "results"
    args = dict(algo="qlearning", env_id="InvertedPendulum-v5", steps=400,
                sets=["stats_steps=300", "eval_episodes=0"], results_dir=results)  # fmt: skip
    bench.run_sweep(bench.plan_sweep(**args, seeds=(0,)), command="test")
    (wall,) = [r["timing"]["wall_time_s"] for r in bench.load_records(results)]
    # seed 1 was stopped a quarter of the way through; seed 2 has not started
    (run,) = bench.plan_sweep(**args, seeds=(1,)).runs
    ckpt = bench.checkpoint_path(results, run)
    ckpt.parent.mkdir(parents=True, exist_ok=True)
    ckpt.write_bytes(b"state")
    checkpoint_summary_path(ckpt).write_text('{"env_steps": 100, "elapsed_s": 1.0}')
    (p,) = reference.sweep_progress(sweeps, results)
    assert (p.planned, p.recorded, p.left_same_task, p.left_resumed) == (3, 1, 2, 1)
    assert p.left_wall_s == pytest.approx(wall * 0.75 + wall)
    assert "1 less the steps already checkpointed" in p.left_text


def test_sweep_progress_shares_a_lockstep_groups_wall_time_and_estimates_other_tasks(tmp_path):
    sweeps = tmp_path / "s.toml"
    sweeps.write_text(
        '[[sweep]]\nname = "two"\nalgo = "qlearning"\nenv = ["InvertedPendulum-v5", "Reacher-v5"]\n'
        "seeds = [0, 1]\nepisodes = 2\nset = { stats_steps = 300, eval_episodes = 0 }\n"
    )
    results = tmp_path / "results"
    plan = bench.plan_sweep(algo="qlearning", env_id="InvertedPendulum-v5", episodes=2, seeds=(0, 1),
                            sets=["stats_steps=300", "eval_episodes=0"], results_dir=results)  # fmt: skip
    bench.run_sweep(plan, command="test", lockstep=2)
    records = bench.load_records(results)
    assert [r["timing"]["lockstep_runs"] for r in records] == [2, 2]
    group_wall = records[0]["timing"]["wall_time_s"]
    (p,) = reference.sweep_progress(sweeps, results)
    assert (p.planned, p.recorded) == (4, 2)
    assert p.recorded_wall_s == pytest.approx(group_wall)  # two halves of one process's time
    assert (p.left_same_task, p.left_other_tasks) == (0, 2)
    assert p.left_wall_s == pytest.approx(group_wall)  # each Reacher run: the mean share
    assert "2 from other tasks, roughly" in p.left_text


def test_external_records_are_found_and_ours_are_not_mixed_in(tmp_path):
    (tmp_path / "external").mkdir()
    (tmp_path / "external" / "a.json").write_text(json.dumps(external(0, {10: [1.0]}, [1.0])))
    (tmp_path / "ours.json").write_text(json.dumps(rec(0, {10: [1.0]})))
    assert [r["library"] for r in reference.load_external(tmp_path)] == ["stable-baselines3"]
    assert len(bench.load_records(tmp_path)) == 1
    assert reference.load_external(tmp_path / "missing") == []
