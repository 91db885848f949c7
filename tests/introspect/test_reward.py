"""Tests of mjinspect.introspect.reward: terms, the sums-to-reward check, weight ties, termination, source."""

from __future__ import annotations

import dataclasses
import io
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.spaces import Box
from gymnasium.wrappers import TimeLimit

from mjinspect.introspect.constructor import constructor_kwargs
from mjinspect.introspect.report import to_jsonable
from mjinspect.introspect.reward import (
    is_reward_like,
    is_weight_kwarg,
    reward_report,
    reward_report_and_stats,
)
from mjinspect.introspect.reward.terms import decompose
from mjinspect.introspect.rollout import rollout_stats
from mjinspect.introspect.targets import stock_env_ids
from mjinspect.render.markdown import render


def _make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return gym.make(env_id, **kwargs)
        except ImportError as exc:  # Pusher-v4 needs mujoco < 3
            pytest.skip(f"{env_id} does not build here: {exc}")


def _independent_steps(env: gym.Env, steps: int, seed: int) -> list[tuple[np.ndarray, float, dict]]:
    """(action, reward, info) of a plain loop with the env's own action sampler."""
    env.action_space.seed(seed + 1)
    env.reset(seed=seed + 1)
    out = []
    for _ in range(steps):
        action = env.action_space.sample()
        _, reward, terminated, truncated, info = env.step(action)
        out.append((action, float(reward), info))
        if terminated or truncated:
            env.reset()
    return out


def test_mujoco_ids_cover_both_versions() -> None:
    ids = stock_env_ids()
    assert sum(i.endswith("-v4") for i in ids) == 11
    assert sum(i.endswith("-v5") for i in ids) == 11


@pytest.mark.parametrize("env_id", stock_env_ids())
def test_sum_check(env_id: str) -> None:
    env = _make(env_id)
    report = reward_report(env)
    check = report.sum_check
    assert check.steps == 1_000
    assert set(check.terms) <= set(check.candidates)
    assert tuple(t.key for t in report.terms) == check.terms
    assert all(is_reward_like(k) for k in check.candidates)
    if check.candidates:
        assert check.ok, check.note
        assert check.max_abs_residual <= 1e-6 * max(
            1.0, abs(report.reward_stats.min), abs(report.reward_stats.max)
        )
        assert check.constant == (1.0 if env_id.startswith("HumanoidStandup") else 0.0)
        # An independent rollout (another seed, the env's own sampler) obeys the same sum.
        for _, reward, info in _independent_steps(env, 200, seed=7):
            total = sum(float(info[k]) for k in check.terms) + check.constant
            assert total == pytest.approx(reward, rel=1e-6, abs=1e-9)
        for alias, term in check.aliases.items():
            assert term in check.terms and alias not in check.terms
            for _, _, info in _independent_steps(env, 50, seed=3):
                assert float(info[alias]) == pytest.approx(float(info[term]), rel=1e-12)
    else:
        # Hopper-v4, Walker2d-v4, Inverted*Pendulum-v4 report no reward terms in info: the
        # check must say so, and may only pass if the reward itself was constant.
        assert check.terms == ()
        assert "cannot be decomposed" in check.note
        constant_reward = report.reward_stats.min == report.reward_stats.max
        assert check.ok == constant_reward
    term = report.termination
    assert term.episodes >= 1
    assert 0.0 <= term.early_termination_fraction <= 1.0
    assert term.max_episode_steps == env.spec.max_episode_steps
    for t in report.terms:
        assert t.stats.min <= t.stats.mean <= t.stats.max
        assert (t.weight_kwarg is None) == (t.weight is None)
        if t.weight_kwarg is not None:
            assert report.weights[t.weight_kwarg] == t.weight
    assert report.reward_stats.min <= report.reward_stats.mean <= report.reward_stats.max
    assert {"_get_obs", "step"} <= set(report.source)


