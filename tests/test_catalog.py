"""Tests of mjinspect.catalog: the rows of `mjinspect list` and their cache.

Rows are read through the CLI (`--format json`); ids of a fake ecosystem package
(`registry_fakes`) cover every kind of row in-process. Other packages' real ids run `mjinspect
list` in a child process (importing Gymnasium-Robotics, shimmy or Meta-World registers hundreds
of ids that the other tests do not expect), each skipped where its package is not installed.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import gymnasium as gym
import mujoco
import pytest
from typer.testing import CliRunner

from mjinspect import catalog
from mjinspect.catalog import env_catalog
from mjinspect.cli import app
from mjinspect.introspect import families

runner = CliRunner()


@pytest.fixture(autouse=True)
def own_cache(monkeypatch, tmp_path):
    """Rows built here, not read from (or written into) the user's cache."""
    monkeypatch.setenv("MJINSPECT_CACHE_DIR", str(tmp_path / "own-cache"))


def list_rows(*args: str) -> list[dict]:
    result = runner.invoke(app, ["list", "--format", "json", "--no-auto-import", *args])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


# --------------------------------------------------------------------------- rows


def test_every_kind_of_row_of_an_ecosystem_package(fakes):
    rows = list_rows("--import", "fakerobots", "Fake*")
    by_id: dict[str, list[dict]] = {}
    for r in rows:
        by_id.setdefault(r["id"], []).append(r)
    tasks = by_id.pop("FakeTasks-v0")  # one row per task, named by the package's own mapping
    assert [t["kwargs"] for t in tasks] == [{"task_name": "balance"}, {"task_name": "swing"}]
    assert [t["flags"] for t in tasks] == [
        "--import fakerobots --kw task_name=balance",
        "--import fakerobots --kw task_name=swing",
    ]
    assert all(t["buildable"] and (t["obs_dim"], t["action_dim"]) == (4, 1) for t in tasks)
    (pendulum,) = by_id.pop("FakePendulum-v0")
    assert pendulum["buildable"] and pendulum["max_episode_steps"] == 9
    assert pendulum["dt"] == pytest.approx(0.04) and pendulum["family"] == "Fake robots"
    assert (pendulum["nbody"], pendulum["njnt"], pendulum["nu"]) == (3, 2, 1)
    reasons = {i: r[0]["reason"] for i, r in by_id.items()}
    assert reasons == {
        "FakeBroken-v0": "'FakeBroken-v0' failed to build with its defaults: AssertionError",
        "FakePyArm-v0": "'FakePyArm-v0' needs mujoco-py, which no longer builds; use a v4 or v5 "
        "id (see `mjinspect list`).",
        "FakeVector-v0": "'FakeVector-v0' is registered as a vector env only "
        "(`gymnasium.make_vec`); mjinspect describes single envs",
    }  # FakeCartPole-v0 builds and holds no MuJoCo physics: not a row


def test_ids_that_are_not_mujoco_are_not_rows():
    rows = list_rows("*")
    ids = {r["id"] for r in rows}
    assert not ids & {"CartPole-v1", "Pendulum-v1", "LunarLander-v3", "CartPoleJax-v1"}
    assert {"Ant-v5", "Ant-v2", "Pusher-v4"} <= ids
    assert all(r["family"] == "Gymnasium MuJoCo v4/v5" for r in rows if r["id"].endswith("-v5"))


def test_the_terminal_and_markdown_tables_show_tasks_and_what_describe_needs(fakes):
    args = ["list", "--no-auto-import", "--import", "fakerobots", "FakeTasks-v0"]
    md = runner.invoke(app, [*args, "--format", "markdown"]).stdout
    assert "| FakeTasks-v0 task\\_name=swing | 4 | 1 |" in md
    assert "`--import fakerobots --kw task_name=swing`" in md
    rich = runner.invoke(app, args).stdout
    assert "FakeTasks-v0 task_name=balance" in rich and "--import fakerobots --kw" in rich


# --------------------------------------------------------------------------- the cache


@pytest.fixture
def counted_builds(monkeypatch, tmp_path):
    """The ids `build_row` builds, in a cache directory of the test's own."""
    monkeypatch.setenv("MJINSPECT_CACHE_DIR", str(tmp_path))
    built: list[str] = []
    real = catalog.build_row

    def build_row(entry):
        built.append(entry.id)
        return real(entry)

    monkeypatch.setattr(catalog, "build_row", build_row)
    return built


