"""The site's build cache: what a described report and a picture set are keyed by, and the files
that hold them.

A task's report is cached under a key hashing the versions of mjinspect, mujoco, gymnasium and
numpy, the source of mjinspect's introspection package (and what it imports), the target and its
kwargs, the describe settings, and the compiled model (`mjinspect.introspect.model.model_digest`).
Its pictures are kept while their *inputs hash* (the same model hash and versions, the source of
the picture writers, and the picture settings) is unchanged and every file exists.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
from pathlib import Path
from typing import Any

from mjinspect.digest import digest, source_digest


def pictures_digest() -> str:
    """Hash of the source of the picture writers: `mjinspect.site.pictures` and the
    `mjinspect.render` modules it imports (the pictures, the GLB files and their meshes)."""
    return source_digest(["mjinspect.site.pictures"], within="mjinspect.render")


def _key(
    target: str, model_hash: str, code: str, kwargs: dict[str, Any] | None = None, **settings: Any
) -> str:
    from mjinspect.introspect.versions import versions

    return digest(
        {
            "versions": versions(),
            "code": code,
            "target": target,
            "kwargs": dict(kwargs or {}),
            "model": model_hash,
            **settings,
        }
    )


def registration_hash(env_id: str, kwargs: dict[str, Any]) -> str | None:
    """What stands for an env id's model in its keys without building it: its registration and
    the versions of the package that registers it (an installed package's model files change
    only with its version). None when nothing identifies the registration."""
    import gymnasium as gym

    from mjinspect.catalog import fingerprint
    from mjinspect.introspect.families import package_versions

    mark = fingerprint(env_id, kwargs)
    if mark is None:
        return None
    return digest({"registration": mark, "packages": package_versions(gym.spec(env_id))})


def report_key(
    target: str,
    model_hash: str,
    code: str,
    steps: int,
    seed: int,
    kwargs: dict[str, Any] | None = None,
) -> str:
    """The cache key of a target's described report (``model_hash``: its compiled model's, or
    an env id's `registration_hash`)."""
    from mjinspect.introspect.describe import SECTIONS

    return _key(target, model_hash, code, kwargs, steps=steps, seed=seed, sections=list(SECTIONS))


def pictures_key(
    target: str, model_hash: str, code: str, settings: Any, kwargs: dict[str, Any] | None = None
) -> str:
    """The inputs hash of a target's pictures (``settings``: an ``ImageSettings``)."""
    return _key(target, model_hash, code, kwargs, settings=dataclasses.asdict(settings))


def write_file(path: Path, data: bytes) -> None:
    """Write atomically, readable by all (a web server may run as another user)."""
    from mjinspect.atomic import atomic_write_bytes

    atomic_write_bytes(path, data)
    os.chmod(path, 0o644)


def write_pickle(path: Path, value: Any) -> None:
    """Cache ``value`` at ``path``."""
    write_file(path, pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))


def read_pickle(path: Path) -> Any | None:
    """The value cached at ``path``, or None when it is missing or from other code."""
    try:
        return pickle.loads(path.read_bytes())
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError):
        return None
