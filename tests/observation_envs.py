"""Envs and helpers the observation tests share (``test_observation_*.py``, ``test_explain.py``).

``ProbeEnv`` is a custom MujocoEnv whose ``_get_obs()`` mixes every transform the probes fit, and a
few they must leave unattributed (``tests/test_observation_probe.py`` has its expected layout).
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.introspect.report import ObsRow, RolloutStats

warnings.filterwarnings("ignore")


def make(env_id: str, **kwargs) -> gym.Env:
    """``gym.make`` and a seeded reset; skips Pusher-v4, which refuses mujoco >= 3."""
    try:
        env = gym.make(env_id, **kwargs)
    except ImportError as exc:
        if env_id == "Pusher-v4" and "mujoco<3" in str(exc):
            pytest.skip(f"Pusher-v4 refuses mujoco {mujoco.__version__}: {exc}")
        raise
    env.reset(seed=0)
    return env


def by(rows, field: str) -> list[ObsRow]:
    """The rows that read ``field``, in index order."""
    return [r for r in rows if r.field == field]


def body_id(env, name: str) -> int:
    return mujoco.mj_name2id(env.unwrapped.model, mujoco.mjtObj.mjOBJ_BODY, name)


def tiny_stats(env: gym.Env, *, steps: int, seed: int) -> RolloutStats:
    """A seeded random rollout, standing in for ``mjinspect.introspect.rollout.rollout_stats`` in these tests."""
    rng = np.random.default_rng(seed)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    start = time.perf_counter()
    for _ in range(steps):
        low, high = env.action_space.low, env.action_space.high
        obs, _, terminated, truncated, _ = env.step(rng.uniform(low, high).astype(np.float32))
        seen.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    elapsed = time.perf_counter() - start
    table = np.array(seen)
    return RolloutStats(
        steps=steps,
        seed=seed,
        mean=tuple(table.mean(axis=0)),
        std=tuple(table.std(axis=0)),
        min=tuple(table.min(axis=0)),
        max=tuple(table.max(axis=0)),
        episode_lengths=(),
        episode_returns=(),
        steps_per_second=steps / elapsed,
    )


# --------------------------------------------------------------------------- a custom env

PROBE_XML = """
<mujoco model="probe">
  <option timestep="0.01"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="cart" pos="0 0 1">
      <joint name="slider" type="slide" axis="1 0 0" range="-1 1" limited="true"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
      <site name="tip" pos="0 0 0.2"/>
      <body name="pole" pos="0 0 0.1">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.05" mass="0.5"/>
      </body>
    </body>
    <body name="ball" pos="1 0 1">
      <freejoint name="free"/>
      <geom type="sphere" size="0.1" mass="0.3"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slider" gear="10" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
  <sensor>
    <jointpos name="hinge_pos" joint="hinge"/>
    <framepos name="tip_pos" objtype="site" objname="tip"/>
  </sensor>
