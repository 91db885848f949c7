"""Envs built to defeat a fit that only coincides with the env's formula, or an attribute that
only holds the same number as the one the env reads (issue 29: "States that break
coincidences", "Env attributes by intervention").

- ``ClawEnv``: two sites slide along one axis on either side of each other, so on every
  physically consistent state the distance between them equals one's x in the other's frame
  (× −1); the env observes ``clip(distance / 0.1, 0, 1)``, as Meta-World's gripper opening.
- ``TurnEnv``: a geom turns about (1, 1, 1), so its quaternion's x, y and z are equal, its body
  shares its frame and two sign conventions agree on every physical state; the env observes
  scipy's quaternion of the geom.
- ``AliasEnv``: the goal the env reads is a view into a longer array it also holds
  (Meta-World's ``_target_pos`` and ``_last_rand_vec``), in either direction, or an equal
  copy it does not read.
- Meta-World's reach-v3 itself (the MuJoCo 3.3 venv; skipped where Meta-World is missing).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from conftest import use_package
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.introspect.observation import observation_report, rebuild
from mjinspect.introspect.report import DerivationKind, Transform

warnings.filterwarnings("ignore")

CLAW_XML = """
<mujoco>
  <option timestep="0.01"/>
  <worldbody>
    <body name="left" pos="-0.01 0 0.5">
      <joint name="open_left" type="slide" axis="1 0 0" range="-0.04 0" limited="true"/>
      <geom type="box" size="0.005 0.01 0.01" mass="0.1"/>
      <site name="left_tip"/>
    </body>
    <body name="right" pos="0.01 0 0.5">
      <joint name="open_right" type="slide" axis="1 0 0" range="0 0.04" limited="true"/>
      <geom type="box" size="0.005 0.01 0.01" mass="0.1"/>
      <site name="right_tip"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="open_left" ctrlrange="-1 1"/>
    <motor joint="open_right" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""


class ClawEnv(MujocoEnv):
    """Observes qpos and the claws' opening, ``clip(‖right_tip − left_tip‖ / 0.1, 0, 1)``: in
    [0.2, 1] on every physical state, where it is also ``−10 ×`` left_tip's x in right_tip's
    frame (the sites never cross and never turn)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_file: str) -> None:
        space = Box(-np.inf, np.inf, shape=(3,), dtype=np.float64)
        super().__init__(xml_file, 2, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        d = self.data
        opening = np.linalg.norm(d.site("right_tip").xpos - d.site("left_tip").xpos)
        return np.concatenate([d.qpos, [np.clip(opening / 0.1, 0.0, 1.0)]])

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


def _write(directory: Path, name: str, xml: str) -> str:
    path = directory / name
    path.write_text(xml)
    return str(path)


def test_a_norm_equal_to_a_component_on_the_manifold_is_told_apart(tmp_path):
    env = ClawEnv(_write(tmp_path, "claw.xml", CLAW_XML))
    env.reset(seed=0)
    report = observation_report(env, states=20)
    assert report.unattributed == 0 and report.verification.ok
    row = report.rows[2]
    d = row.derivation
    assert row.transform == Transform.DERIVED and d is not None and row.derivation_minus is None
    assert d.kind == DerivationKind.DISTANCE
    assert {d.label, d.ref_label} == {"left_tip", "right_tip"}
    assert (d.obj_type, d.ref_type) == ("site", "site")
    assert row.scale == 10.0 and row.clip == (0.0, 1.0) and row.unit == "unitless (÷ 0.1 m)"
    # the rival that coincided on physical states is named, and what refuted it
    assert row.note is not None
    assert "not x of site left_tip in the frame of site right_tip × -10" in row.note
    assert "alone separated them" in row.note and "clipped to [0, 1]" in row.note

    # the row rebuilds the env's value where the rival does not: one site moved alone, past the
    # clip bound and back inside it
    model, data = env.unwrapped.model, env.unwrapped.data
    right = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "right_tip")
    for shift, expected in (((0.0, 0.03, 0.0), None), ((0.5, 0.0, 0.0), 1.0)):
        mujoco.mj_forward(model, data)
        data.site_xpos[right] += shift
        obs = env.unwrapped._get_obs()
        if expected is not None:
            assert obs[2] == expected
        assert rebuild(report.rows, data)[2] == pytest.approx(obs[2], rel=1e-12)


TURN_XML = """
<mujoco>
  <option timestep="0.01"/>
  <worldbody>
    <body name="lid" pos="0 0 0.5">
      <joint name="turn" type="hinge" axis="1 1 1" range="0 1.5" limited="true"/>
      <geom name="lid_geom" type="box" size="0.05 0.04 0.01" mass="0.1"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="turn" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""


