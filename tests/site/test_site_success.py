"""The benchmark pages show the final evaluation success where a task is judged by it, and say
plainly when it stayed at 0; tasks judged by return alone get no success column."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

from benchtools import make_record

from mjinspect.bench.record import Evaluation, SuccessInfo, write_record
from mjinspect.render.markdown import render
from mjinspect.site.benchmarks import family_tables, load_benchmarks

REF = SimpleNamespace(
    sweep_file=None, commands=(), vs_random=(), published={}, side={}, sweeps_of=lambda r: (),
    below_rows=lambda ids: (),
)  # fmt: skip


def _judged(seed: int, successes: tuple[float, ...], env: str = "FetchReach-v4"):
    rec = make_record(seed, {100: [1.0] * len(successes)}, env=env)
    last = Evaluation(100, (-1.0,) * len(successes), (1,) * len(successes), successes)
    return dataclasses.replace(rec, success=SuccessInfo("is_success", "last"), evaluations=(last,))


def _bench(tmp_path, records):
    for rec in records:
        write_record(tmp_path / rec.env_id / rec.algo / f"{rec.key}.json", rec)
    return load_benchmarks(tmp_path, None)


def test_a_run_whose_success_stays_at_0_says_so_plainly(tmp_path):
    bench = _bench(tmp_path, [_judged(0, (0.0,) * 10), _judged(1, (0.0,) * 10)])
    (row,) = bench.tasks["FetchReach-v4"].rows
    assert row.success == "success 0 of 20 evaluation episodes: a baseline, not hidden"
    for page in ("benchmarks", "records"):
        text = render(f"site/{page}.md.j2", bench=bench, results="results", described=[], ref=REF,
                      family_bench=family_tables(bench, [], {}))  # fmt: skip
        assert "final evaluation success" in text
    text = render("site/benchmarks.md.j2", bench=bench, results="r", described=[], ref=REF,
                  family_bench=family_tables(bench, [], {}))  # fmt: skip
    assert "| success 0 of 20 evaluation episodes: a baseline, not hidden |" in text


def test_the_success_rate_is_the_mean_over_seeds_with_the_episodes_counted(tmp_path):
    bench = _bench(tmp_path, [_judged(0, (1.0, 1.0, 0.0, 1.0)), _judged(1, (1.0, 1.0, 1.0, 1.0))])
    (row,) = bench.tasks["FetchReach-v4"].rows
    assert row.success == "0.88 ± 0.18 (7 of 8 evaluation episodes)"
    records = render("site/records.md.j2", bench=bench, results="r", described=[], ref=REF)
    assert "| 0.75 |" in records and "| 1 |" in records  # each record's own rate


def test_tasks_judged_by_return_alone_get_no_success_column(tmp_path):
    bench = _bench(tmp_path, [make_record(0, {100: [1.0]})])
    assert not bench.tasks["HalfCheetah-v5"].judged
    for page in ("benchmarks", "records"):
        text = render(f"site/{page}.md.j2", bench=bench, results="results", described=[], ref=REF,
                      family_bench=family_tables(bench, [], {}))  # fmt: skip
        assert "success" not in text.lower()
    mixed = _bench(tmp_path, [_judged(3, (1.0,))])
    text = render("site/benchmarks.md.j2", bench=mixed, results="r", described=[], ref=REF,
                  family_bench=family_tables(mixed, [], {}))  # fmt: skip
    assert "*-*: the family is judged by return alone" in text
