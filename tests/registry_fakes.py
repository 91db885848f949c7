"""A fake ecosystem package for the registry tests: ``fakerobots``, a module on ``PYTHONPATH``
whose import registers ids the way Gymnasium-Robotics, shimmy and Meta-World do (a task-named
id, one that raises inside ``gym.make``, a vector-only id, a plain MuJoCo id), declared in
``families.toml``'s data as a package, a family and a task variant; plus a package that is not
installed and one whose import raises. Registrations and imports are undone after each test.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import pytest

from mjinspect.introspect import families

FAKEROBOTS = """
import gymnasium as gym
from gymnasium.envs.mujoco.inverted_pendulum_v5 import InvertedPendulumEnv

try:
    import mujoco_py
except ImportError:
    mujoco_py = None

TASKS = {"balance": 1, "swing": 2}


def make_task(task_name, **kwargs):
    if task_name not in TASKS:
        raise ValueError(f"no task {task_name!r}")
    return InvertedPendulumEnv(**kwargs)


def make_pendulum(**kwargs):
    return InvertedPendulumEnv(**kwargs)


def make_cartpole(**kwargs):
    from gymnasium.envs.classic_control import CartPoleEnv

    return CartPoleEnv(**kwargs)


def make_broken(**kwargs):
    raise AssertionError  # as Gymnasium-Robotics' set_joint_qpos on mujoco >= 3.12


def make_vector(num_envs=1, **kwargs):
    return gym.make_vec("InvertedPendulum-v5", num_envs=num_envs)


class PyArmEnv(gym.Env):  # on mujoco-py, as Gymnasium-Robotics' v2/v3 and Fetch-v1 envs are

    def __init__(self, **kwargs):
        if mujoco_py is None:
            raise gym.error.DependencyNotInstalled("No module named 'mujoco_py'")
        self.sim = mujoco_py.MjSim(None)


gym.register("FakeTasks-v0", entry_point=make_task)
gym.register("FakePyArm-v0", entry_point=PyArmEnv)
gym.register("FakeBroken-v0", entry_point=make_broken)
gym.register("FakeVector-v0", entry_point=None, vector_entry_point=make_vector)
gym.register("FakePendulum-v0", entry_point=make_pendulum, max_episode_steps=9)
gym.register("FakeCartPole-v0", entry_point=make_cartpole)
"""

PACKAGES = [
    {
        "pypi": "fakerobots",
        "module": "fakerobots",
        "install": "fakerobots>=1",
        "extra": "fake",
        "note": "",
        "id_prefixes": ["Fake"],
    },
    {
        "pypi": "ghostrobots",
        "module": "ghostrobots_is_not_installed",
        "install": "ghostrobots==2",
        "extra": "ghost",
        "note": "pins mujoco==1.0",
        "id_prefixes": ["Ghost"],
    },
    {
        "pypi": "crashrobots",
        "module": "crashrobots",
        "install": "crashrobots",
        "extra": "crash",
        "note": "",
        "id_prefixes": ["Crash"],
    },
]
FAMILY = {
    "name": "fakerobots",
    "title": "Fake robots",
    "package": "fakerobots",
    "entry_points": ["fakerobots:"],
}
VARIANTS = {"id": "FakeTasks-v0", "kwarg": "task_name", "values_from": "fakerobots:TASKS"}


@dataclass
class Fakes:
    """The fake ecosystem of one test."""

    root: Path

    def import_fakerobots(self) -> None:
        import importlib

        importlib.import_module("fakerobots")


@pytest.fixture(scope="session")
def registry_cache(tmp_path_factory) -> Path:
    """One cache directory for the session: what the real installed packages register is asked
    once (a child process each), not in every test."""
    return tmp_path_factory.mktemp("cache")


@pytest.fixture
def fakes(tmp_path, monkeypatch, registry_cache) -> Fakes:
    """``fakerobots`` and ``crashrobots`` importable (here and in child processes), declared in
    the families data; their registrations and imports undone afterwards."""
    (tmp_path / "fakerobots.py").write_text(FAKEROBOTS)
    (tmp_path / "crashrobots.py").write_text("raise RuntimeError('boom')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.setenv("MJINSPECT_CACHE_DIR", str(registry_cache))
    real = families.families_data()
    data = {
        "package": [*real["package"], *PACKAGES],
        "family": [*real["family"], FAMILY],
        "variants": [*real["variants"], VARIANTS],
    }
    monkeypatch.setattr(families, "families_data", lambda: data)
    before_ids = dict(gym.registry)
    yield Fakes(tmp_path)
    gym.registry.clear()
    gym.registry.update(before_ids)
    for name in ("fakerobots", "crashrobots"):
        sys.modules.pop(name, None)
