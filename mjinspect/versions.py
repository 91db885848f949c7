"""What a result was computed with: library versions and the machine (CPU, BLAS kernel).

One `versions` for every layer that records them: describe reports name the packages their
contents depend on, run records also the Python version; `machine` says which CPU and BLAS build
trained a run, since float32 training is bit-identical only on one of each.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

# The libraries whose versions change what a run computes (python and mjinspect are recorded too,
# but a run is reproducible across them as long as these stay the same).
PHYSICS_LIBRARIES = ("mujoco", "gymnasium", "numpy")
# What a run record names, in its order.
RUN_PACKAGES = ("mujoco", "gymnasium", "numpy", "mjinspect")
# What a describe report names, in its order.
REPORT_PACKAGES = ("mjinspect", "mujoco", "gymnasium", "numpy")


def versions(packages: Sequence[str] = RUN_PACKAGES, *, python: bool = True) -> dict[str, str]:
    """Installed versions of ``packages`` (``not installed`` for a missing one), in that order.

    Args:
        packages: distribution names.
        python: put the interpreter's version first, as ``python``.
    """
    out = {"python": platform.python_version()} if python else {}
    for dist in packages:
        out[dist] = _version(dist)
    return out


def _version(dist: str) -> str:
    if dist == "mjinspect":
        # the running source's own version: an editable checkout may differ from its metadata
        from mjinspect import __version__

        return __version__
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _is_numpys(filepath: str | None) -> bool:
    """Whether a loaded library is numpy's own: inside its package, or its wheel's numpy.libs."""
    import numpy as np

    if not filepath:
        return False
    here = Path(np.__file__).resolve().parent
    lib = Path(filepath).resolve()
    return lib.is_relative_to(here) or lib.parent == here.with_name(here.name + ".libs")


def machine() -> dict[str, Any]:
    """The CPU and the BLAS kernel a result was computed with: ``cpu``, ``cores``, ``blas``.

    Float32 training is bit-identical for one seed only on one BLAS build, thread count and CPU
    kernel: OpenBLAS picks its matrix kernels per CPU model (e.g. SkylakeX with AVX-512, or
    Haswell), and their roundings differ, so the same seed on another machine may learn
    differently. The record says which it was.
    """
    from threadpoolctl import threadpool_info

    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    loaded = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    # numpy's own BLAS is the one training uses; others (scipy's, loaded by an import elsewhere in
    # the process) are not. Where numpy's cannot be told apart (a system BLAS), all are listed.
    own = [i for i in loaded if _is_numpys(i.get("filepath"))]
    blas = [
        {k: i.get(k) for k in ("internal_api", "version", "architecture", "num_threads")}
        for i in (own or loaded)
    ]
    return {"cpu": cpu, "cores": os.cpu_count(), "blas": blas}
