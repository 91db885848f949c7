"""The site's build cache: what a described report and a picture set are keyed by, and the files
that hold them.

A task's report is cached under a key hashing the versions of mjinspect, mujoco, gymnasium and
numpy, the source of mjinspect's introspection modules, the target and its kwargs, the describe
settings, and the compiled model (`mjinspect.model.model_digest`). Its pictures are kept while
their *inputs hash* (the same model hash and versions, the source of the picture writers, and the
picture settings) is unchanged and every file exists.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from mjinspect.digest import digest

# The modules whose code decides what a report contains: those `describe` imports (its cache key
# hashes their source; tests/test_site.py checks this list against a real describe's imports).
# The package's ``__init__.py`` is left out: it only re-exports the public API, lazily, and holds
# ``__version__``, which the key has through `mjinspect.versions.versions`.
INTROSPECTION_MODULES = (
    "action.py",
    "constructor.py",
    "errors.py",
    "families.py",
    "inspection.py",
    "installed.py",
    "model.py",
    "naming.py",
    "observation/__init__.py",
    "observation/derived.py",
    "observation/fields.py",
    "observation/probe.py",
    "observation/sources.py",
    "observation/verify.py",
    "physics.py",
    "report.py",
    "reward.py",
    "source.py",
    "state.py",
    "stats.py",
    "targets.py",
    "versions.py",
)
PICTURE_MODULES = ("render/images.py", "render/glb.py", "render/meshes.py", "site/pictures.py")


def _package_dir() -> Path:
    return Path(__file__).resolve().parent.parent


def source_digest(names: Iterable[str]) -> str:
    """Hash of the source of the package's modules ``names`` (paths relative to the package)."""
    h = hashlib.sha256()
    root = _package_dir()
    for name in sorted(names):
        h.update(Path(name).as_posix().encode())
        h.update((root / name).read_bytes())
    return h.hexdigest()


def introspection_digest() -> str:
    """Hash of the source of the modules that decide what a report contains."""
    return source_digest(INTROSPECTION_MODULES)


def pictures_digest() -> str:
    """Hash of the source of the picture and GLB writers."""
    return source_digest(PICTURE_MODULES)


def _key(
    target: str, model_hash: str, code: str, kwargs: dict[str, Any] | None = None, **settings: Any
) -> str:
    from mjinspect.versions import versions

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
    from mjinspect.families import package_versions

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
    from mjinspect.inspection import SECTIONS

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
