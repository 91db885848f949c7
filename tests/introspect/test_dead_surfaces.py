"""One id of every installed family through every surface that says *dead* or *idle*.

``describe`` (the report and its Markdown, whose observation table is the task page's), ``mjinspect
obs --format json``, ``mjinspect.layout(env)`` and ``SelectObservation(env, drop={"dead": True})``
must agree, column by column; and no column that varies along a 5000-step seeded random rollout
with resets may be dead on any of them. Gymnasium's own envs, the Maze and Adroit envs and
dm_control run in the main venv (mujoco 4); Fetch, Hand and Meta-World in the mujoco 3.3 venv
(``.ci/run``), where they build. FrankaKitchen-v1 is left out: this test alone took 85 s on it.
The layout is derived once into the test session's cache directory and read back by ``obs`` and
the wrapper (the cache entry is checked against the live env before it is used).
"""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from conftest import use_package
from typer.testing import CliRunner

import mjinspect
from mjinspect.cli import app
from mjinspect.introspect.rollout import rollout_stats
from mjinspect.render.markdown import describe_markdown
from mjinspect.wrappers import SelectObservation

MAIN = int(mujoco.__version__.split(".")[0]) >= 4  # the main venv; else the mujoco 3.3 one

# (id, kwargs, the package that registers it, which venv runs it: True for the main one)
CASES = [
    ("Ant-v5", {}, None, True),
    ("Humanoid-v5", {}, None, True),
    ("PointMaze_UMaze-v3", {}, "gymnasium_robotics", True),
    ("AdroitHandDoor-v1", {}, "gymnasium_robotics", True),
    ("dm_control/cartpole-balance-v0", {}, "shimmy", True),
    ("FetchPush-v4", {}, "gymnasium_robotics", False),
    ("FetchPickAndPlace-v4", {}, "gymnasium_robotics", False),
    ("HandReach-v3", {}, "gymnasium_robotics", False),
    ("Meta-World/MT1", {"env_name": "reach-v3", "seed": 0}, "metaworld", False),
]


def _make(env_id: str, kwargs: dict) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs)


def _page_liveness(markdown: str) -> list[str]:
    """The last cell ("dead / idle") of every row of the Markdown observation table."""
    lines = markdown.splitlines()
    start = next(i for i, line in enumerate(lines) if line.endswith("| dead / idle |"))
    out = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        out.append(line.rstrip().removesuffix("|").rsplit("|", 1)[-1].strip())
    return out


@pytest.fixture(params=CASES, ids=[c[0] for c in CASES])
def case(request):
    env_id, kwargs, package, main = request.param
    if main != MAIN:
        pytest.skip(f"{env_id} is checked in the {'main' if main else 'mujoco 3.3'} venv")
    if package is not None:
        use_package(package)
    try:
        _make(env_id, kwargs).close()
    except Exception as exc:  # noqa: BLE001 - a family that does not build on this MuJoCo
        pytest.skip(f"{env_id} does not build here: {type(exc).__name__}: {exc}")
    return env_id, kwargs


def test_every_surface_says_the_same_dead_and_idle_and_nothing_dead_varies(case):
    env_id, kwargs = case
    report = mjinspect.describe(env_id, kwargs=kwargs, cache=False)
    o = report.observation
    dead = np.array([r.dead for r in o.rows])
    idle = np.array([r.idle for r in o.rows])
    assert o.dead == dead.sum() and o.idle == idle.sum() and not (dead & idle).any()
    assert all((r.dead_rule is not None) == r.dead for r in o.rows)
    assert o.idle_steps == report.stats.steps == 1000 and o.idle_resets >= 1

    # the Markdown table (the task page includes the same one) and its sentence
    page = describe_markdown(report)
    cells = _page_liveness(page)
    assert len(cells) == o.size
    assert [c.startswith("dead (") for c in cells] == dead.tolist()
    assert [c == "idle" for c in cells] == idle.tolist()
    assert f"{o.dead} dead" in page and f"{o.idle} idle (constant over 1000 random steps" in page

    # the API: dead from the proof, idle from its own rollout (the same seed and steps)
    lay = mjinspect.layout(_make(env_id, kwargs))
    assert lay.dead.tolist() == dead.tolist()
    assert lay.idle.tolist() == idle.tolist() and lay.idle_resets == o.idle_resets

    # mjinspect obs --format json (reading the layout the call above cached)
    kw = [arg for k, v in kwargs.items() for arg in ("--kw", f"{k}={v!r}")]
    result = CliRunner().invoke(app, ["obs", env_id, *kw, "--format", "json"])
    assert result.exit_code == 0, result.output
    records = json.loads(result.stdout)
    assert [r["dead"] for r in records] == dead.tolist()
    assert [r["dead_rule"] for r in records] == [r.dead_rule for r in o.rows]
    assert [r["idle"] for r in records] == idle.tolist()

    # the wrapper drops the dead columns and nothing else
    wrapped = SelectObservation(_make(env_id, kwargs), drop={"dead": True})
    assert wrapped.indices.tolist() == np.flatnonzero(~dead).tolist()

    # no dead column moves along a longer rollout, with resets and the time limit
    stats = rollout_stats(_make(env_id, kwargs), steps=5000, seed=1)
    varies = np.asarray(stats.min) != np.asarray(stats.max)
    assert not (varies & dead).any(), [lay.names[i] for i in np.flatnonzero(varies & dead)]
    assert len(stats.episode_lengths) >= 1  # the rollout did reset


def test_fetch_push_keeps_its_goal_when_the_dead_columns_are_dropped():
    if MAIN:
        pytest.skip("FetchPush-v4 is checked in the mujoco 3.3 venv")
    use_package("gymnasium_robotics")
    env = SelectObservation(_make("FetchPush-v4", {}), drop={"dead": True})
    names = mjinspect.layout(env, cache=False).names
    assert env.observation_space.shape == (31,)
    assert [n for n in names if n.startswith("desired_goal.")] == [
        "desired_goal.goal.0", "desired_goal.goal.1", "desired_goal.goal.2",
    ]  # fmt: skip
    lay = mjinspect.layout(_make("FetchPush-v4", {}), cache=False)
    assert lay.names[lay.select(idle=True)[0]] == "desired_goal.goal.2"  # the table's height
    assert lay.idle.sum() == 1 and lay.idle_resets == 20  # 50-step episodes: 1000 steps reset
