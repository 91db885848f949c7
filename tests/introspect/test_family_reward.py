"""Rewards of the Gymnasium ecosystem's MuJoCo families: goal-conditioned, info values, none.

One or two ids per family, each with what its reward must be found to be, by probing and over a
seeded rollout, and checked once more here against the env's own ``compute_reward``/``step``:
the Maze envs (4.0.1 venv), Adroit, dm_control's suite through shimmy, Fetch, the Shadow Hand,
Franka Kitchen and Meta-World (3.3.0 venv). A family whose package is not installed, or whose
env does not build on the installed MuJoCo (Fetch/Hand/Kitchen fail from mujoco 3.12, Meta-World
3.1.1 from 3.17, dm_control needs ≥ 4.0.1), skips with the reason.
"""

from __future__ import annotations

import importlib
import importlib.util
import io

import gymnasium as gym
import jsonschema
import mujoco
import numpy as np
import pytest
from rich.console import Console

from mjinspect.errors import UserError
from mjinspect.introspect.report import RewardReport, to_jsonable
from mjinspect.introspect.reward import reward_report
from mjinspect.introspect.targets import load
from mjinspect.render.markdown import render
from mjinspect.render.terminal import reward_renderables
from mjinspect.schema import shipped_schema
from tests.conftest import package_specs

STEPS = 150


def _spec(package: str, env_id: str) -> gym.envs.registration.EnvSpec | None:
    """The registry entry ``package`` adds for ``env_id``; the registry itself is left as it is
    (`conftest.package_specs`), so an id is registered only while the test that builds it runs."""
    specs = package_specs(package) or {}
    return specs.get(env_id) or gym.registry.get(env_id)


@pytest.fixture
def described():
    """``described(package, env_id, **kwargs)``: the reward report of a seeded rollout, checked
    to render in every format, and the loaded target (closed, and its id unregistered, after the
    test)."""
    opened, added = [], []

    def describe(package: str, env_id: str, **kwargs) -> tuple[RewardReport, object]:
        if importlib.util.find_spec(package) is None:
            pytest.skip(f"{package} is not installed")
        spec = _spec(package, env_id)
        assert spec is not None, f"{package} registers no {env_id}"
        if env_id not in gym.registry:
            gym.registry[env_id] = spec
            added.append(env_id)
        try:
            loaded = load(env_id, kwargs)
        except UserError as exc:
            pytest.skip(f"{env_id} does not build on mujoco {mujoco.__version__}: {exc}")
        opened.append(loaded)
        report = reward_report(loaded.env, steps=STEPS, seed=0)
        _renders(report)
        return report, loaded

    yield describe
    for loaded in opened:
        loaded.close()
    for env_id in added:
        gym.registry.pop(env_id, None)


def _renders(report: RewardReport) -> None:
    """Every format renders the report; its JSON validates against the shipped schema."""
    out = io.StringIO()
    console = Console(file=out, width=160, color_system=None)
    for part in reward_renderables(report):
        console.print(part)
    text = out.getvalue()
    assert report.summary[:1].upper() + report.summary[1:40] in text.replace("\n", " ")
    markdown = render("partials/reward.md.j2", r=_Holder(report))
    assert "## Reward" in markdown
    schema = shipped_schema()
    reward_schema = {"$defs": schema["$defs"], "$ref": "#/$defs/RewardReport"}
    jsonschema.validate(to_jsonable(report), reward_schema)
    if report.kind != "terms":
        assert "do NOT sum" not in text and "do NOT sum" not in markdown
    assert not report.not_computed, report.not_computed


class _Holder:
    def __init__(self, reward: RewardReport) -> None:
        self.reward = reward


# --------------------------------------------------------------------------- mujoco 4.0.1 venv


def test_point_maze_sparse(described) -> None:
    report, loaded = described("gymnasium_robotics", "PointMaze_UMaze-v3")
    assert report.kind == "goal" and report.goal.ok and report.goal.steps == STEPS
    (part,) = report.goal.parts
    assert (part.kind, part.threshold, part.inclusive) == ("sparse", 0.45, True)
    assert (part.reached, part.not_reached) == (1.0, 0.0)
    # the env's own function, at exactly 0.45 and just beyond
    compute = loaded.env.unwrapped.compute_reward
    beyond = np.nextafter(0.45, 1.0)
    assert compute(np.array([0.45, 0.0]), np.zeros(2), {}) == 1.0
    assert compute(np.array([beyond, 0.0]), np.zeros(2), {}) == 0.0
    assert "0 unless ‖achieved_goal − desired_goal‖ ≤ 0.45, then 1" in report.summary


