"""Units from the derivation and names that follow the sign (`introspect.observation.units`).

Each custom env is built to defeat one weak check:

- a velocity × dt labelled with the velocity's unit (it is a displacement per step);
- a difference named in the order the fit happened to find it (``a − b`` with a negative scale,
  whose value is ``b − a``);
- a length divided by a constant called unitless because the constant equals the distance in
  the reset state (only a distance fixed by the model makes a unit vector).

Then the live envs the issue names: FetchPush-v4 (the MuJoCo 3.3 venv; skipped elsewhere) and
AdroitHandPen-v1.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.columns import column_names
from mjinspect.introspect.observation import observation_report
from mjinspect.introspect.observation.units import finalize, scaled_unit, step_durations
from mjinspect.render.explain import explain
from tests.conftest import use_package

UNITS_XML = """
<mujoco>
  <option timestep="0.005"/>
  <worldbody>
    <body name="cart">
      <joint name="slide" type="slide" axis="1 0 0" range="-1 1"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
      <site name="low" pos="0 0 -0.05"/>
      <site name="high" pos="0 0 0.15"/>
      <body name="arm" pos="0.2 0 0">
        <joint name="hinge" type="hinge" axis="0 0 1"/>
        <joint name="tilt" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="0.5"/>
        <site name="tip" pos="0.3 0 0"/>
      </body>
    </body>
    <body name="puck" pos="1 0 0">
      <joint name="px" type="slide" axis="1 0 0"/>
      <joint name="py" type="slide" axis="0 1 0"/>
      <joint name="pz" type="slide" axis="0 0 1"/>
      <geom type="sphere" size="0.05" mass="0.2"/>
      <site name="puck" pos="0 0 0"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="hinge"/>
  </actuator>