def test_ant_v4_contact_forces_do_not_sum() -> None:
    # Ant-v4 with use_contact_forces=True overwrites info["reward_ctrl"] with the contact cost,
    # so the control cost is in the reward but in no info key.
    env = _make("Ant-v4", use_contact_forces=True)
    report = reward_report(env, steps=300)
    assert not report.sum_check.ok
    assert report.sum_check.note.startswith("no subset")
    weight = constructor_kwargs(env)["ctrl_cost_weight"]
    for action, reward, info in _independent_steps(env, 50, seed=0):
        natural = info["reward_forward"] + info["reward_survive"] + info["reward_ctrl"]
        ctrl_cost = weight * float(np.sum(np.square(action)))
        assert reward - natural == pytest.approx(-ctrl_cost, rel=1e-5, abs=1e-9)


def test_ant_v4_duplicates_reported_as_aliases() -> None:
    report = reward_report(_make("Ant-v4"), steps=300)
    assert report.sum_check.ok
    assert report.sum_check.terms == ("reward_forward", "reward_ctrl", "reward_survive")
    assert report.sum_check.aliases == {
        "x_velocity": "reward_forward",
        "forward_reward": "reward_forward",
    }


def test_ctrl_cost_weight_tied_and_scales() -> None:
    default = reward_report(_make("HalfCheetah-v5"), steps=300, seed=1)
    env = _make("HalfCheetah-v5", ctrl_cost_weight=0.3)
    changed = reward_report(env, steps=300, seed=1)
    assert changed.weights["ctrl_cost_weight"] == 0.3
    ctrl = {t.key: t for t in changed.terms}["reward_ctrl"]
    assert (ctrl.weight_kwarg, ctrl.weight) == ("ctrl_cost_weight", 0.3)
    # Same seed, same actions: the control cost scales exactly with the weight.
    before = {t.key: t for t in default.terms}
    assert ctrl.stats.mean == pytest.approx(3.0 * before["reward_ctrl"].stats.mean, rel=1e-6)
    assert ctrl.stats.min == pytest.approx(3.0 * before["reward_ctrl"].stats.min, rel=1e-6)
    forward = {t.key: t for t in changed.terms}["reward_forward"]
    assert forward.stats == before["reward_forward"].stats
    # And the tie is the documented formula, checked directly on the env.
    for action, _, info in _independent_steps(env, 20, seed=0):
        assert info["reward_ctrl"] == pytest.approx(
            -0.3 * float(np.sum(np.square(action))), rel=1e-6
        )
    # The weight replay restored the attribute it changed.
    assert env.unwrapped._ctrl_cost_weight == 0.3


def test_unused_weight_stays_untied() -> None:
    # HumanoidStandup-v5 accepts uph_cost_weight but its reward never reads it.
    report = reward_report(_make("HumanoidStandup-v5"), steps=50)
    assert {t.key: t.weight_kwarg for t in report.terms}["reward_linup"] is None
    a = _independent_steps(_make("HumanoidStandup-v5"), 20, seed=0)
    b = _independent_steps(_make("HumanoidStandup-v5", uph_cost_weight=3.0), 20, seed=0)
    assert [i["reward_linup"] for _, _, i in a] == [i["reward_linup"] for _, _, i in b]


def test_termination_facts_follow_kwargs() -> None:
    env = _make(
        "Hopper-v5", healthy_z_range=(0.5, 3.0), reset_noise_scale=0.02, max_episode_steps=40
    )
    term = reward_report(env, steps=200).termination
    assert term.terminate_when_unhealthy is True
    assert term.healthy_ranges == {
        "healthy_state_range": (-100.0, 100.0),
        "healthy_z_range": (0.5, 3.0),
        "healthy_angle_range": (-0.2, 0.2),
    }
    assert term.reset_noise_scale == 0.02
    assert term.max_episode_steps == 40


def test_hopper_random_policy_terminates_early() -> None:
    term = reward_report(_make("Hopper-v5"), steps=300, episodes=12).termination
    assert term.episodes == 12
    assert term.early_termination_fraction > 0.5