def test_point_maze_dense_is_exp_of_minus_distance(described) -> None:
    report, loaded = described("gymnasium_robotics", "PointMaze_UMazeDense-v3")
    (part,) = report.goal.parts
    assert (part.kind, part.form, part.scale) == ("dense", "exp_negative_distance", 1.0)
    assert report.goal.ok


def test_ant_maze_reports_its_goal_reward_not_the_inner_ants_terms(described) -> None:
    # the inner Ant's info carries reward_forward, reward_ctrl, …; the maze's reward is the goal's
    report, loaded = described("gymnasium_robotics", "AntMaze_UMaze-v5")
    assert report.kind == "goal" and report.goal.ok and report.terms == ()
    assert "reward_ctrl" in report.sum_check.candidates
    (part,) = report.goal.parts
    assert (part.kind, part.threshold, part.inclusive) == ("sparse", 0.45, True)


def test_adroit_pen_reports_no_terms(described) -> None:
    report, loaded = described("gymnasium_robotics", "AdroitHandPen-v1")
    s = report.reward_stats
    assert report.kind == "none" and report.terms == () and report.info_keys == ("success",)
    assert report.summary == (
        "the env reports no reward terms in info (its info: success); "
        f"reward observed in [{s.min:.4g}, {s.max:.4g}] over {STEPS} steps."
    )
    assert s.min < s.max


def test_dm_control_reward_range(described) -> None:
    report, loaded = described("shimmy", "dm_control/cheetah-run-v0")
    s = report.reward_stats
    assert report.kind == "none" and report.terms == ()
    assert report.declared_range == (0.0, 1.0) and report.declared_by == "dm_control's suite"
    assert s.min >= 0.0 and s.max <= 1.0
    assert "within [0, 1], the per-step range dm_control's suite declares" in report.summary


# --------------------------------------------------------------------------- mujoco 3.3.0 venv


def test_fetch_push_sparse(described) -> None:
    report, loaded = described("gymnasium_robotics", "FetchPush-v4")
    assert report.kind == "goal" and report.goal.ok
    (part,) = report.goal.parts
    assert (part.kind, part.threshold, part.inclusive) == ("sparse", 0.05, True)
    assert (part.reached, part.not_reached) == (0.0, -1.0)
    compute = loaded.env.unwrapped.compute_reward
    assert compute(np.array([0.05, 0.0, 0.0]), np.zeros(3), {}) == 0.0
    assert compute(np.array([np.nextafter(0.05, 1), 0.0, 0.0]), np.zeros(3), {}) == -1.0
    assert "-1 unless ‖achieved_goal − desired_goal‖ ≤ 0.05, then 0" in report.summary


def test_fetch_reach_dense_is_minus_distance(described) -> None:
    report, loaded = described("gymnasium_robotics", "FetchReachDense-v4")
    (part,) = report.goal.parts
    assert (part.kind, part.form, part.scale) == ("dense", "negative_distance", 1.0)
    assert report.goal.ok and report.goal.max_abs_residual == 0.0


def test_hand_reach_sparse(described) -> None:
    report, loaded = described("gymnasium_robotics", "HandReach-v3")
    (part,) = report.goal.parts
    assert (part.size, part.kind, part.threshold) == (15, "sparse", 0.01)


def test_franka_kitchen_per_task(described) -> None:
    report, loaded = described("gymnasium_robotics", "FrankaKitchen-v1")
    goal = report.goal
    assert goal.ok and goal.unreached == 0.0 and goal.additive is True
    tasks = loaded.env.unwrapped.tasks_to_complete
    assert {p.key for p in goal.parts} == set(tasks)
    for part in goal.parts:
        assert (part.kind, part.threshold, part.inclusive, part.reached) == (
            "sparse",
            0.3,
            False,
            1.0,
        )


@pytest.mark.parametrize("task", ["reach-v3", "drawer-open-v3"])
def test_meta_world_info_values(described, task: str) -> None:
    report, loaded = described("metaworld", "Meta-World/MT1", env_name=task)
    assert report.kind == "info" and report.terms == ()
    assert {"near_object", "grasp_success", "in_place_reward", "success"} <= set(report.info_keys)
    fit = report.info_fit
    assert fit.ok
    best = fit.fits[0]
    assert (best.keys, best.weights, best.constant) == (("unscaled_reward",), (1.0,), 0.0)
    assert "the env reports info values, not reward terms" in report.summary
