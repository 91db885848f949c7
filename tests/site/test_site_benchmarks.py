"""The benchmark pages' data: which committed records an older agent made, and the pages' note."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

from benchtools import make_record

from mjinspect.agents import ddpg, registry
from mjinspect.bench.record import write_record
from mjinspect.render.markdown import render
from mjinspect.site.benchmarks import family_tables, load_benchmarks, older_agents


def _records():
    old = make_record(0, {100: [1.0]})  # no agent_version: written before it was kept
    current = dataclasses.replace(make_record(1, {100: [2.0]}), agent_version=ddpg.AGENT_VERSION)
    tabular = make_record(2, {100: [3.0]}, algo="qlearning")
    return old, current, tabular


def test_records_of_an_older_agent_are_counted_per_algorithm():
    (o,) = older_agents(_records())  # qlearning's record is as current as its agent
    assert (o.algo, o.installed, o.older, o.of, o.count) == (
        "ddpg", ddpg.AGENT_VERSION, ((1, 1),), 2, 1
    )  # fmt: skip
    assert o.same_results == registry.get("ddpg").same_results(1)
    assert o.changes == tuple((h.version, h.change) for h in ddpg.AGENT_HISTORY)
    assert older_agents(_records()[1:]) == ()


def test_the_benchmark_and_records_pages_say_when_an_older_agent_made_records(tmp_path):
    for rec in _records():
        write_record(tmp_path / rec.env_id / rec.algo / f"{rec.key}.json", rec)
    bench = load_benchmarks(tmp_path, None)
    # no sweep file: the page's reference-benchmark sections are left out
    ref = SimpleNamespace(
        sweep_file=None, commands=(), vs_random=(), published={}, side={}, sweeps_of=lambda r: (),
        below_rows=lambda ids: (),
    )
    for page in ("benchmarks", "records"):
        tables = family_tables(bench, [], {})
        text = render(f"site/{page}.md.j2", bench=bench, results="results", described=[], ref=ref,
                      family_bench=tables)  # fmt: skip
        assert '!!! note "Records of an older ddpg agent"' in text
        assert (
            "1 of the 2 ddpg records were made by an older agent than the installed one "
            f"(version {ddpg.AGENT_VERSION}): 1 by version 1." in text
        )
        # version 3 rounds differently from version 1 (ddpg.AGENT_HISTORY)
        assert "The installed agent may learn differently from the same seeds" in text
        assert "so their returns stand" not in text
        first, *rest = ddpg.AGENT_HISTORY
        assert f"What changed since — version {first.version}: {first.change}." in text
        assert all(f"Version {h.version}: {h.change}." in text for h in rest)
    current = dataclasses.replace(bench, older=())
    page = render("site/records.md.j2", bench=current, results="results", ref=ref)
    assert "older agent" not in page


def test_a_task_page_shows_only_the_rows_of_its_own_task():
    """Meta-World's one id has a page per env_name: a row made with another env_name is left
    out (and with it the curves, which draw every row); a row with a kwarg the page leaves at
    its default stays."""
    from types import SimpleNamespace

    from mjinspect.site.benchmarks import BenchTask

    def row(**kw):
        return SimpleNamespace(group=SimpleNamespace(env_kwargs=kw), success=None)

    reach, push, plain = row(env_name="reach-v3"), row(env_name="push-v3"), row()
    task = BenchTask("Meta-World/MT1", (reach, push, plain), (("ddpg", "curve.png"),))
    on_reach = task.for_page({"env_name": "reach-v3", "seed": 0})
    assert on_reach.rows == (reach, plain) and on_reach.curves == ()
    assert task.for_page({"env_name": "basketball-v3"}).rows == (plain,)
    cheetah = BenchTask("HalfCheetah-v5", (plain, row(ctrl_cost_weight=0.2)), (("ddpg", "c.png"),))
    assert cheetah.for_page({}) is cheetah
    assert BenchTask("X", (push,), ()).for_page({"env_name": "reach-v3"}) is None


def test_the_benchmarks_page_has_a_table_per_family_each_row_linked_to_its_own_task():
    from types import SimpleNamespace

    from mjinspect.site.benchmarks import BenchTask

    def row(**kw):
        return SimpleNamespace(group=SimpleNamespace(env_kwargs=kw), success=None)

    def page(target, slug, family, **kw):
        return SimpleNamespace(task=SimpleNamespace(target=target, slug=slug, family=family,
                                                    kwargs=kw))  # fmt: skip

    reach, plain, cheetah = row(env_name="reach-v3"), row(), row()
    bench = SimpleNamespace(tasks={
        "Meta-World/MT1": BenchTask("Meta-World/MT1", (reach, plain), ()),
        "HalfCheetah-v5": BenchTask("HalfCheetah-v5", (cheetah,), ()),
        "Gone-v0": BenchTask("Gone-v0", (row(),), ()),
    })  # fmt: skip
    described = [
        page("Meta-World/MT1", "MW_abalone", "metaworld", env_name="abalone-v3", seed=0),
        page("Meta-World/MT1", "MW_reach", "metaworld", env_name="reach-v3", seed=0),
        page("HalfCheetah-v5", "HalfCheetah-v5", "gymnasium"),
    ]
    titles = {"gymnasium": "Gymnasium", "metaworld": "Meta-World"}
    tables = family_tables(bench, described, titles)
    assert [t.title for t in tables] == ["Gymnasium", "Meta-World", "Other"]
    assert [(slug, r) for slug, _, r in tables[1].rows] == [("MW_reach", reach),
                                                            ("MW_abalone", plain)]  # fmt: skip
    assert tables[2].rows[0][0] is None  # no page of Gone-v0 on the site
