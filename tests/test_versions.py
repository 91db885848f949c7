"""Tests of mjinspect.versions: the versions a report or a run record depends on."""

from __future__ import annotations

import importlib.metadata
import platform

import gymnasium
import mujoco
import numpy
import pytest

from mjinspect import versions as versions_module
from mjinspect.versions import PHYSICS_LIBRARIES, versions


def test_versions_of_this_install():
    assert versions() == {
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": numpy.__version__,
        "mjinspect": importlib.metadata.version("mjinspect"),
    }
    assert list(versions()) == ["python", *PHYSICS_LIBRARIES, "mjinspect"]


def test_the_physics_libraries_are_the_ones_that_change_results():
    assert PHYSICS_LIBRARIES == ("mujoco", "gymnasium", "numpy")


def test_a_missing_distribution_is_said_not_installed(monkeypatch):
    real = importlib.metadata.version

    def version(dist: str) -> str:
        if dist == "gymnasium":
            raise importlib.metadata.PackageNotFoundError(dist)
        return real(dist)

    monkeypatch.setattr(versions_module.importlib.metadata, "version", version)
    out = versions()
    assert out["gymnasium"] == "not installed"
    assert out["mujoco"] == mujoco.__version__


@pytest.mark.parametrize("key", ["python", *PHYSICS_LIBRARIES, "mjinspect"])
def test_each_version_is_a_dotted_release(key):
    parts = versions()[key].split(".")
    assert len(parts) >= 2 and parts[0].isdigit() and parts[1].isdigit()