def test_episodes_extends_the_rollout() -> None:
    # 100 steps cannot end a 1000-step HalfCheetah episode; episodes=2 runs on until two have.
    report = reward_report(_make("HalfCheetah-v5", max_episode_steps=150), steps=100, episodes=2)
    assert report.sum_check.steps == 100
    assert report.termination.episodes == 2
    assert report.termination.early_termination_fraction == 0.0
    assert reward_report(_make("HalfCheetah-v5"), steps=100).termination.episodes == 0


def test_report_is_deterministic_and_combined_matches() -> None:
    env = _make("Walker2d-v5")
    first = to_jsonable(reward_report(env, steps=300, seed=4))
    assert to_jsonable(reward_report(env, steps=300, seed=4)) == first
    combined, stats = reward_report_and_stats(env, steps=300, seed=4)
    assert to_jsonable(combined) == first
    alone = rollout_stats(env, steps=300, seed=4)
    assert {**to_jsonable(stats), "steps_per_second": 0} == {
        **to_jsonable(alone),
        "steps_per_second": 0,
    }


def test_arguments_checked() -> None:
    env = _make("InvertedPendulum-v5")
    with pytest.raises(ValueError, match="steps"):
        reward_report(env, steps=0)
    with pytest.raises(ValueError, match="episodes"):
        reward_report(env, episodes=0)
    with pytest.raises(TypeError, match="MujocoEnv"):
        reward_report(gym.make("CartPole-v1"))


def test_decomposition_preferences() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=200), rng.normal(size=200)
    ones, zeros = np.ones(200), np.zeros(200)
    keys = ("reward_a", "bonus_always_one", "reward_b", "a_reward", "reward_zero")
    values = np.column_stack((a, ones, b, a, zeros))
    # A fit without a constant beats a larger one that needs -1; the zero term belongs to the
    # sum; reward_a beats its duplicate a_reward.
    assert decompose(a + b, values, keys) == ((0, 2, 4), 0.0, 0.0, True)
    columns, constant, residual, ok = decompose(a + b + 1.0, values[:, [0, 2]], keys[::2][:2])
    assert (columns, constant, ok) == ((0, 1), 1.0, True) and residual < 1e-12
    columns, constant, residual, ok = decompose(a + 2 * b, values, keys)
    assert not ok and constant == 0.0 and residual > 0.1


def test_name_rules() -> None:
    assert all(
        map(is_reward_like, ["reward_linvel", "forward_reward", "distance_penalty", "reward_fwd"])
    )
    assert not any(map(is_reward_like, ["x_velocity", "distance_from_origin", "rewardless"]))
    assert is_weight_kwarg("healthy_reward", 1.0) and is_weight_kwarg("reward_near_weight", 0.5)
    assert not is_weight_kwarg("use_contact_forces", True)
    assert not is_weight_kwarg("healthy_z_range", (0.2, 1.0))


# --------------------------------------------------------------------------- a user's own env

TINY_XML = """
<mujoco model="tiny">
  <option timestep="0.01"/>
  <worldbody>
    <body name="cart">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slide" ctrlrange="-1 1" ctrllimited="true" gear="5"/>
  </actuator>
</mujoco>
"""


