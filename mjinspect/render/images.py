"""Pictures and rollout animations of a model, rendered offscreen with ``mujoco.Renderer``.

Rendering needs an OpenGL context without a display: set ``MUJOCO_GL=egl`` (Mesa's EGL works on
the CPU; OSMesa does not) before ``mujoco`` is first imported — mujoco picks its GL backend at
import. ``mjinspect site build`` sets it (`ensure_gl_backend`) when the variable is unset; this
module has no import-time side effects.

What is drawn:

* **stills** of the reset state (``mj_forward`` after the env's seeded reset, or after
  ``mj_resetData`` for a model file): one per camera of the model, plus a free camera
  (``mjv_defaultFreeCamera``) re-aimed to frame the bodies that are not the world body, since the
  default one frames the whole model extent (a 40 m floor plane makes the robot a dot);
* an **animation**: ``frames`` pictures of a rollout under a uniform random policy drawn from
  ``numpy.random.default_rng(seed)`` (one action per env step, reset when an episode ends), taken
  every ``stride`` env steps so the clip plays at about real time; the free camera follows the
  model's centre of mass.

Quality: stills use the model's own visual settings (shadows, reflections, multisampling), with a
shadow map of at most 2048 pixels; animation frames are drawn without reflections or multisampling
and with a shadow map of at most 512 pixels, which is 3–5× faster with llvmpipe and looks almost the
same at that size. On one machine (same Mesa, same mujoco) the pixels are identical run to run;
across machines they may differ in the last bits, so the site's ``--check`` compares hashes of what
the pictures are made from, not pixel bytes.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mjinspect.naming import Labels


def ensure_gl_backend() -> None:
    """Default ``MUJOCO_GL`` to ``egl``; it takes effect only before mujoco is first imported
    (in this process, or in the worker processes it spawns later)."""
    os.environ.setdefault("MUJOCO_GL", "egl")


@dataclass(frozen=True)
class ImageSettings:
    """What pictures to draw and how large.

    Every field takes part in the hash that decides whether cached pictures are current.
    """

    still_width: int = 480
    """Width of each still picture, pixels."""
    still_height: int = 360
    """Height of each still picture, pixels."""
    thumb_width: int = 160
    """Width of the thumbnail (the free-camera still, scaled down), pixels."""
    anim_width: int = 320
    """Width of the animation, pixels."""
    anim_height: int = 240
    """Height of the animation, pixels."""
    frames: int = 60
    """Pictures in the animation."""
    fps: float = 20.0
    """Aimed-at real-time frame rate; sets how many env steps lie between frames."""
    seed: int = 0
    """Seed of the random policy (and of the env reset) for the stills and the animation."""
    quality: int = 70
    """WebP quality of the animation (0-100)."""


@dataclass(frozen=True)
class Still:
    """One still picture."""

    key: str  # file-name stem: "free", "camera-0" …
    title: str  # "free camera", or the camera's label
    pixels: np.ndarray  # (height x width x 3) uint8


@dataclass(frozen=True)
class Animation:
    """A rollout as frames and the time each frame stands for."""

    frames: tuple[np.ndarray, ...]  # each (height x width x 3) uint8
    frame_ms: int  # display time of a frame
    stride: int  # env (or mj_step) steps between frames
    seconds: float  # simulated time the clip covers
    resets: int  # episodes that ended (and were reset) during the clip


# --------------------------------------------------------------------------- cameras


def _visible_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Geom ids drawn by default: alpha > 0 and a group that ``mjvOption`` shows by default."""
    groups = np.asarray(mujoco.MjvOption().geomgroup, dtype=bool)
    group = np.clip(model.geom_group, 0, len(groups) - 1)
    shown = groups[group] & (model.geom_group < len(groups))
    return np.flatnonzero(shown & (model.geom_rgba[:, 3] > 0))


def framing(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, float]:
    """Centre and radius (m) of a sphere around the visible geoms of the non-world bodies.

    Falls back to every visible geom, then to ``model.stat`` when there are none. Needs
    ``mj_forward`` (or a step) to have filled ``data.geom_xpos``.

    Returns:
        ``(centre (3,), radius)``.
    """
    ids = _visible_geoms(model)
    moving = ids[model.geom_bodyid[ids] != 0]
    ids = moving if moving.size else ids
    ids = ids[model.geom_type[ids] != mujoco.mjtGeom.mjGEOM_PLANE]
    if not ids.size:
        return np.array(model.stat.center, dtype=float), float(model.stat.extent)
    pos = data.geom_xpos[ids]
    rb = model.geom_rbound[ids]
    lo = (pos - rb[:, None]).min(axis=0)
    hi = (pos + rb[:, None]).max(axis=0)
    centre = (lo + hi) / 2
    radius = float(np.linalg.norm(hi - lo) / 2)
    return centre, max(radius, 1e-3)


def framed_free_camera(
    model: mujoco.MjModel, data: mujoco.MjData, *, margin: float = 1.15
) -> mujoco.MjvCamera:
    """``mjv_defaultFreeCamera``, re-aimed at the non-world bodies and moved to fit them."""
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    centre, radius = framing(model, data)
    fovy = math.radians(float(model.vis.global_.fovy))
    cam.lookat[:] = centre
    cam.distance = margin * radius / math.sin(fovy / 2)
    cam.azimuth = 135.0
    cam.elevation = -20.0
    return cam


# --------------------------------------------------------------------------- renderer


def _renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer``; the offscreen buffer is grown to fit when the model's is smaller."""
    vis = model.vis.global_
    if vis.offwidth < width:
        vis.offwidth = width
    if vis.offheight < height:
        vis.offheight = height
    return mujoco.Renderer(model, height, width)