</mujoco>
"""
# sites: 0 low, 1 high (both on cart, 0.2 m apart), 2 tip (on arm), 3 puck
_RIGID = 0.2
_TIP_TO_CART = 0.5  # |tip − cart origin| in the reset state (0.2 + 0.3), not fixed: a hinge


def _site_velocity(model, data, site: int) -> np.ndarray:
    """(angular, linear) world velocity of a site: its Jacobian times qvel."""
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, site)
    return np.concatenate([jacr @ data.qvel, jacp @ data.qvel])


class UnitsEnv(MujocoEnv):
    """obs[0:3] the tip's linear velocity × dt, obs[3] its angular z × dt, obs[4] the slide's
    qvel × dt; obs[5:8] dt × (v_puck − v_tip), which the fit first finds as
    −dt × (v_tip − v_puck); obs[8] 3 × (qvel[px] − qvel[slide]) (fitted as −3 × (slide − px));
    obs[9:12] (high − low) / 0.2 m (two sites of one body: a unit vector); obs[12:15] (tip −
    cart) / 0.5 m (0.5 m only in the reset state: a ratio); obs[15] 2·qvel[py] − 3·qvel[slide],
    whose terms the fit lists slide first."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_file: str) -> None:
        space = Box(-np.inf, np.inf, shape=(16,), dtype=np.float64)
        super().__init__(xml_file, 4, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        m, d = self.model, self.data
        tip, puck = _site_velocity(m, d, 2), _site_velocity(m, d, 3)
        return np.concatenate(
            [
                tip[3:] * self.dt,
                [tip[2] * self.dt, d.qvel[0] * self.dt],
                (puck[3:] - tip[3:]) * self.dt,
                [3.0 * (d.qvel[3] - d.qvel[0])],
                (d.site_xpos[1] - d.site_xpos[0]) / _RIGID,
                (d.site_xpos[2] - d.xpos[1]) / _TIP_TO_CART,
                [2.0 * d.qvel[4] - 3.0 * d.qvel[0]],
            ]
        )

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


@pytest.fixture(scope="module")
def units_report(tmp_path_factory):
    path = Path(tmp_path_factory.mktemp("units")) / "units.xml"
    path.write_text(UNITS_XML)
    env = UnitsEnv(str(path))
    env.reset(seed=0)
    report = observation_report(env, states=20)
    assert report.verification.ok and report.unattributed == 0
    return env, report


def test_a_velocity_times_the_step_is_per_step(units_report):
    env, report = units_report
    assert env.dt == 0.02  # 4 × 0.005: what the env multiplies by
    rows = report.rows
    assert [r.scale for r in rows[:5]] == [0.02] * 5
    assert [r.unit for r in rows[:5]] == ["m/step"] * 3 + ["rad/step", "m/step"]
    assert [r.transform for r in rows[:5]] == ["derived"] * 4 + ["scale"]
    assert explain(rows[4]).endswith("joint slide, m/step")


def test_a_reversed_difference_is_named_in_the_order_of_its_value(units_report):
    env, report = units_report
    rows, names = report.rows, column_names(report.rows)
    for r in rows[5:8]:
        assert (r.derivation.label, r.derivation_minus.label, r.scale) == ("puck", "tip", 0.02)
        assert r.entity == "puck" and r.unit == "m/step"
    assert names[5:8] == ("vel.puck-tip.lin_x", "vel.puck-tip.lin_y", "vel.puck-tip.lin_z")
    # the value is what the name says: puck minus tip, on a state away from the reset one
    m, d = env.unwrapped.model, env.unwrapped.data
    d.qvel[:] = [0.3, -1.1, 0.7, 0.4, -0.9, 0.6]
    mujoco.mj_forward(m, d)
    want = (_site_velocity(m, d, 3) - _site_velocity(m, d, 2))[3:] * 0.02
    np.testing.assert_allclose(env.unwrapped._get_obs()[5:8], want, atol=1e-12)
    assert np.abs(want).max() > 1e-3
    element = rows[8]
    assert (element.field, element.entity, element.minus.entity) == ("qvel", "px", "slide")
    assert element.scale == 3.0 and names[8] == "qvel.px-slide"
    assert element.unit == "unitless (÷ 0.33333333 m/s)"
    assert explain(element).startswith("obs[8] = 3 · (qvel[3] − qvel[0])")


def test_only_a_distance_the_model_fixes_makes_a_unit_vector(units_report):
    _, report = units_report
    rows = report.rows
    for r in rows[9:12]:  # two sites of the cart, 0.2 m apart whatever the state
        assert (r.transform, r.entity, r.minus.entity) == ("difference", "high", "low")
        assert r.scale == 5.0 and r.unit == "unitless"
    for r in rows[12:15]:  # 0.5 m apart at reset only: the hinge moves the tip
        assert r.scale == 2.0 and r.unit == "unitless (÷ 0.5 m)"


def test_a_linear_difference_puts_its_positive_term_first(units_report):
    _, report = units_report
    row = report.rows[15]
    assert row.transform == "linear"
    assert [(t.entity, round(t.weight, 9)) for t in row.terms] == [("py", 2.0), ("slide", -3.0)]
    assert column_names(report.rows)[15] == "qvel.py-slide"
    assert row.unit == "m/s"  # a weighted sum of two velocities


def test_finalizing_again_changes_nothing(units_report):
    env, report = units_report
    model = env.unwrapped.model
    assert finalize(report.rows, model, step_durations(env, model)) == report.rows


class StackedEnv(UnitsEnv):
    """Meta-World's way: the observation ends with the previous read's first part, so the
    copies read nothing in MjData and their unit is only their source's."""

    def __init__(self, xml_file: str) -> None:
        self._previous = None
        super().__init__(xml_file)
        self.observation_space = Box(-np.inf, np.inf, shape=(32,), dtype=np.float64)

    def _get_obs(self) -> np.ndarray:
        now = super()._get_obs()
        previous = now if self._previous is None else self._previous
        self._previous = now
        return np.concatenate([now, previous])


def test_a_previous_steps_value_has_its_sources_unit(tmp_path):
    path = tmp_path / "units.xml"
    path.write_text(UNITS_XML)
    env = StackedEnv(str(path))
    env.reset(seed=0)
    report = observation_report(env, states=20)
    rows = report.rows
    assert [r.transform for r in rows[16:]] == ["previous"] * 16
    assert [r.unit for r in rows[16:]] == [r.unit for r in rows[:16]]
    assert rows[16].unit == "m/step" and rows[25].unit == "unitless"


@pytest.mark.parametrize(
    ("unit", "scale", "steps", "length", "expected"),
    [
        ("m/s", None, (0.04,), None, "m/s"),
        ("m/s", 0.04, (0.04,), None, "m/step"),
        ("rad/s", -0.04, (0.04,), None, "rad/step"),  # the sign is the name's, not the unit's
        ("m/s²", 0.04, (0.04,), None, "m/s/step"),
        ("m", 0.04, (0.04,), None, "m·s"),
        ("m/s", 0.04, (0.02,), None, "unitless (÷ 25 m/s)"),  # not this env's step
        ("m", 10.0, (), None, "unitless (÷ 0.1 m)"),
        ("m", -10.0, (), None, "unitless (÷ 0.1 m)"),
        ("m", 5.0, (), 0.2, "unitless"),  # over the fixed distance of two rigid points
        ("m", 5.0, (), 0.25, "unitless (÷ 0.2 m)"),
        ("unitless", 2.68, (), None, "unitless"),
        ("-", 3.0, (0.04,), None, "-"),
    ],
)
def test_the_unit_of_a_scaled_quantity(unit, scale, steps, length, expected):
    assert scaled_unit(unit, scale, steps, length) == expected


def test_the_step_is_the_envs_own(units_report):
    env, _ = units_report
    model = env.unwrapped.model
    assert step_durations(env, model) == (0.02,)
    assert step_durations(env, model, measured=0.02) == (0.02,)
    assert step_durations(env, model, measured=0.04) == (0.02, 0.04)


# --------------------------------------------------------------------------- live envs


def _make(env_id: str) -> gym.Env:
    use_package("gymnasium_robotics")
    try:
        env = gym.make(env_id)
    except Exception as exc:  # noqa: BLE001 - Fetch builds on mujoco 3.3 only
        pytest.skip(f"{env_id} does not build here: {exc}")
    env.reset(seed=0)
    return env


def test_fetch_push_velocities_are_per_step_and_named_by_their_sign():
    env = _make("FetchPush-v4")
    report = observation_report(env, states=20)
    rows = [r for r in report.rows if r.key == "observation"]
    names = [
        n
        for n, r in zip(column_names(report.rows), report.rows, strict=True)
        if r.key == "observation"
    ]
    dt = env.unwrapped.dt
    assert dt == pytest.approx(0.04)
    assert [r.unit for r in rows[14:25]] == ["m/step"] * 3 + ["rad/step"] * 3 + ["m/step"] * 5
    assert all(r.scale == pytest.approx(dt) for r in rows[14:25])
    assert names[14:17] == [f"observation.vel.object0-robot0:grip.lin_{c}" for c in "xyz"]
    # its value is the object's velocity minus the gripper's, × dt (Fetch's _get_obs)
    m, d = env.unwrapped.model, env.unwrapped.data
    obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "object0")
    grip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "robot0:grip")
    for _ in range(5):
        env.step(env.action_space.sample())
    want = (_site_velocity(m, d, obj) - _site_velocity(m, d, grip))[3:] * dt
    got = env.unwrapped._get_obs()["observation"][14:17]
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_adroit_pen_orientations_are_unitless():
    env = _make("AdroitHandPen-v1")
    report = observation_report(env, states=20)
    rows = report.rows
    m = env.unwrapped.model
    for r in rows[33:39]:  # (top − bottom) / pen length, of the pen and of the target
        assert r.transform == "difference" and r.unit == "unitless"
        top, bottom = (
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n) for n in (r.entity, r.minus.entity)
        )
        assert m.site_bodyid[top] == m.site_bodyid[bottom]
        length = np.linalg.norm(m.site_pos[top] - m.site_pos[bottom])
        assert r.scale == pytest.approx(1 / length, rel=1e-9)
    assert [r.unit for r in rows[39:42]] == ["m"] * 3  # the pen's position less the ball's
    assert [(r.transform, r.unit) for r in rows[42:45]] == [("linear", "unitless")] * 3
    assert [r.unit for r in rows[24:27]] == ["m"] * 3