class TinyEnv(MujocoEnv):
    """A slider rewarded for moving right, with an alive bonus of 0.5 that info omits."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}

    def __init__(
        self,
        xml_file: str,
        move_weight: float = 2.0,
        ctrl_cost_weight: float = 0.25,
        terminate_when_unhealthy: bool = True,
        healthy_x_range: tuple[float, float] = (-0.3, 0.3),
        reset_noise_scale: float = 0.05,
        **kwargs,
    ) -> None:
        self._move_weight = move_weight
        self._ctrl_cost_weight = ctrl_cost_weight
        self._terminate_when_unhealthy = terminate_when_unhealthy
        self._healthy_x_range = healthy_x_range
        self._reset_noise_scale = reset_noise_scale
        space = Box(-np.inf, np.inf, shape=(2,), dtype=np.float64)
        MujocoEnv.__init__(self, xml_file, 2, observation_space=space, **kwargs)

    @property
    def is_healthy(self) -> bool:
        low, high = self._healthy_x_range
        return bool(low < self.data.qpos[0] < high)

    def control_cost(self, action: np.ndarray) -> float:
        return self._ctrl_cost_weight * float(np.sum(np.square(action)))

    def _get_obs(self) -> np.ndarray:
        return np.concatenate((self.data.qpos, self.data.qvel))

    def step(self, action):
        x_before = float(self.data.qpos[0])
        self.do_simulation(action, self.frame_skip)
        x_after = float(self.data.qpos[0])
        reward_move = self._move_weight * (x_after - x_before) / self.dt
        reward_ctrl = -self.control_cost(action)
        terminated = self._terminate_when_unhealthy and not self.is_healthy
        info = {"reward_move": reward_move, "reward_ctrl": reward_ctrl, "x_position": x_after}
        return self._get_obs(), reward_move + reward_ctrl + 0.5, terminated, False, info

    def reset_model(self) -> np.ndarray:
        noise = self.np_random.uniform(-self._reset_noise_scale, self._reset_noise_scale, size=2)
        self.set_state(self.init_qpos + noise[:1], self.init_qvel + noise[1:])
        return self._get_obs()


def test_custom_mujoco_env(tmp_path) -> None:
    path = tmp_path / "tiny.xml"
    path.write_text(TINY_XML)
    env = TimeLimit(TinyEnv(str(path), ctrl_cost_weight=0.4), max_episode_steps=60)
    report = reward_report(env, steps=600)
    check = report.sum_check
    assert check.ok, check.note
    assert check.terms == ("reward_move", "reward_ctrl")
    assert check.constant == 0.5
    tied = {t.key: (t.weight_kwarg, t.weight) for t in report.terms}
    assert tied == {"reward_move": ("move_weight", 2.0), "reward_ctrl": ("ctrl_cost_weight", 0.4)}
    assert report.weights == {"move_weight": 2.0, "ctrl_cost_weight": 0.4}
    term = report.termination
    assert term.terminate_when_unhealthy is True
    assert term.healthy_ranges == {"healthy_x_range": (-0.3, 0.3)}
    assert term.reset_noise_scale == 0.05
    assert term.max_episode_steps == 60
    assert 0.0 < term.early_termination_fraction < 1.0
    assert {"_get_obs", "step", "reset_model", "control_cost", "is_healthy"} <= set(report.source)


# --------------------------------------------------------------------------- goal-conditioned

REACH_XML = """
<mujoco model="reach">
  <option timestep="0.01"/>
  <worldbody>
    <body name="hand">
      <joint name="hand_x" type="slide" axis="1 0 0"/>
      <joint name="hand_y" type="slide" axis="0 1 0"/>
      <geom type="sphere" size="0.02" mass="0.2"/>
      <site name="tip"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="hand_x" ctrlrange="-1 1" ctrllimited="true" gear="0.5"/>
    <motor joint="hand_y" ctrlrange="-1 1" ctrllimited="true" gear="0.5"/>
  </actuator>