def _draw(
    renderer: mujoco.Renderer,
    data: mujoco.MjData,
    camera: mujoco.MjvCamera | int,
    *,
    fast: bool,
) -> np.ndarray:
    renderer.update_scene(data, camera=camera)
    if fast:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    return renderer.render().copy()


def render_stills(
    model: mujoco.MjModel, data: mujoco.MjData, settings: ImageSettings
) -> tuple[Still, ...]:
    """The current state of ``data`` from the free camera and from each camera of the model.

    Args:
        model: the compiled model.
        data: its data in the state to draw (``mj_forward`` is called on it).
        settings: picture sizes.

    Returns:
        The free-camera still first, then ``camera-<i>`` for each ``model.ncam`` camera.
    """
    mujoco.mj_forward(model, data)
    labels = Labels(model)
    # A 2048-pixel shadow map is as sharp as the default 4096 at this size, at half the cost.
    quality = model.vis.quality
    shadow = int(quality.shadowsize)
    quality.shadowsize = min(shadow, 2048)
    try:
        renderer = _renderer(model, settings.still_height, settings.still_width)
    finally:
        quality.shadowsize = shadow
    try:
        out = [
            Still(
                "free",
                "free camera",
                _draw(renderer, data, framed_free_camera(model, data), fast=False),
            )
        ]
        for i in range(model.ncam):
            label = labels.camera(i)[0]
            out.append(Still(f"camera-{i}", label, _draw(renderer, data, i, fast=False)))
    finally:
        renderer.close()
    return tuple(out)


def frame_stride(dt: float, fps: float) -> int:
    """Control steps of ``dt`` seconds between animation frames for about ``fps`` real time."""
    return max(1, round(1.0 / (fps * dt)))


def render_animation(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    step: Callable[[], bool],
    *,
    dt: float,
    settings: ImageSettings,
) -> Animation:
    """Frames of a rollout driven by ``step``.

    Args:
        model: the compiled model.
        data: the data that ``step`` advances (already reset to the first state).
        step: advances the simulation by one control step; returns True when an episode ended
            and the state was reset.
        dt: simulated seconds per ``step`` call.
        settings: frame count, size and rate.

    Returns:
        The ``Animation``; the first frame is the state before any step.
    """
    stride = frame_stride(dt, settings.fps)
    mujoco.mj_forward(model, data)
    cam = framed_free_camera(model, data, margin=1.4)
    # No multisampling and a smaller shadow map keep frames cheap with llvmpipe (2-3x faster at
    # this size, hardly visible); the model's settings are restored afterwards.
    quality = model.vis.quality
    shadow, samples = int(quality.shadowsize), int(quality.offsamples)
    quality.shadowsize, quality.offsamples = min(shadow, 512), 0
    try:
        renderer = _renderer(model, settings.anim_height, settings.anim_width)
    finally:
        quality.shadowsize, quality.offsamples = shadow, samples
    frames: list[np.ndarray] = []
    resets = 0
    try:
        for i in range(settings.frames):
            if i:
                for _ in range(stride):
                    resets += bool(step())
            cam.lookat[:] = data.subtree_com[0]
            frames.append(_draw(renderer, data, cam, fast=True))
    finally:
        renderer.close()
    return Animation(
        frames=tuple(frames),
        frame_ms=max(1, round(1000 * stride * dt)),
        stride=stride,
        seconds=(settings.frames - 1) * stride * dt,
        resets=resets,
    )


def env_stepper(env, actions_rng: np.random.Generator) -> Callable[[], bool]:  # noqa: ANN001
    """A ``step`` for ``render_animation`` that plays a uniform random policy in a Gymnasium env.

    Args:
        env: the env (already reset); its action space must be a bounded ``Box``.
        actions_rng: draws each action uniformly within the action space bounds.
    """
    low = np.asarray(env.action_space.low, dtype=float)
    high = np.asarray(env.action_space.high, dtype=float)
    dtype = env.action_space.dtype

    def step() -> bool:
        action = actions_rng.uniform(low, high).astype(dtype)
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            return True
        return False

    return step


def model_stepper(
    model: mujoco.MjModel, data: mujoco.MjData, actions_rng: np.random.Generator, *, substeps: int
) -> Callable[[], bool]:
    """A ``step`` for a model file: uniform random controls within ctrlrange, ``substeps`` steps.

    Controls of actuators without a ctrlrange are drawn from [-1, 1].
    """
    low = np.where(model.actuator_ctrllimited, model.actuator_ctrlrange[:, 0], -1.0)
    high = np.where(model.actuator_ctrllimited, model.actuator_ctrlrange[:, 1], 1.0)

    def step() -> bool:
        if model.nu:
            data.ctrl[:] = actions_rng.uniform(low, high)
        mujoco.mj_step(model, data, nstep=substeps)
        return False

    return step


# --------------------------------------------------------------------------- files


def png_bytes(pixels: np.ndarray, *, width: int | None = None) -> bytes:
    """PNG of ``pixels`` ((h x w x 3) uint8), scaled to ``width`` when given."""
    from PIL import Image

    image = Image.fromarray(pixels)
    if width is not None and width != image.width:
        height = max(1, round(image.height * width / image.width))
        image = image.resize((width, height), Image.Resampling.LANCZOS)
    buf = io.BytesIO()
    image.save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def webp_bytes(frames: Sequence[np.ndarray], *, frame_ms: int, quality: int) -> bytes:
    """An animated, looping WebP of ``frames`` (each (h x w x 3) uint8)."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    buf = io.BytesIO()
    images[0].save(
        buf,
        format="WEBP",
        save_all=True,
        append_images=images[1:],
        duration=frame_ms,
        loop=0,
        quality=quality,
        method=2,
    )
    return buf.getvalue()
