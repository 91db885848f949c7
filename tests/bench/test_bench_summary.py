"""Summaries over seeds: final returns, mean ± sample std, the setting key and label."""

from __future__ import annotations

import pytest
from benchtools import make_record

from mjinspect import bench
from mjinspect.render import fmt


def test_summary_statistics():
    recs = [
        make_record(
            seed, {10: [1.0 + seed, 3.0 + seed]}, algo="qlearning", preset="p", returns=returns
        )  # fmt: skip
        for seed, returns in enumerate([[0.0] * 9 + [10.0], [0.0] * 9 + [20.0]])
    ]
    (g,) = bench.summarize(recs)
    assert g.final_train.mean == 15.0 and g.final_train.std == pytest.approx(7.0710678)
    assert g.final_eval.mean == 2.5
    assert g.seeds == (0, 1) and g.episodes == bench.Stat(10.0, 0.0)
    assert fmt.stat(g.final_train) == "15.0 ± 7.1"
    assert fmt.stat(bench.Stat(3.0, None)) == "3.0"
    assert fmt.stat(None) == "n/a"


def test_final_returns():
    rec = make_record(0, {5: [2.0, 4.0], 10: [6.0, 8.0]}, returns=list(range(20)))
    assert bench.final_train_return(rec) == 18.5  # the last 10%: two episodes
    assert bench.final_eval_return(rec) == 7.0  # the last evaluation
    empty = make_record(0, {}, returns=[])
    assert bench.final_train_return(empty) is None and bench.final_eval_return(empty) is None


def test_a_setting_is_everything_but_the_seed(tmp_path):
    plan = bench.plan_sweep(algo="qlearning", steps=5, seeds=(0, 1), overrides={"alpha": 0.5},
                            results_dir=tmp_path, check=False)  # fmt: skip
    a, b = plan.runs
    assert bench.setting_key(a) == bench.setting_key(b) and a.key != b.key
    assert a.setting == bench.setting_label("default", {"alpha": 0.5}) == "default alpha=0.5"
    # settings of several groups come out sorted by env, kwargs, algorithm and label
    recs = [make_record(0, {1: [1.0]}, preset=p, config={"p": p}) for p in ("z", "a")]
    assert [g.preset for g in bench.summarize(recs)] == ["a", "z"]


def test_curve_sets_are_plain_data_per_seed():
    recs = [make_record(s, {10: [1.0, 3.0], 20: [5.0]}, returns=[1.0, 2.0]) for s in (0, 1)]
    (g,) = bench.summarize(recs)
    curves = bench.curve_set(g)
    assert curves.label == "default (2 seeds)" and curves.runs == 2
    assert [tuple(s.values) for s in curves.evaluation] == [(2.0, 5.0), (2.0, 5.0)]
    assert [tuple(s.steps) for s in curves.train] == [(1, 2), (1, 2)]
