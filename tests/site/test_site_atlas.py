"""The atlas: which tasks get pages, reports stored as describe JSON and read back, family index
pages, and a family rendered from its committed reports on an install where it does not build."""

from __future__ import annotations

import json
import shutil

import pytest
from typer.testing import CliRunner

from mjinspect import site
from mjinspect.cli.site import app
from mjinspect.errors import UserError
from mjinspect.introspect.report import CatalogRow, EnvReport, from_jsonable, to_jsonable
from mjinspect.render.markdown import describe_markdown
from mjinspect.site.atlas import Relation, action_kinds, observation_sizes, plan_family
from mjinspect.site.store import (
    StoredFamily,
    TaskMeta,
    read_family,
    read_report,
    write_family,
    write_task,
)
from tests.conftest import use_package

ENV = "InvertedPendulum-v5"


@pytest.fixture(scope="module")
def pendulum() -> EnvReport:
    from conftest import describe

    return describe(ENV, steps=300)


@pytest.fixture(scope="module")
def maze() -> EnvReport:
    from conftest import describe

    use_package("gymnasium_robotics")
    return describe("PointMaze_UMaze-v3", steps=300)


# --------------------------------------------------------------------------- JSON round trip


@pytest.mark.parametrize("which", ["pendulum", "maze"])
def test_a_report_read_back_from_its_json_is_the_same_report(which, request):
    report = request.getfixturevalue(which)
    data = json.loads(json.dumps(to_jsonable(report)))
    back = from_jsonable(EnvReport, data)
    assert to_jsonable(back) == data
    # what the pages show of it is the same, tuples read back as lists included
    assert describe_markdown(back) == describe_markdown(report)


def test_reading_json_of_the_wrong_shape_fails_naming_the_field(pendulum):
    data = to_jsonable(pendulum)
    data["model"]["counts"]["nbody"] = "two"
    with pytest.raises(TypeError, match=r"ModelCounts.nbody: expected int"):
        from_jsonable(EnvReport, data)
    data = to_jsonable(pendulum)
    data["model"]["surprise"] = 1
    with pytest.raises(TypeError, match="unknown fields"):
        from_jsonable(EnvReport, data)
    data = to_jsonable(pendulum)
    del data["model"]
    with pytest.raises(TypeError, match="missing field 'model'"):
        from_jsonable(EnvReport, data)


def test_nan_and_infinities_survive_the_round_trip(pendulum):
    import dataclasses
    import math

    stats = dataclasses.replace(pendulum.stats, steps_per_second=math.inf)
    joint = dataclasses.replace(pendulum.model.joints[0], range=(-math.inf, math.nan))
    model = dataclasses.replace(pendulum.model, joints=(joint, *pendulum.model.joints[1:]))
    report = dataclasses.replace(pendulum, stats=stats, model=model)
    data = json.loads(json.dumps(to_jsonable(report)))
    assert data["stats"]["steps_per_second"] == "inf"
    assert data["model"]["joints"][0]["range"] == ["-inf", None]
    back = from_jsonable(EnvReport, data)
    assert back.stats.steps_per_second == math.inf
    low, high = back.model.joints[0].range
    assert low == -math.inf and math.isnan(high)


# --------------------------------------------------------------------------- the plan


def _row(env_id, *, buildable=True, kwargs=None, episode=100, reason=None):
    return CatalogRow(
        id=env_id,
        buildable=buildable,
        reason=reason,
        obs_dim=4,
        action_dim=1,
        nbody=2,
        njnt=1,
        nu=1,
        dt=0.02,
        max_episode_steps=episode,
        entry_point="pkg.envs:Env",
        kwargs=kwargs or {},
    )


REGISTERED = {
    "Reach-v2": {"reward_type": "sparse"},
    "ReachDense-v2": {"reward_type": "dense"},
    "Reach-v3": {"reward_type": "sparse"},
    "ReachDense-v3": {"reward_type": "dense"},
    "ReachAlias-v3": {"reward_type": "sparse"},
    "Push-v3": {"reward_type": "sparse", "block": True},
    "Old-v0": {},
    "MT1": {},
}


