"""Pictures and rollout animations of a model, rendered offscreen with ``mujoco.Renderer``.

Rendering needs an OpenGL context without a display: set ``MUJOCO_GL=egl`` (Mesa's EGL works on
the CPU; OSMesa does not) before ``mujoco`` is first imported — mujoco picks its GL backend at
import. ``mjinspect site build`` sets it (`ensure_gl_backend`) when the variable is unset; this
module has no import-time side effects.

What is drawn:

* **stills** of the reset state (``mj_forward`` after the env's seeded reset, or after
  ``mj_resetData`` for a model file): one per camera of the model, plus a free camera
  (``mjv_defaultFreeCamera``) re-aimed to frame what the task moves (`subject_framing`), since the
  default one frames the whole model extent (a 40 m floor plane makes the robot a dot). What moves
  is read from the model (`_body_roles`): bodies with joints or mocap in a kinematic tree that
  collides — the robot and the objects it acts on, not the table, the kitchen or the maze welded
  to the world, nor a goal marker that collides with nothing. When those are small against the
  scenery (a point mass in a maze) the scenery is framed instead;
* an **animation**: ``frames`` pictures of a rollout under a uniform random policy drawn from
  ``numpy.random.default_rng(seed)`` (one action per env step, reset when an episode ends), taken
  every ``stride`` env steps so the clip plays at about real time. The free camera frames the
  moving bodies with some of the scenery around them (`animation_framing`) and follows their
  centre of mass out of a dead zone (`follow`): a camera glued to a jittering robot moves the whole
  floor in every frame, which costs WebP several times the bytes.

Files: stills and thumbnails are lossy WebP (quality 90: 5-9x smaller than PNG, alike at this
size), the animation an animated WebP.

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

from mjinspect.introspect.labels import Labels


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
    still_quality: int = 90
    """WebP quality of the stills and the thumbnail (0-100): 5-9x smaller than PNG, and at 90
    not told apart from it at this size."""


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


def _body_roles(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Per body, whether it is one of what the task moves, and whether it is a marker.

    A body *moves* when it can (joints on its way to the world, or mocap: ``body_weldid`` is the
    world's for a body welded to it) and its kinematic tree (a child of the world and its
    descendants, ``body_rootid``) collides: a moving body of it has a geom with ``contype`` or
    ``conaffinity`` (an arm whose visual links collide with nothing but whose gripper does counts
    whole). A movable body of a tree that collides with nothing is a *marker*: a goal drawn beside
    a hand, the axes of a mocap target. Bodies that cannot move are the scenery: a table, a maze,
    an arm's pedestal.

    Returns:
        ``(moving (nbody,), marker (nbody,))`` booleans; the world body is neither.
    """
    movable = (np.asarray(model.body_weldid) != 0) | (np.asarray(model.body_mocapid) >= 0)
    movable[0] = False
    colliding = (np.asarray(model.geom_contype) != 0) | (np.asarray(model.geom_conaffinity) != 0)
    body = np.asarray(model.geom_bodyid)
    root = np.asarray(model.body_rootid)
    trees = np.unique(root[body[colliding & movable[body]]])
    moving = movable & np.isin(root, trees)
    return moving, movable & ~moving


def _moving_bodies(model: mujoco.MjModel) -> np.ndarray:
    """Per body, whether it is one of what the task moves (`_body_roles`)."""
    return _body_roles(model)[0]