</mujoco>
"""

# A threshold no env uses, so that finding it is finding it: reached when d < 0.0375 (strictly).
THRESHOLD = 0.0375


class ReachGoalEnv(MujocoEnv):
    """A planar hand reaching a goal: a ``Dict`` observation (observation / achieved_goal /
    desired_goal) and a GoalEnv-style ``compute_reward``, sparse (−1 unless the tip is closer
    than `THRESHOLD` to the goal, then 0), dense (−‖achieved − desired‖) or "kitchen" (one goal
    per key, +2 for each key within 0.2, inclusive, on a base of −1; goals the random policy
    never reaches)."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}

    def __init__(
        self, xml_file: str, reward_type: str = "sparse", threshold: float = THRESHOLD, **kwargs
    ) -> None:
        self.reward_type = reward_type
        self.threshold = threshold
        self.goal = np.array([0.02, -0.01])
        self.completed: list[str] = []  # changed by compute_reward, as Franka Kitchen's list is
        box = Box(-np.inf, np.inf, shape=(2,), dtype=np.float64)
        if reward_type == "kitchen":
            goal_space = gym.spaces.Dict(
                {"lid_*top*": Box(-np.inf, np.inf, shape=(1,)), "tip": box}
            )
        else:
            goal_space = box
        space = gym.spaces.Dict(
            {
                "observation": Box(-np.inf, np.inf, shape=(4,), dtype=np.float64),
                "achieved_goal": goal_space,
                "desired_goal": goal_space,
            }
        )
        MujocoEnv.__init__(self, xml_file, 2, observation_space=space, **kwargs)

    def _goals(self) -> tuple:
        tip = self.data.site_xpos[0, :2].copy()
        if self.reward_type != "kitchen":
            return tip, self.goal.copy()
        achieved = {"lid_*top*": self.data.qpos[:1].copy(), "tip": tip}
        return achieved, {"lid_*top*": np.array([5.0]), "tip": np.array([3.0, 3.0])}

    def _get_obs(self) -> dict:
        achieved, desired = self._goals()
        return {
            "observation": np.concatenate((self.data.qpos, self.data.qvel)),
            "achieved_goal": achieved,
            "desired_goal": desired,
        }

    def compute_reward(self, achieved_goal, desired_goal, info):
        if self.reward_type == "kitchen":
            self.completed.clear()
            for key in desired_goal:
                if np.linalg.norm(achieved_goal[key] - desired_goal[key]) <= 0.2:
                    self.completed.append(key)
            return -1.0 + 2.0 * len(self.completed)
        d = np.linalg.norm(achieved_goal - desired_goal, axis=-1)
        if self.reward_type == "dense":
            return -d
        return -(d >= self.threshold).astype(np.float32)

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        obs = self._get_obs()
        info = {}
        if self.reward_type != "kitchen":
            info["is_success"] = float(np.linalg.norm(obs["achieved_goal"] - self.goal) < 0.05)
        reward = self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        return obs, reward, False, False, info

    def reset_model(self):
        qpos = self.init_qpos + self.np_random.uniform(-0.05, 0.05, size=2)
        self.set_state(qpos, self.init_qvel)
        return self._get_obs()


def _reach_env(tmp_path, reward_type: str = "sparse", **kwargs) -> gym.Env:
    path = tmp_path / "reach.xml"
    path.write_text(REACH_XML)
    return TimeLimit(ReachGoalEnv(str(path), reward_type, **kwargs), max_episode_steps=80)


def test_sparse_goal_threshold_found(tmp_path) -> None:
    report = reward_report(_reach_env(tmp_path), steps=300)
    assert report.kind == "goal"
    goal = report.goal
    assert goal is not None and goal.ok, goal
    assert (goal.steps, goal.mismatches, goal.max_abs_residual) == (300, 0, 0.0)
    (part,) = goal.parts
    assert (part.key, part.size, part.kind) == (None, 2, "sparse")
    assert part.threshold == THRESHOLD and part.inclusive is False
    assert (part.reached, part.not_reached) == (0.0, -1.0)
    assert report.summary == (
        "goal-conditioned: reward = compute_reward(achieved_goal, desired_goal, info), sparse: "
        "-1 unless ‖achieved_goal − desired_goal‖ < 0.0375, then 0; it equals the env's reward "
        "at every one of 300 rollout steps."
    )
    # No failed sum of terms: Fetch-like info ("is_success") holds no reward terms.
    assert report.terms == () and not report.not_computed
    assert [v.key for v in report.info_values] == ["is_success"]


def test_the_found_threshold_is_the_envs(tmp_path) -> None:
    # Another threshold: the report follows, so it is probed, not assumed.
    (part,) = reward_report(_reach_env(tmp_path, threshold=0.123), steps=50).goal.parts
    assert part.threshold == 0.123 and part.inclusive is False


def test_dense_goal_is_negative_distance(tmp_path) -> None:
    report = reward_report(_reach_env(tmp_path, "dense"), steps=200)
    (part,) = report.goal.parts
    assert (part.kind, part.form, part.scale) == ("dense", "negative_distance", 1.0)
    assert report.goal.ok
    assert "dense: −‖achieved_goal − desired_goal‖" in report.summary


