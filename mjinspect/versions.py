"""The versions of the packages whose behaviour a report or a run record depends on."""

from __future__ import annotations

import importlib.metadata
import platform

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