def _sphere(
    model: mujoco.MjModel, data: mujoco.MjData, ids: np.ndarray
) -> tuple[np.ndarray, float]:
    """The sphere through the corners of the world-axis box around geoms ``ids``: each geom's
    own bounding box (``geom_aabb``, in its frame) turned to the world, which fits a capsule or a
    long mesh far closer than its bounding sphere (``geom_rbound``)."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    aabb = np.asarray(model.geom_aabb[ids], dtype=float)  # (n x 6): centre, half-size
    local = aabb[:, None, :3] + corners[None] * aabb[:, None, 3:]  # (n x 8 x 3)
    xmat = np.asarray(data.geom_xmat[ids], dtype=float).reshape(-1, 3, 3)
    world = np.einsum("nij,nkj->nki", xmat, local) + data.geom_xpos[ids][:, None, :]
    lo, hi = world.reshape(-1, 3).min(axis=0), world.reshape(-1, 3).max(axis=0)
    centre = (lo + hi) / 2
    radius = float(np.linalg.norm(hi - lo) / 2)
    return centre, max(radius, 1e-3)


def framing(
    model: mujoco.MjModel, data: mujoco.MjData, *, moving: bool = False
) -> tuple[np.ndarray, float]:
    """Centre and radius (m) of a sphere around the visible geoms of the non-world bodies, markers
    left out (`_body_roles`: a goal drawn far from the robot does not widen the picture).

    Falls back to every visible geom, then to ``model.stat`` when there are none. Planes are never
    framed. With ``moving``, only the geoms of bodies that move (`_body_roles`: the robot and the
    objects it acts on, not a table or a maze welded to the world) when there are any.
    Needs ``mj_forward`` (or a step) to have filled ``data.geom_xpos``.

    Returns:
        ``(centre (3,), radius)``.
    """
    ids = _visible_geoms(model)
    ids = ids[model.geom_type[ids] != mujoco.mjtGeom.mjGEOM_PLANE]
    movers, markers = _body_roles(model)
    if moving:
        subject = ids[movers[model.geom_bodyid[ids]]]
        if subject.size:
            return _sphere(model, data, subject)
    bodies = ids[(model.geom_bodyid[ids] != 0) & ~markers[model.geom_bodyid[ids]]]
    ids = bodies if bodies.size else ids
    if not ids.size:
        return np.array(model.stat.center, dtype=float), float(model.stat.extent)
    return _sphere(model, data, ids)


def subject_framing(
    model: mujoco.MjModel, data: mujoco.MjData, *, small: float = 0.1
) -> tuple[np.ndarray, float]:
    """What a still frames: the bodies that move, or the whole scene when they are smaller than
    ``small`` × its radius (a point mass in a maze: the maze is the task)."""
    scene = framing(model, data)
    subject = framing(model, data, moving=True)
    return subject if subject[1] >= small * scene[1] else scene


def animation_framing(
    model: mujoco.MjModel, data: mujoco.MjData, *, context: float = 0.25
) -> tuple[np.ndarray, float]:
    """What the animation frames: the bodies that move, with at least ``context`` × the scene's
    radius around them so that a small robot is seen moving against its surroundings."""
    scene = framing(model, data)
    centre, radius = framing(model, data, moving=True)
    return centre, max(radius, context * scene[1])


def framed_free_camera(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    *,
    margin: float = 1.15,
    frame: tuple[np.ndarray, float] | None = None,
) -> mujoco.MjvCamera:
    """``mjv_defaultFreeCamera``, re-aimed at ``frame`` (centre, radius; default `framing`) and
    moved to fit it, seen from 135° azimuth and 20° above."""
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    centre, radius = frame if frame is not None else framing(model, data)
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
        # An animation frame: no reflection and no shadow. Each shadow-casting light costs a
        # pass of its own on llvmpipe: measured at 320x240 (2026-12-22, both cores busy), a frame
        # of Meta-World's reach-v3 takes 58 ms with shadows and 24 ms without, Ant-v5 16 and 6,
        # Humanoid-v5 29 and 15. The stills keep both.
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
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
    free = framed_free_camera(model, data, frame=subject_framing(model, data))
    try:
        out = [
            Still(
                "free",
                "free camera",
                _draw(renderer, data, free, fast=False),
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


def _moving_com(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Centre of mass of the bodies that can move (of the whole model when none has mass)."""
    moving = _moving_bodies(model)
    mass = np.where(moving, model.body_mass, 0.0)
    if mass.sum() <= 0:
        return np.array(data.subtree_com[0], dtype=float)
    return (mass[:, None] * data.xipos).sum(axis=0) / mass.sum()


def follow(lookat: np.ndarray, target: np.ndarray, dead_zone: float) -> np.ndarray:
    """``lookat`` moved just enough that ``target`` is within ``dead_zone`` of it.

    A camera that follows a jittering robot exactly moves the whole floor in every frame, which
    WebP cannot compress; within the dead zone the background stays still.
    """
    offset = target - lookat
    distance = float(np.linalg.norm(offset))
    if distance <= dead_zone:
        return lookat
    return lookat + offset * (1 - dead_zone / distance)


