"""Evaluation curves of records: returns and wall times at env steps, the best point, pairs."""

from __future__ import annotations

import pytest
from benchtools import make_external, make_record

from mjinspect.bench import evals


def test_curves_average_episodes_then_seeds():
    a = make_record(0, {10: [1.0, 3.0], 20: [10.0, 10.0]}, times=[5.0, 9.0])
    b = make_record(1, {10: [4.0, 4.0], 20: [2.0, 4.0], 30: [100.0]}, times=None, wall=50.0)
    assert evals.eval_means(a) == {10: 2.0, 20: 10.0}
    assert evals.eval_wall_times(a) == {10: 5.0, 20: 9.0}
    assert evals.eval_wall_times(b) == {}  # an old record without evaluation times
    assert evals.eval_wall_times(b, upper_bounds=True) == {30: 50.0}  # where it ended
    p = evals.at_steps([b, a], 10)
    assert p.returns == (2.0, 4.0) and p.seeds == (0, 1) and p.mean == 3.0
    assert p.std == pytest.approx(2**0.5) and p.wall_times == (5.0,) and p.wall_mean == 5.0
    assert p.bounded == 0
    last = evals.at_steps([a, b], 30)
    assert last.returns == (100.0,) and last.wall_times == (50.0,) and last.bounded == 1
    assert evals.at_steps([a], 15) is None
    # the best point of the across-seed mean, over points every run has: 20 → (10 + 3) / 2
    assert evals.max_average_eval([a, b]) == evals.BestPoint(6.5, 20)
    assert evals.first_reaching(a, 10.0) == 20 and evals.first_reaching(a, 11) is None


def test_matching_keeps_one_task_algorithm_and_preset_without_overrides():
    keep = make_record(0, {10: [1.0]}, steps=10)
    other = [
        make_record(0, {10: [1.0]}, env="Hopper-v5"),
        make_record(0, {10: [1.0]}, algo="sarsa"),
        make_record(0, {10: [1.0]}, preset="paper"),
        make_record(0, {10: [1.0]}, overrides={"hidden": [32, 16]}),
    ]
    found = evals.matching([keep, *other], env_id="HalfCheetah-v5", algo="ddpg",
                           preset="default")  # fmt: skip
    assert found == [keep]
    assert evals.matching([keep], env_id="HalfCheetah-v5", algo="ddpg", preset="default",
                          steps=20) == []  # fmt: skip


def test_side_by_side_pairs_name_both_seeds_times_and_returns():
    ours = [
        make_record(0, {20: [5000.0, 5100.0]}, times=[500.0]),
        make_record(1, {20: [5200.0]}, times=[900.0]),
    ]
    theirs = [
        make_external(7, {20: [4000.0]}, [800.0], beside="k1"),
        make_external(8, {20: [4100.0]}, [700.0]),  # not beside any run of ours
        make_external(9, {20: [4200.0]}, [600.0], beside="k0"),
    ]
    pairs = evals.side_by_side_pairs(theirs, ours, 20)
    assert pairs == [
        evals.SidePair(1, 900.0, 5200.0, 7, 800.0, 4000.0),
        evals.SidePair(0, 500.0, 5050.0, 9, 600.0, 4200.0),
    ]
    assert not pairs[0].ours_faster and pairs[1].ours_faster
    assert pairs[1].faster_by_percent == pytest.approx(20.0)
    assert evals.side_by_side_pairs(theirs, ours, 40) == []  # no such point recorded