def test_rows_are_built_once_per_versions_and_read_back(counted_builds, tmp_path, monkeypatch):
    first = env_catalog("Hopper-v[45]", auto_import=False)
    assert counted_builds == ["Hopper-v4", "Hopper-v5"]
    assert env_catalog("Hopper-v[45]", auto_import=False) == first
    assert counted_builds == ["Hopper-v4", "Hopper-v5"]  # read back, not built
    (cached,) = (tmp_path / "catalog").glob("gymnasium-*.json")
    # another MuJoCo (any version the key holds) builds them again and replaces the old file
    real_key = catalog.cache_key
    monkeypatch.setattr(
        catalog, "cache_key", lambda owner: {**real_key(owner), "versions": {"mujoco": "9.9.9"}}
    )
    assert env_catalog("Hopper-v[45]", auto_import=False) == first
    assert counted_builds == ["Hopper-v4", "Hopper-v5"] * 2
    (replaced,) = (tmp_path / "catalog").glob("gymnasium-*.json")
    assert replaced != cached


def test_without_the_cache_every_id_is_built_and_nothing_written(counted_builds, tmp_path):
    env_catalog("Hopper-v5", auto_import=False, use_cache=False)
    env_catalog("Hopper-v5", auto_import=False, use_cache=False)
    assert counted_builds == ["Hopper-v5", "Hopper-v5"]
    assert not (tmp_path / "catalog").exists()


def test_ids_of_code_outside_any_installed_distribution_are_built_every_time(fakes, counted_builds):
    fakes.import_fakerobots()
    env_catalog("FakePendulum-v0", auto_import=False)
    env_catalog("FakePendulum-v0", auto_import=False)
    assert counted_builds == ["FakePendulum-v0", "FakePendulum-v0"]


def test_the_cache_key_names_the_versions_a_row_depends_on():
    key = catalog.cache_key("gymnasium")
    assert key["owner"] == "gymnasium" and key["mjinspect"]
    assert key["versions"]["mujoco"] == mujoco.__version__
    assert key["versions"]["gymnasium"] == gym.__version__
    assert "pytest" not in key["versions"]  # a test extra changes no env


# --------------------------------------------------------------------------- other packages


def _installed(*modules: str) -> bool:
    return all(importlib.util.find_spec(m) is not None for m in modules)


