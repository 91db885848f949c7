"""mjinspect.introspect.versions: the library versions a report or a run record depends on, and the
machine's BLAS."""

from __future__ import annotations

import importlib.metadata
import platform
from pathlib import Path

import gymnasium
import mujoco
import numpy
import pytest

from mjinspect.introspect import versions as versions_module
from mjinspect.introspect.versions import PHYSICS_LIBRARIES, versions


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


def test_the_machine_names_numpys_blas_not_another_loaded_one(monkeypatch):
    # scipy's OpenBLAS, loaded by an import elsewhere in the process (trimesh does, when scipy is
    # installed), is not the kernel training ran on: the record names numpy's only
    import threadpoolctl

    numpy_dir = Path(numpy.__file__).resolve().parent
    ours = {
        "user_api": "blas",
        "internal_api": "openblas",
        "version": "1",
        "architecture": "A",
        "num_threads": 1,
        "filepath": str(numpy_dir.with_name("numpy.libs") / "libblas.so"),
    }
    other = {**ours, "architecture": "B", "filepath": "/elsewhere/scipy.libs/libblas.so"}
    monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda: [other, ours])
    assert [b["architecture"] for b in versions_module.machine()["blas"]] == ["A"]
    # a system BLAS that numpy links from outside its package cannot be told apart: both listed
    system = {**ours, "filepath": "/usr/lib/libopenblas.so"}
    monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda: [other, system])
    assert [b["architecture"] for b in versions_module.machine()["blas"]] == ["B", "A"]