def test_dict_goal_probed_per_key(tmp_path) -> None:
    env = _reach_env(tmp_path, "kitchen")
    report = reward_report(env, steps=200)
    goal = report.goal
    assert goal.ok and goal.unreached == -1.0 and goal.additive is True
    parts = {p.key: p for p in goal.parts}
    assert set(parts) == {"lid_*top*", "tip"}
    for part in parts.values():
        assert (part.kind, part.threshold, part.inclusive) == ("sparse", 0.2, True)
        assert (part.reached, part.not_reached) == (1.0, -1.0)
    assert "+2 for each key k of lid_*top*, tip with" in report.summary
    # the list compute_reward changes is as the rollout left it, not as the probes did
    assert env.unwrapped.completed == []
    markdown = render("partials/reward.md.j2", r=_EnvLike(report))
    prose = markdown.split("### Source")[0]  # the source code shows the names verbatim
    assert "lid\\_\\*top\\*" in prose and "lid_*top*" not in prose
    assert "| ≤ 0.2 |" in markdown


def test_goal_env_statistics_name_keys(tmp_path) -> None:
    env = _reach_env(tmp_path)
    report, stats = reward_report_and_stats(env, steps=120, seed=2)
    assert stats.key == ("achieved_goal",) * 2 + ("desired_goal",) * 2 + ("observation",) * 4
    assert stats.key_index == (0, 1, 0, 1, 0, 1, 2, 3)
    # the same numbers as a plain loop over the flattened dicts
    rng = np.random.default_rng(2)
    actions = rng.uniform(-1, 1, size=(120, 2)).astype(np.float32)
    keys = ("achieved_goal", "desired_goal", "observation")
    flat = lambda o: np.concatenate([o[k] for k in keys])  # noqa: E731
    seen = [flat(env.reset(seed=2)[0])]
    for t in range(120):
        obs, _, terminated, truncated, _ = env.step(actions[t])
        seen.append(flat(obs))
        if (terminated or truncated) and t < 119:
            seen.append(flat(env.reset()[0]))
    seen = np.array(seen)
    np.testing.assert_allclose(stats.mean, seen.mean(axis=0), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(stats.std, seen.std(axis=0), rtol=1e-9, atol=1e-15)
    assert stats.min == tuple(seen.min(axis=0)) and stats.max == tuple(seen.max(axis=0))
    assert stats.episode_lengths == (80,)
    assert report.reward_stats.max <= 0.0


def test_env_code_that_raises_is_reported(tmp_path) -> None:
    env = _reach_env(tmp_path)

    def broken(achieved_goal, desired_goal, info):
        raise RuntimeError("compute_reward exploded")

    env.unwrapped.compute_reward = broken
    # the env's own step keeps its reward (it calls compute_reward from the class)
    env.unwrapped.step = lambda action, inner=env.unwrapped: _step_without_compute(inner, action)
    report = reward_report(env, steps=40)
    assert report.kind == "none" and report.goal is None
    assert len(report.not_computed) == 2
    assert all("RuntimeError: compute_reward exploded" in p for p in report.not_computed)
    assert report.summary.startswith("the env reports no reward terms in info")


def _step_without_compute(env: ReachGoalEnv, action):
    env.do_simulation(action, env.frame_skip)
    return env._get_obs(), 0.5, False, False, {}


# --------------------------------------------------------------------------- info values, no terms


class InfoValuesEnv(TinyEnv):
    """Meta-World's shape of info: values, not terms; the reward is 10 · in_place_reward and is
    repeated as unscaled_reward; grasp_reward duplicates near_object; grasp_success is 1."""

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        x = float(self.data.qpos[0])
        near = abs(x - 0.1)
        in_place = 1.0 / (1.0 + near)
        reward = 10.0 * in_place
        info = {
            "success": float(near < 1e-12),
            "near_object": near,
            "grasp_success": 1.0,
            "grasp_reward": near,
            "in_place_reward": in_place,
            "unscaled_reward": reward,
        }
        return self._get_obs(), reward, False, False, info


def test_info_values_fitted_not_summed(tmp_path) -> None:
    path = tmp_path / "tiny.xml"
    path.write_text(TINY_XML)
    report = reward_report(TimeLimit(InfoValuesEnv(str(path)), max_episode_steps=50), steps=200)
    assert report.kind == "info" and report.terms == ()
    fit = report.info_fit
    assert fit.ok and fit.duplicates == {"grasp_reward": "near_object"}
    assert fit.constants == {"success": 0.0, "grasp_success": 1.0}
    best, other = fit.fits
    assert (best.keys, best.weights, best.constant) == (("unscaled_reward",), (1.0,), 0.0)
    assert (other.keys, other.weights, other.constant) == (("in_place_reward",), (10.0,), 0.0)
    assert "reward = unscaled_reward at every one of 200 steps" in report.summary
    assert "(equally: reward = 10·in_place_reward)" in report.summary
    assert [v.key for v in report.info_values][:2] == ["success", "near_object"]


class NoTermsEnv(TinyEnv):
    """Adroit's shape of info: only a bool."""

    def step(self, action):
        obs, reward, terminated, truncated, _ = super().step(action)
        return obs, reward, terminated, truncated, {"success": False}


def test_no_terms_said_plainly(tmp_path) -> None:
    path = tmp_path / "tiny.xml"
    path.write_text(TINY_XML)
    report = reward_report(TimeLimit(NoTermsEnv(str(path)), max_episode_steps=50), steps=200)
    s = report.reward_stats
    assert report.kind == "none" and report.terms == () and report.info_values == ()
    assert report.summary == (
        "the env reports no reward terms in info (its info: success); "
        f"reward observed in [{s.min:.4g}, {s.max:.4g}] over 200 steps."
    )
    text = _terminal(report)
    assert "do NOT sum" not in text and "The env reports no reward terms in info" in text


def test_terms_that_fail_to_sum_stay_terms() -> None:
    report = reward_report(_make("Ant-v4", use_contact_forces=True), steps=100)
    assert report.kind == "terms" and not report.sum_check.ok and report.terms
    assert "do NOT sum" in _terminal(report)


def test_reward_report_validates_against_the_schema(tmp_path) -> None:
    import jsonschema

    from mjinspect.schema import shipped_schema

    schema = shipped_schema()
    validator = {"$defs": schema["$defs"], "$ref": "#/$defs/RewardReport"}
    for reward_type in ("sparse", "kitchen"):
        report = reward_report(_reach_env(tmp_path, reward_type), steps=30)
        jsonschema.validate(to_jsonable(report), validator)
    data = to_jsonable(report)
    data["goal"]["parts"][0]["kind"] = "sparce"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, validator)