class TurnEnv(MujocoEnv):
    """Observes the geom's quaternion as scipy gives it (x, y, z, w), as Meta-World does. The
    hinge turns about (1, 1, 1) by at most 1.5 rad, so on every physical state qx = qy = qz, the
    body's frame is the geom's, and MuJoCo's (w, x, y, z) convention picks the same sign."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_file: str) -> None:
        self._rotation = pytest.importorskip("scipy.spatial.transform").Rotation
        space = Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        super().__init__(xml_file, 2, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        mat = self.data.geom("lid_geom").xmat.reshape(3, 3)
        return self._rotation.from_matrix(mat).as_quat()

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


def test_rotating_one_frame_alone_names_the_frame_component_and_convention(tmp_path):
    env = TurnEnv(_write(tmp_path, "turn.xml", TURN_XML))
    env.reset(seed=0)
    report = observation_report(env, states=20)
    assert report.unattributed == 0 and report.verification.ok
    found = [(r.derivation.kind, r.derivation.obj_type, r.derivation.label) for r in report.rows]
    assert found == [(DerivationKind.QUATERNION, "geom", "lid_geom")] * 4
    assert [(r.derivation.axes, r.derivation.component) for r in report.rows] == [
        ("xyzw", k) for k in range(4)
    ]
    # the body's frame was the geom's (and qy qx's twin) until one was turned alone
    assert "not qy (xyzw) of body lid (rotating body lid alone separated them)" in (
        report.rows[1].note or ""
    )


ALIAS_XML = """
<mujoco>
  <option timestep="0.01"/>
  <worldbody>
    <body name="ball" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0"/>
      <geom type="sphere" size="0.05" mass="0.1"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="x" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""


class AliasEnv(MujocoEnv):
    """Observes qpos and a 3-number goal held in two places with equal numbers.

    ``how``: ``"view"`` reads ``self._target_pos``, a view into ``self._rand_vec`` (listed
    first); ``"base"`` reads ``self._rand_vec[3:]``, whose view ``self._target_pos`` is listed
    first; ``"copy"`` reads ``self.goal``, an equal copy ``self.spare`` listed first.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_file: str, how: str) -> None:
        self.how = how
        if how == "copy":
            self.spare = np.array([0.3, -0.2, 0.05])
            self.goal = self.spare.copy()
        else:
            if how == "base":
                self._target_pos = np.zeros(3)  # listed before _rand_vec
            self._rand_vec = np.array([0.1, 0.2, 0.0, 0.3, -0.2, 0.05])
            self._target_pos = self._rand_vec[3:]
        space = Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        super().__init__(xml_file, 2, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        if self.how == "copy":
            goal = self.goal
        elif self.how == "base":
            goal = self._rand_vec[3:]
        else:
            goal = self._target_pos
        return np.concatenate([self.data.qpos, goal])

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


@pytest.mark.parametrize(
    ("how", "read", "rival"),
    [
        ("view", "_target_pos", "_rand_vec"),
        ("base", "_rand_vec", "_target_pos"),
        ("copy", "goal", None),
    ],
)
def test_the_attribute_the_code_reads_is_named(tmp_path, how, read, rival):
    env = AliasEnv(_write(tmp_path, "alias.xml", ALIAS_XML), how)
    env.reset(seed=0)
    u = env.unwrapped
    if rival is not None:  # the weak check's trap: one array, two names, the unread one first
        assert np.shares_memory(u._target_pos, u._rand_vec)
        assert list(vars(u)).index(rival) < list(vars(u)).index(read)
    report = observation_report(env, states=10)
    goal = report.rows[1:]
    assert [r.transform for r in goal] == [Transform.ATTRIBUTE] * 3
    offset = 3 if read == "_rand_vec" else 0
    assert [r.source for r in goal] == [f"{read}[{offset + k}]" for k in range(3)]
    if rival is None:
        assert all(r.note is None or "spare" not in r.note for r in goal)
    else:
        assert all(r.note is not None and f"only replacing {read}" in r.note for r in goal)
        assert all(rival in r.note for r in goal)
    assert report.verification.ok


# --------------------------------------------------------------------------- Meta-World, live


@pytest.fixture(scope="module")
def reach():
    use_package("metaworld")  # registers Meta-World/MT1 for this module, or skips
    env = gym.make("Meta-World/MT1", env_name="reach-v3", seed=0)
    env.reset(seed=0)
    return env, observation_report(env)


def test_meta_world_gripper_opening_is_a_clipped_distance(reach):
    _, report = reach
    row = report.rows[3]
    d = row.derivation
    assert row.transform == Transform.DERIVED and d is not None
    assert d.kind == DerivationKind.DISTANCE and row.derivation_minus is None
    assert {d.label, d.ref_label} == {"rightclaw", "leftclaw"}
    assert (d.obj_type, d.ref_type) == ("body", "body")
    assert row.scale == 10.0 and row.clip == (0.0, 1.0) and row.unit == "unitless (÷ 0.1 m)"


def test_meta_world_goal_names_the_attribute_its_code_reads(reach):
    env, report = reach
    goal = report.rows[36:39]
    assert [r.source for r in goal] == [f"_target_pos[{k}]" for k in range(3)]
    u = env.unwrapped
    # the trap is real: _last_rand_vec holds the same numbers in the same memory ...
    assert np.shares_memory(u._target_pos, u._last_rand_vec)
    np.testing.assert_array_equal(u._last_rand_vec[3:], u._target_pos)
    # ... but the observation does not follow it once it is bound to another array
    before = u._get_obs()[36:39].copy()
    original = u._last_rand_vec
    try:
        u._last_rand_vec = original + 1.0
        np.testing.assert_array_equal(u._get_obs()[36:39], before)
    finally:
        u._last_rand_vec = original
    assert all("_last_rand_vec" in r.note for r in goal)


def test_self_reads_lists_what_the_observation_code_loads(tmp_path):
    from mjinspect.introspect.source import self_reads

    path = _write(tmp_path, "alias.xml", ALIAS_XML)
    view, base = AliasEnv(path, "view"), AliasEnv(path, "base")
    assert {"_target_pos", "data", "how"} <= self_reads(view)
    assert "_rand_vec" in self_reads(base)
    # the names come from the code, not from the instance: both branches are read
    assert self_reads(view) == self_reads(base)
