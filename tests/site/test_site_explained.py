"""What the benchmark pages explain from the records: equal results and why, runs below the
random policy, links that name their task, published rows with their own env version, and a
record reproduced by the installed agent (`mjinspect.site.explained`)."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

from benchtools import TWO_RUNS, make_record, sweep
from typer.testing import CliRunner

from mjinspect import bench
from mjinspect.bench.published import published
from mjinspect.bench.record import Reproduction, read_record, write_record
from mjinspect.cli import app
from mjinspect.render.markdown import render
from mjinspect.site.benchmarks import (
    PublishedTask,
    ReferenceFacts,
    VsRandom,
    load_benchmarks,
)
from mjinspect.site.explained import below_random
from mjinspect.site.tasks import Task

VISITS = {
    "distinct_states": 30,
    "distinct_rows": 29,
    "collision_rate": 0.0,
    "rows_used_fraction": 0.1,
}


def _ref(**kw):
    facts = dict(sweep_file=None, commands=(), vs_random={}, published={}, side={},
                 sweeps_of=lambda r: (), below_rows=lambda ids: ())  # fmt: skip
    return SimpleNamespace(**{**facts, **kw})


def _tabular(seed: int, algo: str, returns: list[float], evals: list[float]):
    rec = make_record(seed, {32: evals}, env="Humanoid-v5", algo=algo, returns=returns,
                      config={"q_init": 0.0, "algo": algo})  # fmt: skip
    episodes = dataclasses.replace(rec.episodes, lengths=(16,) * len(returns))
    return dataclasses.replace(
        rec, key=f"{algo}{seed}", episodes=episodes, env_steps=16 * len(returns),
        notes={"visits": VISITS},
    )  # fmt: skip


def _write(tmp_path, records):
    for rec in records:
        write_record(tmp_path / rec.env_id / rec.algo / f"{rec.key}.json", rec)
    return load_benchmarks(tmp_path, None)


def _page(bench_, ref=None, described=()):
    from mjinspect.site.benchmarks import family_tables

    tables = family_tables(bench_, list(described), {})
    return render("site/benchmarks.md.j2", bench=bench_, results="results",
                  described=list(described), ref=ref or _ref(), family_bench=tables)  # fmt: skip


def test_equal_results_of_qlearning_and_sarsa_are_explained_by_their_records(tmp_path):
    records = [
        _tabular(s, algo, [1.0 + s, 2.0], [10.0 + s])
        for algo in ("qlearning", "sarsa")
        for s in (0, 1)
    ]
    b = _write(tmp_path, records)
    (same,) = b.same["Humanoid-v5"]
    assert (same.cause, same.episodes, same.env_steps, same.distinct_rows) == (
        "training",
        4,
        64,
        29,
    )
    text = _page(b)
    assert (
        '!!! info "Equal results: qlearning default and sarsa default on Humanoid-v5"\n'
        "    They have the same final evaluation return, 10.5 ± 0.7071, because they are the "
        "same runs: for each of seeds 0, 1 every training episode has the same return and length "
        "under both (4 episodes, 64 env steps), so their greedy action was the same at every "
        "state either met — the two bootstrap on max over a of Q(s′, a) and on Q(s′, a′), which "
        "are equal wherever the next state's row still holds q_init = 0 everywhere, and the "
        "episodes are short (16 steps on average: seed 0's runs visited 29 distinct table rows "
        "in 32 env steps and 2 episodes), so nearly every step bootstraps on a row never "
        "updated.\n"
    ) in text


def test_equal_evaluations_of_different_training_say_so(tmp_path):
    records = [_tabular(0, "qlearning", [1.0], [5.0]), _tabular(0, "sarsa", [2.0], [5.0])]
    (same,) = _write(tmp_path, records).same["Humanoid-v5"]
    assert same.cause == "evaluation" and not same.bootstrap
    text = _page(_write(tmp_path, records))
    assert (
        "    They have the same final evaluation return, 5, because each seed's final evaluation "
        "episodes have the same returns under both although their training differs: the two "
        "learned policies act the same on every state those episodes reached.\n"
    ) in text
    unequal = [_tabular(0, "qlearning", [1.0], [5.0]), _tabular(0, "sarsa", [2.0], [6.0])]
    assert _write(tmp_path / "u", unequal).same == {}


def test_a_configuration_below_the_random_policy_is_flagged(tmp_path):
    b = _write(tmp_path, [make_record(s, {100: [60.0 + s]}, env="Humanoid-v5") for s in (0, 1)])
    (row,) = b.tasks["Humanoid-v5"].rows
    rand = SimpleNamespace(mean=112.0, std=20.0)
    low = VsRandom("Humanoid-v5", row, rand, 10, 250)
    high = VsRandom("Humanoid-v5", row, SimpleNamespace(mean=50.0, std=1.0), 10, 250)
    # equal is not below (a sparse task's 0 against a random policy's 0): it does not beat it
    equal = VsRandom("Humanoid-v5", row, SimpleNamespace(mean=60.5, std=0.0), 10, 250)
    assert below_random([low, high, equal]) == (low,)
    assert equal.beats is False and not equal.below
    text = _page(b, _ref(below_rows=lambda ids: (low,) if "Humanoid-v5" in ids else ()))
    assert (
        '!!! warning "Below a uniform random policy"\n'
        "    - ddpg default on Humanoid-v5: its final evaluation return, 60.5 ± 0.7071 over 2 "
        "seeds, is below a uniform random policy's 112 ± 20 (10 episodes in 250 steps of "
        "`mjinspect describe`): the policy it learned does worse than acting at random.\n"
    ) in text


def test_the_no_recorded_runs_list_names_each_meta_world_task(tmp_path):
    b = _write(tmp_path, [make_record(0, {100: [1.0]})])
    task = Task("Meta-World/MT1", "Meta-World_MT1_reach-v3", "Meta-World_MT1_reach-v3", "env",
                "metaworld", (("env_name", "reach-v3"),))  # fmt: skip
    assert task.label == "reach-v3 (Meta-World/MT1)"
    assert Task("Ant-v5", "Ant-v5", "Ant-v5", "env").label == "Ant-v5"
    text = _page(b, described=[SimpleNamespace(task=task)])
    assert (
        "Tasks on this site with no recorded runs yet: "
        "[reach-v3 (Meta-World/MT1)](tasks/Meta-World_MT1_reach-v3.md).\n"
    ) in text


def test_published_rows_name_the_task_their_source_ran():
    rows = [p for p in published() if p.family == "HalfCheetah"]
    assert {p.env_id for p in rows} == {"HalfCheetah-v1"}
    ref = ReferenceFacts(None, None, None, (), (), {}, {"HalfCheetah-v5": PublishedTask(
        "HalfCheetah-v5", tuple(rows), ())}, {})  # fmt: skip
    text = render("site/ref_published.md.j2", ref=ref, env_ids=["HalfCheetah-v5"])
    assert (
        "| HalfCheetah-v1 | td3-table1 | DDPG | - | 1000000 steps | v1 (MuJoCo 1.50, mujoco-py) "
        "| 10 | 3306 | - | - | - |\n"
    ) in text
    assert "| HalfCheetah-v5 | td3-table1 |" not in text


def _pair():
    old = make_record(0, {50: [1.0], 100: [2.0]}, returns=[-5.0, -4.0, -3.0])
    again = dataclasses.replace(
        make_record(0, {50: [1.0], 100: [7.5]}, returns=[-5.0, -2.0, -1.0]),
        key="again", agent_version=3, reproduces=Reproduction(key=old.key, agent_version=1),
        command="mjinspect bench --reproduce results/HalfCheetah-v5/ddpg/k0.json",
    )  # fmt: skip
    return old, again


def test_a_reproduction_is_compared_with_its_record_and_left_out_of_the_summaries(tmp_path):
    old, again = _pair()
    (g,) = bench.summarize([old, again])
    assert g.records == (old,)
    b = _write(tmp_path, [old, again])
    assert [e.record.key for e in b.listing] == ["k0"] and b.records == 1
    (p,) = b.reproduced
    assert (p.record, p.again, p.first_difference, p.identical) == (old, again, 2, False)
    assert [(e.env_steps, e.before, e.after) for e in p.evaluations] == [(50, 1, 1), (100, 2, 7.5)]
    text = _page(b)
    assert "## Reproduced with the installed agent\n" in text
    assert (
        "- HalfCheetah-v5 ddpg default, seed 0, 100 steps: "
        "[the record](assets/records/HalfCheetah-v5/ddpg/k0.json) (agent version 1, on a machine "
        "it does not name) and [its reproduction](assets/records/HalfCheetah-v5/ddpg/again.json) "
        "(version 3, -). Version 3 learns differently from the same seed: the training returns "
        "part at episode 2 of 3, and the final evaluation return (at 100 env steps) is 2 under "
        "version 1 and 7.5 under version 3 (+5.5). The two were trained on machines that may "
        "differ, whose BLAS kernels can round differently, so the difference is the agent "
        "version's and the machine's together.\n\n"
        "    | env steps | evaluation return, version 1 | version 3 | difference |\n"
    ) in text
    assert "    | 100 | 2 | 7.5 | 5.5 |\n" in text
    # the older-agent note says the installed agent does learn differently, and links here
    assert (
        ", and it does: of the 1 record reproduced below with version 3 (`mjinspect bench "
        "--reproduce RECORD`), 1 learned differently ([Reproduced with the installed agent]"
        "(#reproduced-with-the-installed-agent))."
    ) in text


def test_bench_reproduce_records_the_run_beside_its_record(tmp_path):
    (rec,) = sweep(tmp_path, **{**TWO_RUNS, "seeds": (0,)})
    path = tmp_path / rec.env_id / rec.algo / f"{rec.key}.json"
    run = CliRunner().invoke(app, ["bench", "--reproduce", str(path), "--results", str(tmp_path)])
    assert run.exit_code == 0, run.output
    made = sorted(p.name for p in path.parent.glob("*.json"))
    assert len(made) == 2 and f"{rec.key}.json" in made
    (other,) = [path.parent / n for n in made if n != f"{rec.key}.json"]
    again = read_record(other)
    assert again.reproduces == Reproduction(key=rec.key, agent_version=rec.agent)
    assert again.key == other.stem != rec.key
    # the same seed, agent and machine: the same run
    assert (again.episodes, again.evaluations) == (rec.episodes, rec.evaluations)
    (p,) = load_benchmarks(tmp_path, None).reproduced
    assert p.identical and p.first_difference is None
    refused = CliRunner().invoke(app, ["bench", "--reproduce", str(path), "--seeds", "1"])
    assert refused.exit_code == 2
