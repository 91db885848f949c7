"""What a result was computed with: the versions of the packages whose behaviour a report or a run
record depends on, and the machine (CPU, BLAS kernel) a run was trained on."""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import platform
from pathlib import Path
from typing import Any

# The libraries whose versions change what a report or a run computes (python and mjinspect are
# named too, but results are reproducible across them as long as these stay the same).
PHYSICS_LIBRARIES = ("mujoco", "gymnasium", "numpy")


def versions() -> dict[str, str]:
    """``{"python", "mujoco", "gymnasium", "numpy", "mjinspect"}`` versions of this install."""
    out = {"python": platform.python_version()}
    for dist in (*PHYSICS_LIBRARIES, "mjinspect"):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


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