</mujoco>
"""


class ProbeEnv(MujocoEnv):
    """qpos: slider 0, hinge 1, free 2..8; qvel: slider 0, hinge 1, free 2..7; bodies: world,
    cart, pole, ball."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_path: str, *, dtype: type = np.float64) -> None:
        self.dtype = dtype
        space = Box(-np.inf, np.inf, shape=(17,), dtype=dtype)
        super().__init__(xml_path, 2, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        d = self.data
        return np.array(
            [
                d.qpos[0],  # 0 identity
                np.sin(d.qpos[1]),  # 1
                np.cos(d.qpos[1]),  # 2
                np.clip(d.qvel[0], -2.0, 3.0),  # 3 asymmetric clip
                0.25 * d.qvel[1],  # 4 scale
                d.xpos[1, 0] - d.site_xpos[0, 0],  # 5 difference across two fields
                d.sensordata[0],  # 6 jointpos sensor
                d.sensordata[3],  # 7 framepos z
                d.qpos[5],  # 8 free-joint qw
                d.qvel[5],  # 9 free-joint ang_x
                d.cfrc_ext[3, 4],  # 10 ball force_y
                d.cinert[2, 9],  # 11 pole mass
                1.0,  # 12 a constant
                np.linalg.norm(d.qvel[2:5]),  # 13 three elements
                d.qpos[2] * d.qpos[3],  # 14 two elements, not a difference
                d.qpos[0] + 0.5,  # 15 an offset
                -d.qvel[4],  # 16 scale by -1
            ],
            dtype=self.dtype,
        )

    def reset_model(self) -> np.ndarray:
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


def probe_env(
    directory: Path, *, dtype: type = np.float64, kind: type[ProbeEnv] = ProbeEnv
) -> ProbeEnv:
    """A reset ``kind`` (``ProbeEnv`` or a subclass) on ``PROBE_XML`` written into ``directory``
    (a MujocoEnv loads its model from a file)."""
    path = directory / "probe.xml"
    path.write_text(PROBE_XML)
    env = kind(str(path), dtype=dtype)
    env.reset(seed=0)
    return env


GOAL_XML = """
<mujoco>
  <worldbody>
    <body name="puck">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <geom type="sphere" size="0.05" mass="1"/>
      <site name="tip" pos="0.1 0 0.02"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="x" ctrlrange="-1 1"/>
    <motor joint="y" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""


class GoalEnv(MujocoEnv):
    """A goal-conditioned MujocoEnv: a ``Dict`` observation of the site's position
    (``achieved_goal``), a goal the env holds (``desired_goal``) and qpos/qvel."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 250}

    def __init__(self, xml_file: str) -> None:
        box = Box(-np.inf, np.inf, shape=(3,), dtype=np.float64)
        space = gym.spaces.Dict(
            {
                "observation": Box(-np.inf, np.inf, shape=(4,), dtype=np.float64),
                "achieved_goal": box,
                "desired_goal": box,
            }
        )
        self.goal = np.array([0.3, -0.2, 0.02])
        super().__init__(xml_file, 2, observation_space=space)

    def _get_obs(self) -> dict[str, np.ndarray]:
        d = self.data
        return {
            "observation": np.concatenate([d.qpos, d.qvel]),
            "achieved_goal": d.site_xpos[0].copy(),
            "desired_goal": self.goal.copy(),
        }

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        obs = self._get_obs()
        reward = -float(np.linalg.norm(obs["achieved_goal"] - obs["desired_goal"]))
        return obs, reward, False, False, {}

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


def goal_env(directory: Path) -> GoalEnv:
    """A reset `GoalEnv` on ``GOAL_XML`` written into ``directory``."""
    path = directory / "goal.xml"
    path.write_text(GOAL_XML)
    env = GoalEnv(str(path))
    env.reset(seed=0)
    return env


DERIVED_XML = """
<mujoco>
  <option timestep="0.01"/>
  <worldbody>
    <body name="base">
      <joint name="slide" type="slide" axis="1 0 0" range="-1 1"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
      <body name="arm" pos="0.2 0 0">
        <joint name="hinge" type="hinge" axis="0 0 1"/>
        <joint name="tilt" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="0.5"/>
        <site name="tip" pos="0.3 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="hinge"/>
  </actuator>
</mujoco>
"""


class DerivedEnv(MujocoEnv):
    """Observes quantities MuJoCo derives: the tip's Jacobian velocity times dt, the arm's Euler
    angles (intrinsic x-y-z), the tip's position in the base's frame, and a clipped distance."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_file: str) -> None:
        space = Box(-np.inf, np.inf, shape=(10,), dtype=np.float64)
        super().__init__(xml_file, 2, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        m, d = self.model, self.data
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jacp, None, 0)
        velocity = jacp @ d.qvel * self.dt
        r = d.xmat[2].reshape(3, 3)  # Rx(a)·Ry(b)·Rz(c)
        angles = [
            np.arctan2(-r[1, 2], r[2, 2]),
            np.arctan2(r[0, 2], np.hypot(r[0, 0], r[0, 1])),
            np.arctan2(-r[0, 1], r[0, 0]),
        ]
        relative = (d.site_xpos[0] - d.xpos[1]) @ d.xmat[1].reshape(3, 3)
        distance = np.clip(np.linalg.norm(d.site_xpos[0] - d.xpos[1]) / 0.5, 0.0, 1.0)
        return np.concatenate([velocity, angles, relative, [distance]])

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


def derived_env(directory: Path) -> DerivedEnv:
    """A reset `DerivedEnv` on ``DERIVED_XML`` written into ``directory``."""
    path = directory / "derived.xml"
    path.write_text(DERIVED_XML)
    env = DerivedEnv(str(path))
    env.reset(seed=0)
    return env