def render_animation(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    step: Callable[[], bool],
    *,
    dt: float,
    settings: ImageSettings,
    physics: Callable[[], tuple[mujoco.MjModel, mujoco.MjData]] | None = None,
) -> Animation:
    """Frames of a rollout driven by ``step``.

    The free camera frames the moving bodies (`animation_framing`) and follows their centre of
    mass, keeping still while it stays within a fifth of the framed radius (`follow`).

    Args:
        model: the compiled model.
        data: the data that ``step`` advances (already reset to the first state).
        step: advances the simulation by one control step; returns True when an episode ended
            and the state was reset.
        dt: simulated seconds per ``step`` call.
        settings: frame count, size and rate.
        physics: the model and data to draw after a reset, for envs that compile a new model
            when an episode starts (dm_control's composer tasks); default ``(model, data)``.

    Returns:
        The ``Animation``; the first frame is the state before any step.
    """
    stride = frame_stride(dt, settings.fps)
    mujoco.mj_forward(model, data)
    centre, radius = animation_framing(model, data)
    cam = framed_free_camera(model, data, margin=1.25, frame=(centre, radius))
    offset = centre - _moving_com(model, data)
    renderer = _animation_renderer(model, settings)
    frames: list[np.ndarray] = []
    resets = 0
    try:
        for i in range(settings.frames):
            if i:
                ended = sum(bool(step()) for _ in range(stride))
                resets += ended
                if ended and physics is not None:
                    now, data = physics()
                    if now is not model:
                        renderer.close()
                        model, renderer = now, _animation_renderer(now, settings)
            target = _moving_com(model, data) + offset
            cam.lookat[:] = follow(np.array(cam.lookat), target, 0.2 * radius)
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


def _animation_renderer(model: mujoco.MjModel, settings: ImageSettings) -> mujoco.Renderer:
    """A renderer for animation frames: no multisampling and a shadow map of at most 512 pixels
    keep frames cheap with llvmpipe (2-3x faster at this size, hardly visible); the model's own
    settings are restored afterwards."""
    quality = model.vis.quality
    shadow, samples = int(quality.shadowsize), int(quality.offsamples)
    quality.shadowsize, quality.offsamples = min(shadow, 512), 0
    try:
        return _renderer(model, settings.anim_height, settings.anim_width)
    finally:
        quality.shadowsize, quality.offsamples = shadow, samples


def env_stepper(env, actions_rng: np.random.Generator) -> Callable[[], bool]:  # noqa: ANN001
    """A ``step`` for ``render_animation`` that plays a uniform random policy in a Gymnasium env.

    Args:
        env: the env (already reset), of any family: Gymnasium's, Gymnasium-Robotics', shimmy's
            dm_control, Meta-World.
        actions_rng: draws each action uniformly within a bounded ``Box`` action space (an
            unbounded side is drawn from [-1, 1]); any other space is seeded from it once and
            sampled.
    """
    import gymnasium as gym

    space = env.action_space
    if isinstance(space, gym.spaces.Box):
        low = np.where(np.isfinite(space.low), space.low, -1.0).astype(float)
        high = np.where(np.isfinite(space.high), space.high, 1.0).astype(float)

        def action() -> np.ndarray:
            return actions_rng.uniform(low, high).astype(space.dtype)

    else:
        space.seed(int(actions_rng.integers(2**31)))
        action = space.sample

    def step() -> bool:
        _, _, terminated, truncated, _ = env.step(action())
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


def webp_still_bytes(pixels: np.ndarray, *, quality: int, width: int | None = None) -> bytes:
    """A lossy WebP of ``pixels`` ((h x w x 3) uint8), scaled to ``width`` when given."""
    from PIL import Image

    image = Image.fromarray(pixels)
    if width is not None and width != image.width:
        height = max(1, round(image.height * width / image.width))
        image = image.resize((width, height), Image.Resampling.LANCZOS)
    buf = io.BytesIO()
    image.save(buf, format="WEBP", quality=quality, method=6)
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
