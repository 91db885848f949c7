"""Each family's success key (``families.toml`` ``[family.success]``) is really in the ``info``
its live env returns; families judged by return alone name none. Fetch, Shadow Hand, Kitchen and
Meta-World build on mujoco 3.3 only: they are stepped in that venv, skipped without it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mjinspect.bench.success import family_success
from mjinspect.introspect.families import families

ROOT = Path(__file__).resolve().parents[2]
VENV33 = Path("/work/main/.venv-mujoco33/bin/python")

# family -> (a task of it, its kwargs, the package that registers it, the venv it builds in)
TASKS = {
    "fetch": ("FetchReach-v4", {}, "gymnasium_robotics", VENV33),
    "hand": ("HandReach-v3", {}, "gymnasium_robotics", VENV33),
    "kitchen": ("FrankaKitchen-v1", {}, "gymnasium_robotics", VENV33),
    "metaworld": ("Meta-World/MT1", {"env_name": "reach-v3"}, "metaworld", VENV33),
    "adroit": ("AdroitHandDoor-v1", {}, "gymnasium_robotics", None),
    "maze": ("PointMaze_UMaze-v3", {}, "gymnasium_robotics", None),
}

# builds the env, steps it once and prints the family and the info keys as JSON
_STEP = """
import importlib, json, sys, gymnasium as gym
env_id, kwargs, module = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3]
mod = importlib.import_module(module)
if hasattr(gym, "register_envs"):
    gym.register_envs(mod)
from mjinspect.introspect.families import family_of
env = gym.make(env_id, **kwargs)
env.reset(seed=0)
_, _, _, _, info = env.step(env.action_space.sample())
print(json.dumps({"family": family_of(env.spec).name, "info": sorted(info)}))
"""


def test_every_family_is_either_judged_by_a_key_or_by_return_alone():
    judged = {f.name for f in families() if family_success(f) is not None}
    assert judged == set(TASKS)
    assert {f.name for f in families() if family_success(f) is None} == {"gymnasium", "dm_control"}
    by_name = {f.name: family_success(f) for f in families()}
    assert (by_name["metaworld"].key, by_name["metaworld"].protocol) == ("success", "any")
    assert (by_name["fetch"].key, by_name["fetch"].protocol) == ("is_success", "last")


@pytest.mark.parametrize("family", sorted(TASKS))
def test_the_success_key_is_in_the_live_env_s_info(family):
    env_id, kwargs, module, venv = TASKS[family]
    python = str(venv) if venv is not None else sys.executable
    if venv is not None and not venv.is_file():
        pytest.skip(f"{family} builds on mujoco 3.3 only and {venv} is not here")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    done = subprocess.run(
        [python, "-c", _STEP, env_id, json.dumps(kwargs), module],
        capture_output=True, text=True, env=env, timeout=300, check=False,
    )  # fmt: skip
    if done.returncode != 0 and "ModuleNotFoundError" in done.stderr:
        pytest.skip(f"{module} is not installed for {python}")
    assert done.returncode == 0, done.stderr[-2000:]
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    rule = family_success(family)
    assert seen["family"] == family
    assert rule.key in seen["info"], f"{env_id} info has {seen['info']}, not {rule.key!r}"
