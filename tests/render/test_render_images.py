"""Tests of mjinspect.render.images: stills, animations and their files, on tiny models.

Pictures are kept small (48×36 stills, 32×24 frames); what they show is checked against MuJoCo's
own numbers (geom bounds, camera count, simulated time), the pixels only for being a real picture.
"""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from PIL import Image

from mjinspect.introspect.targets import load
from mjinspect.render.images import (
    ImageSettings,
    animation_framing,
    env_stepper,
    follow,
    frame_stride,
    framed_free_camera,
    framing,
    model_stepper,
    png_bytes,
    render_animation,
    render_stills,
    subject_framing,
    webp_bytes,
    webp_still_bytes,
)

PICTURES = """<mujoco model="pictures">
  <option timestep="0.002"/>
  <visual><global offwidth="32" offheight="24"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom type="plane" size="2 2 0.1" rgba=".8 .8 .8 1"/>
    <camera name="top" pos="0 0 4"/>
    <body name="ball" pos="0 0 1">
      <geom type="sphere" size="0.2" rgba="1 0 0 1"/>
      <camera pos="1 0 0" xyaxes="0 1 0 0 0 1"/>
    </body>
    <body name="arm" pos="0.5 0 0.5">
      <joint name="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.05" rgba="0 0 1 1"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" ctrlrange="-0.5 0.2"/><motor joint="hinge"/></actuator>
</mujoco>"""

SMALL = ImageSettings(still_width=48, still_height=36, anim_width=32, anim_height=24, frames=3)


@pytest.fixture
def model():
    return mujoco.MjModel.from_xml_string(PICTURES)


def test_stills_of_the_free_camera_and_each_model_camera(model):
    data = mujoco.MjData(model)
    shadow = int(model.vis.quality.shadowsize)
    stills = render_stills(model, data, SMALL)
    assert [s.key for s in stills] == ["free", *(f"camera-{i}" for i in range(model.ncam))]
    assert [s.title for s in stills] == ["free camera", "top", "camera 1 (in ball)"]
    for s in stills:
        assert s.pixels.shape == (36, 48, 3) and s.pixels.dtype == np.uint8
        assert len(np.unique(s.pixels.reshape(-1, 3), axis=0)) > 10  # a picture, not a blank
    assert not np.array_equal(stills[0].pixels, stills[1].pixels)
    # the offscreen buffer grew to the picture; the model's shadow setting is restored
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (48, 36)
    assert model.vis.quality.shadowsize == shadow


@pytest.mark.parametrize(
    ("xml", "centre", "radius"),
    [
        # the world's geoms, the plane and a transparent geom are left out: the ball alone
        (
            "<geom type='plane' size='2 2 .1'/><geom pos='5 5 5' size='.3'/>"
            "<body pos='0 0 1'><geom size='0.1'/></body>"
            "<body pos='3 0 1'><geom size='0.5' rgba='1 1 1 0'/></body>",
            (0, 0, 1),
            0.1 * math.sqrt(3),  # half the diagonal of the ball's bounding cube
        ),
        # only world geoms: those, still without the plane
        (
            "<geom type='plane' size='2 2 .1'/><geom pos='1 0 0' size='.5'/>",
            (1, 0, 0),
            0.5 * math.sqrt(3),
        ),
    ],
)
def test_framing_bounds_the_visible_geoms_of_the_bodies(xml, centre, radius):
    model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{xml}</worldbody></mujoco>")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    got_centre, got_radius = framing(model, data)
    np.testing.assert_allclose(got_centre, centre, atol=1e-9)
    assert got_radius == pytest.approx(radius)


def test_framing_of_a_plane_alone_is_the_models_own_extent():
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><geom type='plane' size='2 2 .1'/></worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    centre, radius = framing(model, data)
    np.testing.assert_array_equal(centre, model.stat.center)
    assert radius == model.stat.extent


