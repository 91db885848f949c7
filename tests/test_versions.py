"""What a result was computed with: one set of library versions, and the machine's BLAS."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mjinspect import versions


def test_versions_name_python_and_the_physics_libraries():
    v = versions.versions()
    assert list(v) == ["python", "mujoco", "gymnasium", "numpy", "mjinspect"]
    assert v["numpy"] == np.__version__


def test_the_machine_names_numpys_blas_not_another_loaded_one(monkeypatch):
    # scipy's OpenBLAS, loaded by an import elsewhere in the process (trimesh does, when scipy is
    # installed), is not the kernel training ran on: the record names numpy's only
    import threadpoolctl

    numpy_dir = Path(np.__file__).resolve().parent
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
    assert [b["architecture"] for b in versions.machine()["blas"]] == ["A"]
    # a system BLAS that numpy links from outside its package cannot be told apart: both listed
    system = {**ours, "filepath": "/usr/lib/libopenblas.so"}
    monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda: [other, system])
    assert [b["architecture"] for b in versions.machine()["blas"]] == ["B", "A"]