def cli(*args: str, tmp_path) -> subprocess.CompletedProcess:
    """``mjinspect ARGS`` in a child process with a cache of its own."""
    env = {**os.environ, "MJINSPECT_CACHE_DIR": str(tmp_path)}
    return subprocess.run(
        [sys.executable, "-m", "mjinspect", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        check=False,
    )


def child_rows(pattern: str, tmp_path, *args: str) -> dict[str, list[dict]]:
    done = cli("list", pattern, "--format", "json", *args, tmp_path=tmp_path)
    assert done.returncode == 0, done.stderr
    out: dict[str, list[dict]] = {}
    for r in json.loads(done.stdout):
        out.setdefault(r["id"], []).append(r)
    return out


def family(name: str) -> families.Family:
    return next(f for f in families.families() if f.name == name)


@pytest.mark.skipif(not _installed("gymnasium_robotics"), reason="gymnasium-robotics not installed")
def test_list_imports_gymnasium_robotics_and_says_which_mujoco_fetch_needs(tmp_path):
    rows = child_rows("FetchReach-v*", tmp_path)  # imported because it is installed
    assert "needs mujoco-py" in rows["FetchReach-v1"][0]["reason"]
    (v4,) = rows["FetchReach-v4"]
    installed = mujoco.__version__
    if family("fetch").version_problem("FetchReach-v4", installed) is None:
        assert v4["buildable"] and v4["obs_keys"] == {
            "observation": 10,
            "achieved_goal": 3,
            "desired_goal": 3,
        }
        assert v4["flags"] == "--import gymnasium_robotics" and v4["action_dim"] == 4
    else:
        assert not v4["buildable"]
        assert f"and mujoco {installed} is installed; use a venv with mujoco==" in v4["reason"]
    # the same without importing it: no Fetch row at all
    assert not child_rows("FetchReach-v*", tmp_path, "--no-auto-import")


@pytest.mark.skipif(not _installed("gymnasium_robotics"), reason="gymnasium-robotics not installed")
def test_ids_gymnasium_robotics_registers_again_keep_their_mujoco_py_rows(tmp_path):
    rows = {
        env_id: found
        for env_id, found in child_rows(
            "*-v[23]", tmp_path, "--import", "gymnasium_robotics"
        ).items()
        if found[0]["entry_point"].startswith("gymnasium_robotics.envs.mujoco.")
    }
    assert {"Ant-v2", "Ant-v3", "Humanoid-v3", "Reacher-v2"} <= set(rows)
    for env_id, (row,) in rows.items():
        assert not row["buildable"]
        assert row["reason"].startswith(f"'{env_id}' needs mujoco-py, which no longer builds; use ")
    assert rows["Ant-v3"][0]["reason"].endswith("use Ant-v4 or Ant-v5.")


@pytest.mark.skipif(not _installed("gymnasium_robotics"), reason="gymnasium-robotics not installed")
def test_maze_rows_have_their_dict_keys(tmp_path):
    (row,) = child_rows("PointMaze_UMaze-v3", tmp_path)["PointMaze_UMaze-v3"]
    assert row["buildable"] and row["obs_dim"] == 8 and row["action_dim"] == 2
    assert row["obs_keys"] == {"observation": 4, "achieved_goal": 2, "desired_goal": 2}


@pytest.mark.skipif(
    not _installed("shimmy", "dm_control"), reason="shimmy[dm-control] not installed"
)
def test_dm_control_rows(tmp_path):
    (row,) = child_rows("dm_control/cheetah-run-v0", tmp_path)["dm_control/cheetah-run-v0"]
    assert row["buildable"] and (row["obs_dim"], row["action_dim"]) == (17, 6)
    assert row["obs_keys"] == {"position": 8, "velocity": 9}
    assert row["dt"] == pytest.approx(0.01) and row["flags"] == "--import shimmy"
    assert row["family"] == "dm_control through shimmy"


METAWORLD_TASKS = """
import json
import metaworld.env_dict
from mjinspect.catalog import build_row, entries
tasks = [e for e in entries() if e.id == "Meta-World/MT1"]
reach = next(e for e in tasks if e.kwargs == {"env_name": "reach-v3"})
row = build_row(reach)
print(json.dumps({"tasks": [e.kwargs["env_name"] for e in tasks],
                  "names": list(metaworld.env_dict.ALL_V3_ENVIRONMENTS),
                  "row": [row.buildable, row.obs_dim, row.action_dim, row.flags, row.reason]}))
"""


@pytest.mark.skipif(not _installed("metaworld"), reason="metaworld not installed")
def test_meta_world_mt1_is_one_row_per_task(tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", METAWORLD_TASKS], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.splitlines()[-1])
    assert out["tasks"] == out["names"] and len(out["tasks"]) == 50
    if family("metaworld").version_problem("Meta-World/MT1 env_name=reach-v3", mujoco.__version__):
        assert out["row"][0] is False and "is installed; use a venv with mujoco" in out["row"][4]
    else:
        assert out["row"] == [True, 39, 4, "--import metaworld --kw env_name=reach-v3", None]
    rows = child_rows("Meta-World/[Mg]*[0n]", tmp_path)  # MT10 and goal_hidden: no build
    assert "needs env_name, seed (no default)" in rows["Meta-World/goal_hidden"][0]["reason"]
    assert "vector env only" in rows["Meta-World/MT10"][0]["reason"]


@pytest.mark.skipif(not _installed("metaworld"), reason="metaworld not installed")
def test_meta_world_tasks_are_described_with_import_and_kw(tmp_path):
    args = ["Meta-World/MT1", "--import", "metaworld", "--kw", "env_name=reach-v3"]
    done = cli("describe", *args, "--format", "json", "--steps", "50", tmp_path=tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["target"]["kwargs"] == {"env_name": "reach-v3"}
    assert report["model"]["counts"]["nu"] == 2  # the gripper; the arm moves by mocap
    assert report["observation"]["size"] == 39 and report["observation"]["verification"]["ok"]
    assert len(report["action"]["rows"]) == 4
