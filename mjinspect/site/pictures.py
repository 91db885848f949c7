"""The pictures of a task page — stills of every camera, a thumbnail, a rollout animation and a
3D model (GLB) — planned (names, sizes, timing) without rendering, then rendered with mujoco's own
`Renderer` (`mjinspect.render.images`).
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
    """The 3D model: how many geoms it holds and which kinds it had to leave out."""

    path: str
    exported: int
    skipped: dict[str, int]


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


def plan_pictures(loaded: Any, task: Task, settings: Any, inputs: str) -> tuple[PictureSet, bytes]:
    """The picture set of a task (names, sizes, timing) and its GLB bytes, without rendering."""
    from mjinspect.naming import Labels
    from mjinspect.render.glb import export_glb
    from mjinspect.render.images import frame_stride

    base = f"assets/tasks/{task.slug}"
    labels = Labels(loaded.model)
    stills = [StillFile("free", "free camera", None, f"{base}/free.png")]
    stills += [
        StillFile(f"camera-{i}", labels.camera(i)[0], i, f"{base}/camera-{i}.png")
        for i in range(loaded.model.ncam)
    ]
    if loaded.env is not None:
        dt, substeps = float(loaded.env.unwrapped.dt), int(loaded.env.unwrapped.frame_skip)
        policy = f"uniform random actions (seed {settings.seed}); an episode that ends is reset"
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
    loaded.reset(settings.seed)
    glb = export_glb(loaded.model, loaded.data)
    pictures = PictureSet(
        inputs=inputs,
        seed=settings.seed,
        still_width=settings.still_width,
        still_height=settings.still_height,
        stills=tuple(stills),
        thumb=f"{base}/thumb.png",
        animation=animation,
        glb=GlbFile(f"{base}/model.glb", glb.exported, dict(sorted(glb.skipped.items()))),
    )
    return pictures, glb.data


def render_pictures(loaded: Any, pictures: PictureSet, docs: Path, settings: Any) -> None:
    """Render the stills, thumbnail and animation of ``pictures`` into ``docs``."""
    import numpy as np

    from mjinspect.render import images

    loaded.reset(settings.seed)
    stills = images.render_stills(loaded.model, loaded.data, settings)
    for still, planned in zip(stills, pictures.stills, strict=True):
        write_file(docs / planned.path, images.png_bytes(still.pixels))
    write_file(
        docs / pictures.thumb, images.png_bytes(stills[0].pixels, width=settings.thumb_width)
    )
    loaded.reset(settings.seed)
    rng = np.random.default_rng(settings.seed)
    anim = pictures.animation
    if loaded.env is not None:
        step = images.env_stepper(loaded.env, rng)
    else:
        step = images.model_stepper(loaded.model, loaded.data, rng, substeps=anim.substeps)
    clip = images.render_animation(
        loaded.model,
        loaded.data,
        step,
        dt=anim.frame_seconds / anim.stride,
        settings=settings,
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