@dataclasses.dataclass(frozen=True)
class _EnvLike:
    """What the reward partial reads of an EnvReport."""

    reward: object


def _terminal(report) -> str:
    from rich.console import Console

    from mjinspect.render.terminal import reward_renderables

    out = io.StringIO()
    console = Console(file=out, width=200, color_system=None)
    for part in reward_renderables(report):
        console.print(part)
    return out.getvalue()


class FailingTinyEnv(TinyEnv):
    """Its step raises after 30 steps since construction."""

    made = 0

    def step(self, action):
        if self.made == 30:
            raise FloatingPointError("qacc is NaN")
        self.made += 1
        return super().step(action)


def test_rollout_that_raises_is_reported_not_raised(tmp_path) -> None:
    path = tmp_path / "tiny.xml"
    path.write_text(TINY_XML)
    env = TimeLimit(FailingTinyEnv(str(path)), max_episode_steps=60)
    report, stats = reward_report_and_stats(env, steps=100)
    assert stats.steps == 30 and report.sum_check.steps == 30
    assert report.kind == "terms" and report.sum_check.ok
    assert report.not_computed[0] == (
        "the rollout: the env raised FloatingPointError after 30 of 100 steps: qacc is NaN"
    )
    assert "Not computed: the rollout" in _terminal(report)