def test_reward_variants_and_older_versions_fold_into_one_page():
    rows = [
        _row("Reach-v2"),
        _row("ReachDense-v2"),
        _row("Reach-v3"),
        _row("ReachDense-v3"),
        _row("ReachAlias-v3"),
        _row("Push-v3"),
        _row("Old-v0", buildable=False, reason="needs mujoco-py"),
        _row("MT1", kwargs={"env_name": "reach-v3"}),
        _row("MT1", kwargs={"env_name": "push-v3"}),
    ]
    atlas = plan_family(
        "demo", "Demo", "pkg", rows, spec_kwargs=lambda i: REGISTERED[i], prefixes=("pkg/",)
    )
    pages = {t.slug: t for t in atlas.tasks}
    assert list(pages) == ["Reach-v3", "Push-v3", "Old-v0", "MT1_reach-v3", "MT1_push-v3"]
    reach = pages["Reach-v3"]
    assert reach.variants == ("ReachDense-v3", "ReachAlias-v3")
    assert reach.older == ("Reach-v2",) and reach.companion == "Reach-v2"
    assert pages["MT1_reach-v3"].title == "reach-v3" and pages["MT1_reach-v3"].kwargs == {
        "env_name": "reach-v3"
    }
    listed = {(a.row.id, a.row.kwargs.get("env_name")): a for a in atlas.rows}
    dense = listed[("ReachDense-v3", None)]
    assert dense.relation is Relation.VARIANT and dense.page == "Reach-v3"
    assert dense.note == "reward_type='dense' of Reach-v3"
    assert listed[("ReachAlias-v3", None)].note == "the same entry point and kwargs as Reach-v3"
    # the v2 reward variant belongs to the v2 task, whose page is the v3 one
    assert listed[("ReachDense-v2", None)].page == "Reach-v3"
    assert listed[("Reach-v2", None)].relation is Relation.OLDER
    old = listed[("Old-v0", None)]
    assert old.relation is Relation.NOT_BUILT and old.page is None
    assert old.note == "needs mujoco-py"


def test_index_cells_come_from_the_report(pendulum, maze):
    assert observation_sizes(pendulum) == "4"
    assert action_kinds(pendulum) == "ctrl"
    # a Dict observation: each key's size
    sizes = observation_sizes(maze)
    assert sizes == "achieved_goal 2 · desired_goal 2 · observation 4"  # the space's key order
    assert sum(int(part.rsplit(" ", 1)[1]) for part in sizes.split(" · ")) == maze.observation.size


# --------------------------------------------------------------------------- stored families


def _store_family(out, report, *, family="fetch", slug="FetchFake-v4"):
    """A committed family the running install cannot describe (Fetch needs mujoco ≤ 3.11; when
    it does build here the tests below pass only=() so nothing is described anyway)."""
    rows = (_row(slug),)
    atlas = plan_family(family, "Fake Fetch", "gymnasium-robotics", rows, spec_kwargs=lambda i: {})
    meta = TaskMeta(target=slug, kwargs={}, steps=300, seed=0, key="k")
    write_task(out, family, slug, meta, report)
    write_family(out, StoredFamily(atlas, {"mujoco": "3.3.0", "gymnasium-robotics": "1.4.2"}))


def test_a_family_renders_from_its_committed_reports(pendulum, tmp_path):
    out = tmp_path / "site"
    _store_family(out, pendulum)
    built = site.build_site(out=out, results=tmp_path / "none", pictures=False, only=())
    assert built.tasks == ("FetchFake-v4",)
    index = (out / "docs" / "families" / "fetch" / "index.md").read_text()
    assert (
        "# Fake Fetch" in index and "mujoco 3.3.0" in index and "gymnasium-robotics 1.4.2" in index
    )
    assert "[FetchFake-v4](../../tasks/FetchFake-v4.md)" in index and "| verified |" in index
    page = (out / "docs" / "tasks" / "FetchFake-v4.md").read_text()
    assert "## Observation layout" in page
    assert "Family: [Fake Fetch](../families/fetch/index.md)" in page
    home = (out / "docs" / "index.md").read_text()
    assert "[Fake Fetch](families/fetch/index.md)" in home
    assert "not on this site" in home  # the families with no reports here say why
    nav = (out / "mkdocs.yml").read_text()
    assert "families/fetch/index.md" in nav and "tasks/FetchFake-v4.md" in nav

    # the check renders from the same reports and describes nothing
    assert site.check_site(out=out, results=tmp_path / "none", pictures=False).ok
    # a changed report makes its page stale
    path = out / "reports" / "fetch" / "FetchFake-v4.json"
    data = json.loads(path.read_text())
    data["model"]["joints"][0]["label"] = "renamed_hinge"
    path.write_text(json.dumps(data))
    result = site.check_site(out=out, results=tmp_path / "none", pictures=False)
    assert "docs/tasks/FetchFake-v4.md" in result.stale


