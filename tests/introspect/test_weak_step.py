"""What ``step()`` and ``reset()`` return, held against the observer: envs built to defeat a check
that only rebuilds ``_get_obs()`` (a clip applied in ``step()`` only, noise added in ``step()``,
a ``step()`` that does not call the observer, one that changes values in no known way)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.introspect.observation import observation_report
from mjinspect.render.explain import explain
from mjinspect.render.fmt import transform
from tests.conftest import package_specs

XML = """
<mujoco>
  <worldbody>
    <body name="cart">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
      <body name="pole">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="0.1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="slide" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""

LOW = np.array([-0.5, -1.0, -np.inf, -np.inf])
HIGH = np.array([0.5, 2.0, np.inf, np.inf])


class PlainEnv(MujocoEnv):
    """obs = (qpos[0], qpos[1], qvel[0], qvel[1]); ``step()`` returns ``_get_obs()`` as is. It
    counts its steps and keeps the previous observation, which the probe must put back."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 250}

    def __init__(self, xml_path: str) -> None:
        super().__init__(xml_path, 2, observation_space=Box(LOW, HIGH, dtype=np.float64))
        self.steps = 0
        self.last = np.zeros(4)

    def _get_obs(self) -> np.ndarray:
        d = self.data
        return np.array([d.qpos[0], d.qpos[1], d.qvel[0], d.qvel[1]])

    def finish(self, obs: np.ndarray) -> np.ndarray:
        return obs

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        self.steps += 1
        obs = self.finish(self._get_obs())
        self.last = obs.copy()
        return obs, 0.0, False, False, {}

    def reset_model(self) -> np.ndarray:
        self.steps = 0
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


class SpaceClipEnv(PlainEnv):
    """``step()`` clips to the observation space (as Meta-World's does); ``reset()`` does not."""

    def finish(self, obs: np.ndarray) -> np.ndarray:
        return np.clip(obs, self.observation_space.low, self.observation_space.high)


class BothClipEnv(SpaceClipEnv):
    """``step()`` and ``reset()`` both clip to the observation space."""

    def reset_model(self) -> np.ndarray:
        return self.finish(super().reset_model())


class OwnClipEnv(PlainEnv):
    """``step()`` clips qvel[0] (index 2) to [-0.25, 0.75], bounds the space does not give."""

    def finish(self, obs: np.ndarray) -> np.ndarray:
        obs = obs.copy()
        obs[2] = min(max(obs[2], -0.25), 0.75)
        return obs


class StepNoiseEnv(PlainEnv):
    """``step()`` adds Gaussian noise (σ 0.01) to index 1; ``_get_obs()`` is noise-free."""

    def finish(self, obs: np.ndarray) -> np.ndarray:
        obs = obs.copy()
        obs[1] += self.np_random.normal(0.0, 0.01)
        return obs


class DoubledEnv(PlainEnv):
    """``step()`` doubles index 3: no clip, noise or copy explains it."""

    def finish(self, obs: np.ndarray) -> np.ndarray:
        obs = obs.copy()
        obs[3] *= 2.0
        return obs


class InlineEnv(PlainEnv):
    """``step()`` builds its observation without calling ``_get_obs()``."""

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        d = self.data
        return np.array([d.qpos[0], d.qpos[1], d.qvel[0], d.qvel[1]]), 0.0, False, False, {}


class DictClipEnv(PlainEnv):
    """A ``Dict`` observation: ``state`` (qpos, bounded as ``LOW``/``HIGH``) and ``goal`` (an env
    attribute, unbounded); ``step()`` clips ``state`` to its space and leaves ``goal`` alone."""

    def __init__(self, xml_path: str) -> None:
        super().__init__(xml_path)
        self.goal = np.array([0.3, -0.2])
        self.observation_space = gym.spaces.Dict(
            {
                "state": Box(LOW[:2], HIGH[:2], dtype=np.float64),
                "goal": Box(-np.inf, np.inf, shape=(2,), dtype=np.float64),
            }
        )

    def _get_obs(self) -> dict[str, np.ndarray]:
        return {"state": self.data.qpos.copy(), "goal": self.goal.copy()}

    def finish(self, obs):
        space = self.observation_space["state"]
        return {**obs, "state": np.clip(obs["state"], space.low, space.high)}

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self.finish(self._get_obs()), 0.0, False, False, {}


class InlineTimeEnv(InlineEnv):
    """``step()`` builds its observation itself, with the time where ``_get_obs()`` has qvel[1]."""

    def step(self, action):
        obs = super().step(action)[0]
        obs[3] = self.data.time
        return obs, 0.0, False, False, {}


class TimeStampEnv(PlainEnv):
    """``step()`` calls ``_get_obs()`` and then writes the time into index 2: it moves from
    step to step, but is no noise (the same state gives the same value)."""

    def finish(self, obs: np.ndarray) -> np.ndarray:
        obs = obs.copy()
        obs[2] = self.data.time
        return obs


class PickyEnv(SpaceClipEnv):
    """``step()`` refuses an observation far outside its space (a crafted one)."""

    def finish(self, obs: np.ndarray) -> np.ndarray:
        if np.any(np.abs(obs) > 100.0):
            raise ValueError("observation out of range")
        return super().finish(obs)


def make(directory: Path, kind: type[PlainEnv]) -> PlainEnv:
    path = directory / "cart.xml"
    path.write_text(XML)
    env = kind(str(path))
    env.reset(seed=0)
    return env


def step_notes(report) -> list[str]:
    return [n for n in report.notes if "step()" in n or "reset()" in n]


def test_a_clip_to_the_space_in_step_only_is_reported_with_its_bounds(tmp_path):
    report = observation_report(make(tmp_path, SpaceClipEnv), states=4)
    assert [r.transform for r in report.rows] == ["identity"] * 4  # what _get_obs() does
    assert [r.step_clip for r in report.rows] == [(-0.5, 0.5), (-1.0, 2.0), None, None]
    assert [r.step_noise for r in report.rows] == [None] * 4
    assert step_notes(report) == [
        "step() clips 2 indices of what the observer returns (to the observation space's "
        "bounds at indices 0–1); reset() returns them unclipped."
    ]
    assert transform(report.rows[0]) == "identity; step() clips to [-0.5, 0.5]"
    assert explain(report.rows[1]).endswith("; step() clips to [-1, 2]")


def test_a_reset_that_clips_too_is_said_to(tmp_path):
    report = observation_report(make(tmp_path, BothClipEnv), states=4)
    assert [r.step_clip for r in report.rows] == [(-0.5, 0.5), (-1.0, 2.0), None, None]
    (note,) = step_notes(report)
    assert note.endswith("at indices 0–1); reset() clips them too.")


def test_a_clip_to_other_bounds_reads_them_off_the_clipped_values(tmp_path):
    report = observation_report(make(tmp_path, OwnClipEnv), states=4)
    assert [r.step_clip for r in report.rows] == [None, None, (-0.25, 0.75), None]
    (note,) = step_notes(report)
    assert "to bounds other than the space's at index 2" in note


def test_a_dict_observation_names_the_clipped_key(tmp_path):
    report = observation_report(make(tmp_path, DictClipEnv), states=4)
    # Gymnasium's Dict space sorts its keys: goal first
    assert [(r.key, r.index) for r in report.rows] == [
        ("goal", 0),
        ("goal", 1),
        ("state", 0),
        ("state", 1),
    ]
    assert [r.step_clip for r in report.rows] == [None, None, (-0.5, 0.5), (-1.0, 2.0)]
    assert step_notes(report) == [
        "step() clips 2 indices of what the observer returns (to the observation space's "
        "bounds at state[0–1]); reset() returns them unclipped."
    ]


def test_noise_added_in_step_only_is_reported_with_its_size(tmp_path):
    report = observation_report(make(tmp_path, StepNoiseEnv), states=4)
    assert [r.step_clip for r in report.rows] == [None] * 4
    noise = [r.step_noise for r in report.rows]
    assert noise[0] is None and noise[2] is None and noise[3] is None
    assert noise[1] is not None and 1e-4 < noise[1] < 0.1  # σ 0.01, three calls
    assert report.rows[1].noise is None  # _get_obs() itself is noise-free
    (note,) = step_notes(report)
    assert note.startswith("step() adds noise to index 1 (largest deviation seen ")
    assert "step() adds noise ± " in transform(report.rows[1])


def test_a_plain_step_reports_nothing_and_the_env_is_put_back(tmp_path):
    env, twin = make(tmp_path, PlainEnv), make(tmp_path, PlainEnv)
    for e in (env, twin):
        for _ in range(3):
            e.step(np.array([0.3]))
    qpos, steps, last = env.data.qpos.copy(), env.steps, env.last.copy()
    state = env.np_random.bit_generator.state
    report = observation_report(env, states=4)
    assert [(r.step_clip, r.step_noise) for r in report.rows] == [(None, None)] * 4
    assert step_notes(report) == []
    assert env.steps == steps == 3 and np.array_equal(env.last, last)
    assert np.array_equal(env.data.qpos, qpos)
    assert env.np_random.bit_generator.state == state
    assert "_get_obs" not in vars(env)  # the replaced observer is gone
    for _ in range(5):  # it steps on exactly as an env that was never probed
        a, b = env.step(np.array([0.7]))[0], twin.step(np.array([0.7]))[0]
        assert np.array_equal(a, b)


def test_an_unexplained_step_difference_is_marked_not_guessed(tmp_path):
    report = observation_report(make(tmp_path, DoubledEnv), states=4)
    assert [(r.step_clip, r.step_noise) for r in report.rows] == [(None, None)] * 4
    (note,) = step_notes(report)
    assert note.startswith(
        "step() returns index 3 otherwise than the observer, and the difference is not explained"
    )


def test_a_step_that_does_not_call_the_observer_says_so(tmp_path):
    report = observation_report(make(tmp_path, InlineEnv), states=4)
    assert [r.step_clip for r in report.rows] == [None] * 4
    assert step_notes(report) == [
        "step() does not call the observer; what it returned equals the observer's read of "
        "the state it left."
    ]


@pytest.mark.skipif(importlib.util.find_spec("metaworld") is None, reason="needs metaworld")
def test_metaworld_hand_and_goal_rows_carry_the_clip_of_step():
    spec = package_specs("metaworld")["Meta-World/MT1"]  # not left in Gymnasium's registry
    env = gym.make(spec, env_name="reach-v3", seed=0)
    env.reset(seed=0)
    base = env.unwrapped
    report = observation_report(env, states=8)
    rows = report.rows
    hand = base._HAND_SPACE
    for i in range(3):  # the hand's position, and the previous step's copy of it
        expected = (float(hand.low[i]), float(hand.high[i]))
        assert rows[i].step_clip == expected and rows[18 + i].step_clip == expected
    assert rows[3].step_clip == (-1.0, 1.0)  # the gripper's opening
    goal = base.goal_space
    for i in range(3):
        assert rows[36 + i].step_clip == (float(goal.low[i]), float(goal.high[i]))
    assert all(r.step_clip is None for r in rows[4:18])  # the object: unbounded
    assert not any(math.isinf(b) for r in rows if r.step_clip for b in r.step_clip)
    notes = step_notes(report)
    assert (
        notes[0].startswith("step() clips 11 indices")
        and "reset() returns them unclipped" in notes[0]
    )
    assert "reset() returns at indices 18–35 the values of indices 0–17" in notes[1]


def test_step_clip_and_noise_survive_json(tmp_path):
    import json

    from mjinspect.introspect.codec import from_jsonable, to_jsonable
    from mjinspect.introspect.report import ObservationReport

    report = observation_report(make(tmp_path, SpaceClipEnv), states=4)
    back = from_jsonable(ObservationReport, json.loads(json.dumps(to_jsonable(report))))
    assert back.rows[0].step_clip == (-0.5, 0.5) and back.rows[2].step_clip is None
    assert back == report


def test_the_terminal_table_and_the_markdown_layout_show_the_step_clip(tmp_path):
    from rich.console import Console

    from mjinspect.render.markdown import render
    from mjinspect.render.terminal import obs_table

    report = observation_report(make(tmp_path, SpaceClipEnv), states=4)
    console = Console(width=300, record=True)
    console.print(obs_table(report.rows))
    text = console.export_text()
    assert "identity; step() clips to [-0.5, 0.5]" in text
    assert "identity; step() clips to [-1, 2]" in text
    page = render("partials/observation.md.j2", r=type("R", (), {"observation": report})())
    assert "identity; step() clips to \\[-0.5, 0.5\\]" in page
    assert "reset() returns them unclipped." in page


def test_a_step_without_the_observer_is_compared_with_a_read_of_its_state(tmp_path):
    report = observation_report(make(tmp_path, InlineTimeEnv), states=4)
    (note,) = step_notes(report)
    assert note.startswith(
        "step() does not call the observer, and what it returned differs from the observer's "
        "read of the state it left at index 3 (largest "
    )
    assert note.endswith("); not explained.")


def test_a_value_step_writes_from_the_state_is_not_called_noise(tmp_path):
    report = observation_report(make(tmp_path, TimeStampEnv), states=4)
    assert [(r.step_clip, r.step_noise) for r in report.rows] == [(None, None)] * 4
    (note,) = step_notes(report)
    assert note.startswith("step() returns index 2 otherwise than the observer, and the ")


def test_the_wrappers_counters_and_queues_are_put_back(tmp_path):
    from gymnasium.wrappers import RecordEpisodeStatistics, TimeLimit

    env = RecordEpisodeStatistics(TimeLimit(make(tmp_path, SpaceClipEnv), max_episode_steps=4))
    env.reset(seed=0)
    for _ in range(6):  # one episode ends at 4 steps
        if env.step(np.array([0.5]))[3]:
            env.reset(seed=1)
    limit = env.env
    elapsed, returns = limit._elapsed_steps, list(env.time_queue)
    report = observation_report(env, states=4)
    assert report.rows[0].step_clip == (-0.5, 0.5)  # the wrapped env's step() still clips
    assert (limit._elapsed_steps, list(env.time_queue)) == (elapsed, returns) == (2, returns)
    assert len(returns) == 1


def test_a_step_that_raises_on_crafted_values_is_reported_not_compared(tmp_path):
    env = make(tmp_path, PickyEnv)
    qpos = env.data.qpos.copy()
    report = observation_report(env, states=4)
    assert [r.step_clip for r in report.rows] == [None] * 4
    (note,) = step_notes(report)
    assert note == (
        "step() raised on the crafted observations, not compared: "
        "ValueError: observation out of range."
    )
    assert np.array_equal(env.data.qpos, qpos)