def test_the_free_camera_fits_the_framed_sphere_in_the_field_of_view(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    centre, radius = framing(model, data)
    cam = framed_free_camera(model, data, margin=1.5)
    np.testing.assert_allclose(cam.lookat, centre)
    fovy = math.radians(model.vis.global_.fovy)
    assert cam.distance == pytest.approx(1.5 * radius / math.sin(fovy / 2))
    assert cam.type == mujoco.mjtCamera.mjCAMERA_FREE


@pytest.mark.parametrize(
    ("dt", "fps", "stride"), [(0.05, 20, 1), (0.008, 20, 6), (0.002, 20, 25), (1.0, 20, 1)]
)
def test_frame_stride(dt, fps, stride):
    assert frame_stride(dt, fps) == stride


def test_an_animation_covers_the_simulated_time_it_says(model):
    data = mujoco.MjData(model)
    samples = int(model.vis.quality.offsamples)
    settings = ImageSettings(anim_width=32, anim_height=24, frames=3, fps=50)
    step = model_stepper(model, data, np.random.default_rng(0), substeps=2)
    anim = render_animation(model, data, step, dt=2 * model.opt.timestep, settings=settings)
    assert anim.stride == frame_stride(0.004, 50) == 5
    assert len(anim.frames) == 3 and all(f.shape == (24, 32, 3) for f in anim.frames)
    assert data.time == pytest.approx((3 - 1) * 5 * 2 * model.opt.timestep)
    assert anim.seconds == pytest.approx(data.time) and anim.frame_ms == 20
    assert anim.resets == 0 and model.vis.quality.offsamples == samples


def test_the_model_stepper_draws_controls_within_ctrlrange(model):
    data = mujoco.MjData(model)
    step = model_stepper(model, data, np.random.default_rng(1), substeps=3)
    seen = []
    for _ in range(50):
        assert step() is False
        seen.append(data.ctrl.copy())
    seen = np.array(seen)
    assert seen[:, 0].min() >= -0.5 and seen[:, 0].max() <= 0.2  # its ctrlrange
    assert seen[:, 1].min() >= -1 and seen[:, 1].max() <= 1 and seen[:, 1].min() < -0.5
    assert data.time == pytest.approx(50 * 3 * model.opt.timestep)


def test_the_env_stepper_plays_uniform_actions_and_resets():
    loaded = load("InvertedPendulum-v5")
    env = loaded.env
    env.reset(seed=0)
    step = env_stepper(env, np.random.default_rng(0))
    resets = sum(step() for _ in range(200))
    assert resets >= 1  # a random policy drops the pole within 200 steps
    low, high = env.action_space.low, env.action_space.high
    assert np.all(loaded.data.ctrl >= low) and np.all(loaded.data.ctrl <= high)
    expected = np.random.default_rng(0).uniform(low.astype(float), high.astype(float))
    env.reset(seed=0)
    env_stepper(env, np.random.default_rng(0))()
    np.testing.assert_allclose(loaded.data.ctrl, expected.astype(env.action_space.dtype))
    loaded.close()


def test_png_and_animated_webp_files():
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 256, (24, 32, 3), dtype=np.uint8) for _ in range(3)]
    png = Image.open(io.BytesIO(png_bytes(frames[0])))
    assert png.format == "PNG" and png.size == (32, 24)
    np.testing.assert_array_equal(np.asarray(png), frames[0])
    assert Image.open(io.BytesIO(png_bytes(frames[0], width=16))).size == (16, 12)
    webp = Image.open(io.BytesIO(webp_bytes(frames, frame_ms=40, quality=50)))
    assert webp.format == "WEBP" and webp.n_frames == 3 and webp.size == (32, 24)
    webp.seek(2)
    webp.load()
    assert (webp.info["timestamp"], webp.info["duration"], webp.info["loop"]) == (80, 40, 0)


def test_webp_stills_and_thumbnails():
    pixels = np.zeros((36, 48, 3), dtype=np.uint8)
    pixels[:, 24:] = (200, 40, 10)
    still = Image.open(io.BytesIO(webp_still_bytes(pixels, quality=90)))
    assert still.format == "WEBP" and still.size == (48, 36)
    got = np.asarray(still.convert("RGB"), dtype=int)
    assert np.abs(got[5:-5, 30:] - (200, 40, 10)).max() < 12  # lossy, but the same colour
    thumb = Image.open(io.BytesIO(webp_still_bytes(pixels, quality=90, width=24)))
    assert thumb.size == (24, 18)
    assert len(webp_still_bytes(pixels, quality=90)) < len(png_bytes(pixels))


# --------------------------------------------------------------------------- what is framed

# A table welded to the world, a two-link arm on it, a goal marker that moves (a free joint)
# but collides with nothing, far away, and a ball the arm can push.
WORKSHOP = """<mujoco>
  <worldbody>
    <geom type="plane" size="5 5 .1"/>
    <body name="table" pos="0 0 0.4"><geom type="box" size="1 1 0.4"/></body>
    <body name="base" pos="0 0 0.85">
      <geom type="cylinder" size="0.05 0.05" contype="0" conaffinity="0"/>
      <body name="link" pos="0 0 0.05">
        <joint type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" contype="0" conaffinity="0"/>
        <body name="finger" pos="0.3 0 0">
          <joint type="hinge" axis="0 1 0"/>
          <geom name="tip" type="sphere" size="0.02"/>
        </body>
      </body>
    </body>
    <body name="ball" pos="0.2 0.2 0.83"><freejoint/><geom type="sphere" size="0.03"/></body>
    <body name="goal" pos="3 3 0.5"><freejoint/>
      <geom type="sphere" size="0.05" contype="0" conaffinity="0" rgba="0 1 0 1"/>
    </body>
  </worldbody>
</mujoco>"""


