"""The pictures of a task page — stills of every camera, a thumbnail, a rollout animation and a
3D model (GLB) — planned (names, sizes, timing) without rendering, then rendered with mujoco's own
`Renderer` (`mjinspect.render.images`), for a loaded target of any family.

Nothing here knows a family: the env's control step is counted on one real step
(`control_substeps`, as the describe report's ``target.substeps``), and the model and data are
searched for again after every reset (`current_physics`), since dm_control's composer tasks
compile a new model when an episode starts. File sizes per family are measured by
``benchmarks/bench_site_weight.py`` against the page budget (1.5 MB of pictures per task).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mjinspect.site.cache import write_file
from mjinspect.site.tasks import Task


@dataclass(frozen=True)
class StillFile:
    """One still picture: the free camera's or a model camera's."""

    key: str  # free, camera-0 …
    title: str  # free camera, or the camera's label
    index: int | None  # camera id, None for the free camera
    path: str  # relative to docs/


@dataclass(frozen=True)
class AnimationFile:
    """The rollout animation: its frames and the simulated time they span."""

    path: str
    frames: int
    stride: int  # control steps between frames
    substeps: int  # mj_step calls per control step (frame_skip; 1 for a model file)
    frame_seconds: float
    seconds: float
    width: int
    height: int
    policy: str


@dataclass(frozen=True)
class GlbFile:
    """The 3D model: how many geoms it holds, which kinds it had to leave out, and how far its
    meshes were simplified."""

    path: str
    exported: int
    skipped: dict[str, int]
    faces_before: int = 0  # triangles of its shapes at the model's own resolution
    faces_after: int = 0  # triangles the file stores (meshes decimated to the face budget)
    shapes: int = 0  # shapes stored once each; geoms of one shape share it
    simplified: int = 0  # meshes decimated


@dataclass(frozen=True)
class PictureSet:
    """The pictures of one task and the hash of everything they are made from."""

    inputs: str
    seed: int
    still_width: int
    still_height: int
    stills: tuple[StillFile, ...]
    thumb: str
    animation: AnimationFile
    glb: GlbFile

    def files(self) -> tuple[str, ...]:
        """Every file of the set, relative to docs/."""
        return (*(s.path for s in self.stills), self.thumb, self.animation.path, self.glb.path)


def current_physics(loaded: Any) -> tuple[Any, Any]:
    """The ``(MjModel, MjData)`` the env of ``loaded`` steps now: searched again
    (`mjinspect.introspect.physics.find_physics`), since dm_control's composer tasks compile a new
    model at
    every reset; ``loaded.model``/``loaded.data`` for a model file."""
    from mjinspect.introspect.physics import find_physics

    if loaded.env is None:
        return loaded.model, loaded.data
    physics = find_physics(loaded.env)
    if physics is None:
        return loaded.model, loaded.data
    return physics.model, physics.data


def camera_images(loaded: Any) -> str | None:
    """Which key of the env's observation is a camera image (uint8, 3 or more dimensions), in
    words, or None when none is (or the target is a model file)."""
    from mjinspect.introspect.physics import ObsKeys

    if loaded.env is None:
        return None
    try:
        keys = ObsKeys(loaded.env.observation_space).keys
    except TypeError:
        return None
    for k in keys:
        if k.dtype == "uint8" and len(k.shape) >= 3:
            where = f"key '{k.name}'" if k.name is not None else "the observation"
            return f"{where} is a camera image {k.shape} of {k.dtype}"
    return None


def control_substeps(loaded: Any, seed: int) -> int:
    """MuJoCo steps one ``env.step`` of ``loaded`` makes (``frame_skip``, Fetch's ``n_substeps``,
    dm_control's control timestep over the physics timestep), counted on one real step as
    `mjinspect.introspect.describe` counts it for the report's ``target.substeps``; the env is
    reset with ``seed`` afterwards. Falls back to the env's ``frame_skip`` (else 1) when its step
    raises or
    makes no MuJoCo step it can count."""
    from mjinspect.introspect.describe import env_substeps

    counted = env_substeps(loaded, seed) or 0
    return counted if counted > 0 else loaded.frame_skip or 1


def plan_pictures(
    loaded: Any,
    task: Task,
    settings: Any,
    inputs: str,
    *,
    substeps: int | None = None,
) -> tuple[PictureSet, bytes]:
    """The picture set of a task (names, sizes, timing) and its GLB bytes, without rendering.

    Args:
        loaded: any loaded target (`mjinspect.introspect.targets.load`): an env of any family, or a
        file. task: its page.
        settings: an ``ImageSettings``.
        inputs: the inputs hash the set is recorded under.
        substeps: MuJoCo steps per ``env.step`` when the caller knows them (a describe report's
            ``target.substeps``); counted on one step of the env otherwise.
    """
    from mjinspect.introspect.labels import Labels
    from mjinspect.introspect.physics import forward
    from mjinspect.render.glb import export_glb
    from mjinspect.render.images import frame_stride

    base = f"assets/tasks/{task.slug}"
    if loaded.env is not None and substeps is None:
        substeps = control_substeps(loaded, settings.seed)  # leaves the env at its seeded reset
    else:
        loaded.reset(settings.seed)
    model, data = current_physics(loaded)
    labels = Labels(model)
    stills = [StillFile("free", "free camera", None, f"{base}/free.webp")]
    stills += [
        StillFile(f"camera-{i}", labels.camera(i)[0], i, f"{base}/camera-{i}.webp")
        for i in range(model.ncam)
    ]
    images = camera_images(loaded)
    if loaded.env is not None and images is None:
        dt = substeps * float(model.opt.timestep)
        policy = f"uniform random actions (seed {settings.seed}); an episode that ends is reset"
    elif loaded.env is not None:
        dt = substeps * float(model.opt.timestep)
        policy = (
            f"uniform random controls within ctrlrange (seed {settings.seed}), {substeps} "
            f"mj_step calls per frame step, stepped by MuJoCo directly: the env's step renders "
            f"its camera observation ({images}) at every step"
        )
    else:
        timestep = float(loaded.model.opt.timestep)
        substeps = max(1, round(0.01 / timestep))  # about 10 ms of simulated time per step
        dt = substeps * timestep
        policy = (
            f"uniform random controls within ctrlrange (seed {settings.seed})"
            if loaded.model.nu
            else "passive dynamics (no actuators)"
        )
    stride = frame_stride(dt, settings.fps)
    animation = AnimationFile(
        path=f"{base}/rollout.webp",
        frames=settings.frames,
        stride=stride,
        substeps=substeps,
        frame_seconds=stride * dt,
        seconds=(settings.frames - 1) * stride * dt,
        width=settings.anim_width,
        height=settings.anim_height,
        policy=policy,
    )
    forward(model, data)
    glb = export_glb(model, data)
    pictures = PictureSet(
        inputs=inputs,
        seed=settings.seed,
        still_width=settings.still_width,
        still_height=settings.still_height,
        stills=tuple(stills),
        thumb=f"{base}/thumb.webp",
        animation=animation,
        glb=GlbFile(
            f"{base}/model.glb",
            glb.exported,
            dict(sorted(glb.skipped.items())),
            faces_before=glb.faces_before,
            faces_after=glb.faces_after,
            shapes=glb.shapes,
            simplified=glb.simplified,
        ),
    )
    return pictures, glb.data


def render_pictures(
    loaded: Any, pictures: PictureSet, docs: Path, settings: Any, *, reset: bool = True
) -> None:
    """Render the stills, thumbnail and animation of ``pictures`` into ``docs``, all from one
    reset state (the stills only read it): the seeded reset, or with ``reset=False`` the state
    `plan_pictures` left, which its GLB file shows. A dm_control composer task draws a new
    arena (a maze, food) at every reset, whatever the seed, so the stills, animation and GLB
    file agree only when they share one reset; each reset of such a task also takes seconds."""
    import numpy as np

    from mjinspect.render import images

    if reset:
        loaded.reset(settings.seed)
    model, data = current_physics(loaded)
    stills = images.render_stills(model, data, settings)
    for still, planned in zip(stills, pictures.stills, strict=True):
        write_file(
            docs / planned.path,
            images.webp_still_bytes(still.pixels, quality=settings.still_quality),
        )
    write_file(
        docs / pictures.thumb,
        images.webp_still_bytes(
            stills[0].pixels, width=settings.thumb_width, quality=settings.still_quality
        ),
    )
    rng = np.random.default_rng(settings.seed)
    anim = pictures.animation
    if loaded.env is not None and camera_images(loaded) is None:
        step = images.env_stepper(loaded.env, rng)
    else:
        step = images.model_stepper(model, data, rng, substeps=anim.substeps)
    clip = images.render_animation(
        model,
        data,
        step,
        dt=anim.frame_seconds / anim.stride,
        settings=settings,
        physics=lambda: current_physics(loaded),
    )
    write_file(
        docs / anim.path,
        images.webp_bytes(clip.frames, frame_ms=clip.frame_ms, quality=settings.quality),
    )


def pictures_current(docs: Path, record: Path, pictures: PictureSet) -> bool:
    """Whether every file of ``pictures`` exists and ``record`` holds the same inputs hash."""
    try:
        kept = json.loads(record.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return kept.get("inputs") == pictures.inputs and all(
        (docs / f).is_file() for f in pictures.files()
    )