def test_a_committed_report_that_is_not_a_describe_report_is_one_line(pendulum, tmp_path):
    out = tmp_path / "site"
    _store_family(out, pendulum)
    path = out / "reports" / "fetch" / "FetchFake-v4.json"
    data = json.loads(path.read_text())
    data["observation"]["size"] = "four"
    path.write_text(json.dumps(data))
    with pytest.raises(UserError, match="is not a describe report") as err:
        read_report(out, "fetch", "FetchFake-v4")
    assert "\n" not in str(err.value)
    path.write_text("{not json")
    with pytest.raises(UserError, match="cannot read"):
        read_report(out, "fetch", "FetchFake-v4")
    assert read_family(out, "fetch") is not None and read_family(out, "hand") is None


def test_cli_names_an_unknown_family(tmp_path):
    runner = CliRunner()
    result = runner.invoke(app, ["build", "--family", "fetchh", "--out", str(tmp_path / "s")])
    assert result.exit_code == 2
    assert result.stderr.startswith("error: unknown family 'fetchh'; choose from ")
    assert "Traceback" not in result.output


def test_the_stored_report_is_the_cache(tmp_path):
    out = tmp_path / "site"
    first = site.build_site([ENV], out=out, results=tmp_path, pictures=False, versions=False)
    assert first.described == 1
    stored = out / "reports" / "gymnasium" / f"{ENV}.json"
    assert stored.is_file() and json.loads(stored.read_text())["target"]["id"] == ENV
    again = site.build_site([ENV], out=out, results=tmp_path, pictures=False, versions=False)
    assert again.described == 0
    # a meta whose key is not this code's and these versions' is described again
    meta = out / "reports" / "gymnasium" / f"{ENV}.site.json"
    data = json.loads(meta.read_text())
    meta.write_text(json.dumps({**data, "key": "stale"}))
    assert (
        site.build_site([ENV], out=out, results=tmp_path, pictures=False, versions=False).described
        == 1
    )
    shutil.rmtree(out / "reports")
    assert (
        site.build_site([ENV], out=out, results=tmp_path, pictures=False, versions=False).described
        == 1
    )


def test_the_index_links_only_pages_that_exist(pendulum):
    from mjinspect.site.atlas import family_rows
    from mjinspect.site.described import Described
    from mjinspect.site.tasks import Task

    rows = (_row("Made-v1"), _row("Failed-v1"), _row("FailedDense-v1"))
    kwargs = {"Made-v1": {}, "Failed-v1": {"reward_type": "sparse", "task": "other"}}
    kwargs["FailedDense-v1"] = {"reward_type": "dense", "task": "other"}
    atlas = plan_family("demo", "Demo", "pkg", rows, spec_kwargs=kwargs.__getitem__)
    made = Described(Task("Made-v1", "Made-v1", "Made-v1", "env", "demo"), pendulum)
    failed = Described(Task("Failed-v1", "Failed-v1", "Failed-v1", "env", "demo"), None, error="x")
    page = family_rows(StoredFamily(atlas, {}), {"Made-v1": made, "Failed-v1": failed})
    assert page.pages == {"Made-v1"}
    dense = next(a for a in page.registered if a.row.id == "FailedDense-v1")
    assert dense.page == "Failed-v1" and dense.page not in page.pages  # listed, not linked