def _forwarded(xml: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_the_moving_framing_holds_the_arm_and_the_ball_not_the_table_or_the_marker():
    model, data = _forwarded(WORKSHOP)
    centre, radius = framing(model, data, moving=True)
    # the link (whose own geoms collide with nothing: its tree's fingertip does) and the ball:
    # not the fixed base (y ±0.05): x from the link's start (-0.02) to the tip (0.32), y from
    # the link (-0.02) to the ball (0.23), z from the ball (0.80) to the tip (0.92)
    lo, hi = np.array([-0.02, -0.02, 0.80]), np.array([0.32, 0.23, 0.92])
    np.testing.assert_allclose(centre, (lo + hi) / 2, atol=1e-6)
    assert radius == pytest.approx(np.linalg.norm(hi - lo) / 2)
    scene_centre, scene_radius = framing(model, data)
    # the table, 2 × 2 × 0.8 m, and what stands on it; not the goal 3 m away: it is a marker
    np.testing.assert_allclose(scene_centre, (0, 0, 0.46), atol=1e-6)
    assert scene_radius == pytest.approx(np.linalg.norm([2, 2, 0.92]) / 2)
    assert subject_framing(model, data)[1] == radius
    assert animation_framing(model, data)[1] == pytest.approx(max(radius, 0.25 * scene_radius))


def test_a_point_mass_in_a_maze_is_framed_with_its_maze():
    walls = "".join(
        f"<body pos='{x} {y} 0.5'><geom type='box' size='0.5 0.5 0.5'/></body>"
        for x in (-4, 4)
        for y in (-4, 0, 4)
    )
    ball = "<body pos='0 0 0.1'><joint type='slide' axis='1 0 0'/><geom size='0.1'/></body>"
    model, data = _forwarded(f"<mujoco><worldbody>{walls}{ball}</worldbody></mujoco>")
    ball_radius = framing(model, data, moving=True)[1]
    maze = framing(model, data)
    assert ball_radius == pytest.approx(0.1 * math.sqrt(3))
    assert subject_framing(model, data)[1] == maze[1] > 5  # the maze is the task
    # the animation keeps a quarter of the maze's radius around the ball
    assert animation_framing(model, data)[1] == pytest.approx(0.25 * maze[1])


@pytest.mark.parametrize(
    ("target", "expected"),
    [
        ((0.1, 0.0, 0.0), (0.0, 0.0, 0.0)),  # within the dead zone: the camera keeps still
        ((1.0, 0.0, 0.0), (0.8, 0.0, 0.0)),  # beyond: moved until the target is at its edge
        ((0.0, -3.0, 4.0), (0.0, -2.88, 3.84)),
    ],
)
def test_the_camera_follows_out_of_a_dead_zone(target, expected):
    got = follow(np.zeros(3), np.array(target), 0.2)
    np.testing.assert_allclose(got, expected)
    assert np.linalg.norm(np.array(target) - got) <= 0.2 + 1e-12


def test_an_animation_draws_the_model_an_env_compiled_at_its_reset(model):
    # dm_control's composer tasks compile a new model at each reset: `physics` hands it over
    data = mujoco.MjData(model)
    other = mujoco.MjModel.from_xml_string(PICTURES.replace('rgba="1 0 0 1"', 'rgba="0 1 0 1"'))
    other_data = mujoco.MjData(other)
    mujoco.mj_forward(other, other_data)  # as an env's reset leaves it
    calls = []

    def step() -> bool:
        calls.append(1)
        return len(calls) == 2  # the second step ends the episode

    settings = ImageSettings(anim_width=32, anim_height=24, frames=3, fps=500)
    anim = render_animation(
        model,
        data,
        step,
        dt=model.opt.timestep,
        settings=settings,
        physics=lambda: (other, other_data),
    )
    assert anim.resets == 1 and len(calls) == 2
    first, _, last = (f.astype(int) for f in anim.frames)
    # the ball was red, and is drawn green after the reset: more green, less red
    assert last[..., 1].sum() > first[..., 1].sum() and last[..., 0].sum() < first[..., 0].sum()


class _Discrete(__import__("gymnasium").Env):
    """A Discrete-action env that ends its episode at every third step."""

    def __init__(self):
        import gymnasium as gym

        self.action_space = gym.spaces.Discrete(4)
        self.observation_space = gym.spaces.Box(-1, 1, (1,))
        self.actions, self.resets, self.t = [], 0, 0

    def reset(self, *, seed=None, options=None):
        self.resets += 1
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.actions.append(int(action))
        self.t += 1
        return np.zeros(1, np.float32), 0.0, False, self.t == 3, {}


def test_the_env_stepper_samples_any_action_space_reproducibly():
    runs = []
    for _ in range(2):
        env = _Discrete()
        step = env_stepper(env, np.random.default_rng(3))
        ended = [step() for _ in range(9)]
        assert ended == [False, False, True] * 3 and env.resets == 3
        runs.append(env.actions)
    assert runs[0] == runs[1] and len(set(runs[0])) > 1
    assert all(0 <= a < 4 for a in runs[0])


def test_ensure_gl_backend_only_defaults_the_variable(monkeypatch):
    from mjinspect.render.images import ensure_gl_backend

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    ensure_gl_backend()
    assert os.environ["MUJOCO_GL"] == "egl"
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    ensure_gl_backend()
    assert os.environ["MUJOCO_GL"] == "osmesa"


def test_importing_the_picture_modules_sets_no_gl_backend():
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = "import os, mjinspect.render.images, mjinspect.render.glb; print(os.environ.get('MUJOCO_GL'))"
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "None"
