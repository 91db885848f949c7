"""Tests of mjinspect.site.pictures on the ecosystem's families: a picture set planned and rendered
for a dm_control task, a Maze, Adroit, Fetch and Meta-World env, checked against the env's own
timing attributes, and weighed against the page budget.

Each family's test skips with the reason when its package is not installed or its envs do not
build on the installed MuJoCo (Fetch and Meta-World build on 3.3.0, dm_control on 4.0.1 here:
`.ci/run` runs each in the venv whose pins it accepts).
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from PIL import Image

from mjinspect.digest import source_closure
from mjinspect.errors import UserError
from mjinspect.introspect.targets import load
from mjinspect.render.glb import read_glb
from mjinspect.render.images import ImageSettings
from mjinspect.site.cache import write_file
from mjinspect.site.pictures import (
    PictureSet,
    current_physics,
    plan_pictures,
    render_pictures,
)
from mjinspect.site.tasks import task_for
from tests.conftest import use_package

PAGE_BUDGET = 1_500_000  # bytes of one task page's pictures, animation and GLB (issue 18)
# small pictures for the tests that only check what a set holds and how it moves
SMALL = ImageSettings(still_width=64, still_height=48, anim_width=48, anim_height=36, frames=8)


def _load(package: str, env_id: str, kwargs: dict | None = None):
    use_package(package)
    try:
        return load(env_id, kwargs or {})
    except UserError as exc:  # another MuJoCo than the family builds on: its one-line reason
        pytest.skip(str(exc).splitlines()[0])


def _plan(loaded, settings: ImageSettings = SMALL) -> tuple[PictureSet, bytes]:
    return plan_pictures(loaded, task_for(loaded.target.id), settings, "inputs")


def _frames(path) -> list[np.ndarray]:
    clip = Image.open(path)
    frames = []
    for i in range(clip.n_frames):
        clip.seek(i)
        frames.append(np.asarray(clip.convert("RGB"), dtype=int))
    return frames


def _moved(frames: list[np.ndarray]) -> int:
    """Pixels that changed a lot between the first frame and any later one."""
    return max(int((np.abs(f - frames[0]).max(axis=2) > 40).sum()) for f in frames[1:])


def test_the_picture_modules_are_hashed():
    # what decides a picture's content is in the inputs hash: the picture writers, the GLB's
    # mesh simplification, and the planning (substeps, file formats)
    hashed = source_closure(["mjinspect.site.pictures"], within="mjinspect.render")
    assert {
        "mjinspect.render.images",
        "mjinspect.render.glb",
        "mjinspect.render.meshes",
        "mjinspect.site.pictures",
    } <= set(hashed)


def test_a_dm_control_task_steps_at_its_control_timestep(tmp_path):
    loaded = _load("shimmy", "dm_control/walker-walk-v0")
    try:
        pictures, glb = _plan(loaded)
        physics = loaded.env.unwrapped._env.physics
        # dm_control's own numbers: the control timestep over the physics timestep
        expected = round(loaded.env.unwrapped._env.control_timestep() / physics.timestep())
        anim = pictures.animation
        assert anim.substeps == expected == 10
        assert anim.frame_seconds == pytest.approx(anim.stride * expected * physics.timestep())
        assert [s.key for s in pictures.stills] == ["free", "camera-0", "camera-1"]
        assert all(s.path.endswith(".webp") for s in pictures.stills)
        assert pictures.glb.exported > 0 and glb[:4] == b"glTF"
        write_file(tmp_path / pictures.glb.path, glb)
        render_pictures(loaded, pictures, tmp_path, SMALL)
    finally:
        loaded.close()
    frames = _frames(tmp_path / pictures.animation.path)
    assert len(frames) == SMALL.frames and _moved(frames) > 50  # the walker moved
    still = Image.open(tmp_path / pictures.stills[0].path)
    assert (still.format, still.size) == ("WEBP", (64, 48))


def test_a_composer_task_is_drawn_from_the_model_it_compiles_at_reset(tmp_path):
    # dm_control's manipulation tasks build a new MjModel/MjData at each reset: the pictures
    # must come from those, not from the ones the env held when it was made
    loaded = _load("shimmy", "dm_control/lift_brick_features-v0")
    try:
        loaded.reset(0)
        model, data = current_physics(loaded)
        assert model is not loaded.model
        pictures, _ = _plan(loaded)
        render_pictures(loaded, pictures, tmp_path, SMALL)
        task = loaded.env.unwrapped._env
        expected = round(task.control_timestep() / task.physics.timestep())
    finally:
        loaded.close()
    # counted on the physics of the episode, not the one compiled with the env
    assert pictures.animation.substeps == expected == 20
    assert _moved(_frames(tmp_path / pictures.animation.path)) > 20  # the arm moved


def test_a_maze_env_steps_its_inner_envs_frame_skip():
    loaded = _load("gymnasium_robotics", "PointMaze_UMaze-v3")
    try:
        pictures, _ = _plan(loaded)
        inner = loaded.env.unwrapped.point_env  # the MujocoEnv the maze holds
        assert loaded.frame_skip is None or loaded.frame_skip == inner.frame_skip
        assert pictures.animation.substeps == inner.frame_skip
        assert pictures.animation.frame_seconds == pytest.approx(
            pictures.animation.stride * inner.dt
        )
        # no camera of its own: the free camera, framing the maze (the ball alone is 0.2 m)
        assert [s.key for s in pictures.stills] == ["free"]
        assert pictures.glb.exported == loaded.model.ngeom - sum(pictures.glb.skipped.values())
    finally:
        loaded.close()


def test_an_adroit_page_fits_the_budget(tmp_path):
    loaded = _load("gymnasium_robotics", "AdroitHandDoor-v1")
    settings = ImageSettings()
    try:
        pictures, glb = _plan(loaded, settings)
        write_file(tmp_path / pictures.glb.path, glb)
        render_pictures(loaded, pictures, tmp_path, settings)
        ngeom = loaded.model.ngeom
    finally:
        loaded.close()
    sizes = {f: (tmp_path / f).stat().st_size for f in pictures.files()}
    assert sum(sizes.values()) <= PAGE_BUDGET, sizes
    assert pictures.animation.substeps == 5  # AdroitHand's frame_skip
    frames = _frames(tmp_path / pictures.animation.path)
    assert len(frames) == settings.frames and _moved(frames) > 200
    # the GLB: every visible geom, its shapes stored once (the hand's meshes serve two geoms)
    glb_file = pictures.glb
    assert glb_file.exported + sum(glb_file.skipped.values()) == ngeom
    assert glb_file.shapes < glb_file.exported
    assert glb_file.faces_after <= glb_file.faces_before
    tree, _ = read_glb((tmp_path / glb_file.path).read_bytes())
    # a node per exported geom, under a node per body that holds one (named by the model)
    geoms = [n for n in tree["nodes"] if "geom" in n.get("extras", {})]
    assert len(geoms) == glb_file.exported
    assert all("body" in n.get("extras", {}) for n in tree["nodes"])
    json.dumps(pictures.glb.__dict__)  # plain data, as the page and the manifest need


def test_fetch_reach_steps_its_n_substeps_and_simplifies_its_meshes():
    loaded = _load("gymnasium_robotics", "FetchReach-v4")
    try:
        pictures, glb = _plan(loaded)
        n_substeps = loaded.env.unwrapped.n_substeps  # MujocoRobotEnv's own attribute
    finally:
        loaded.close()
    assert pictures.animation.substeps == n_substeps == 20
    g = pictures.glb
    assert g.simplified > 0 and g.faces_after < g.faces_before
    assert g.faces_after <= 25_000 and len(glb) < 600_000


def test_a_meta_world_task_steps_its_frame_skip(tmp_path):
    loaded = _load("metaworld", "Meta-World/MT1", {"env_name": "reach-v3"})
    try:
        pictures, glb = _plan(loaded)
        frame_skip = loaded.env.unwrapped.frame_skip
        write_file(tmp_path / pictures.glb.path, glb)
        render_pictures(loaded, pictures, tmp_path, SMALL)
        ncam = loaded.model.ncam
    finally:
        loaded.close()
    assert pictures.animation.substeps == frame_skip == 5
    assert len(pictures.stills) == 1 + ncam
    assert pictures.glb.simplified > 0
    assert _moved(_frames(tmp_path / pictures.animation.path)) > 10  # the arm moved
    buf = io.BytesIO((tmp_path / pictures.glb.path).read_bytes())
    import trimesh

    assert len(trimesh.load(buf, file_type="glb").graph.nodes_geometry) == pictures.glb.exported
