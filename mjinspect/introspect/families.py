"""The env families of the Gymnasium MuJoCo ecosystem: the package that registers each, the extra
that installs it, and the MuJoCo versions each is known to build on.

Two data files under ``mjinspect/data``: ``families.toml`` (hand-written: packages with their
``--import`` module, extra and id prefixes; families by entry-point prefix; task variants) and
``compat.toml`` (measured by ``benchmarks/compat.py`` in one venv per MuJoCo version, never edited
by hand). Nothing here builds an env; `mjinspect.introspect.targets` and `mjinspect.catalog` do.
"""

from __future__ import annotations

import functools
import importlib.metadata
import importlib.util
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

from gymnasium.envs.registration import EnvSpec

from mjinspect.introspect.installed import installed_version

COMPAT_FILE = "mjinspect/data/compat.toml"


@dataclass(frozen=True)
class Package:
    """A PyPI distribution whose import registers Gymnasium ids (see ``families.toml``)."""

    pypi: str
    module: str
    install: str
    extra: str
    note: str
    id_prefixes: tuple[str, ...]
    wraps: tuple[str, ...] = ()

    @property
    def version(self) -> str | None:
        """The installed version, or None when it is not installed."""
        return installed_version(self.pypi)

    @property
    def label(self) -> str:
        """``gymnasium-robotics 1.4.2``: its name and installed version (name alone if none)."""
        return " ".join(filter(None, (self.pypi, self.version)))

    @property
    def importable(self) -> bool:
        """Whether its module can be found (installed), without importing it."""
        try:
            return importlib.util.find_spec(self.module) is not None
        except (ImportError, ValueError):
            return False

    def claims(self, env_id: str) -> bool:
        """Whether ``env_id`` begins like the ids this package registers."""
        return env_id.startswith(self.id_prefixes)

    def how_to_install(self) -> str:
        """E.g. ``pip install "mjinspect[robotics]"`` (or ``gymnasium-robotics>=1.4``)."""
        note = f"; {self.note}" if self.note else ""
        return f'`pip install "mjinspect[{self.extra}]"` (or `{self.install}`){note}'


@dataclass(frozen=True)
class Check:
    """One measurement of ``benchmarks/compat.py``: which of a family's ids built (``gym.make``,
    ``reset`` and one ``step``) on one MuJoCo version, and the first failure's message."""

    family: str
    mujoco: str
    ids: int
    built: int
    failed: tuple[str, ...]
    failure: str
    package: str
    gymnasium: str
    python: str
    date: str

    @property
    def builds(self) -> bool:
        """Whether every id of the family built."""
        return self.ids > 0 and self.built == self.ids

    def built_id(self, label: str) -> bool:
        """Whether ``label`` built: an id (``FetchReach-v4``) or one task of it
        (``Meta-World/MT1 env_name=reach-v3``). An id of the family that is not listed as failed
        did; an id with tasks built when none of its tasks is listed."""
        env_id = label.split(" ", 1)[0]
        return (
            self.built > 0
            and label not in self.failed
            and env_id not in self.failed
            and (label != env_id or not any(f.startswith(env_id + " ") for f in self.failed))
        )


def version_key(version: str) -> tuple[int, ...]:
    """``"3.11.0"`` → ``(3, 11, 0)``, for ordering MuJoCo versions."""
    return tuple(int(n) for n in re.findall(r"\d+", version)[:3])


def _versions_text(versions: list[str]) -> str:
    return ", ".join(sorted(set(versions), key=version_key))


@dataclass(frozen=True)
class Success:
    """What a family's tasks are judged by: an info key and its protocol (``families.toml``
    ``[family.success]``; `mjinspect.agents.common.SuccessRule` computes the protocols)."""

    key: str
    protocol: str  # last | any | more_steps_than | none_left
    source: str  # where the protocol comes from
    steps: int | None = None  # for more_steps_than
    steps_by_prefix: tuple[tuple[str, int], ...] = ()  # ids beginning so take their own count

    def steps_for(self, env_id: str) -> int | None:
        """The step count of ``env_id``: its prefix's own, else the family's."""
        for prefix, n in self.steps_by_prefix:
            if env_id.startswith(prefix):
                return n
        return self.steps


@dataclass(frozen=True)
class Family:
    """Envs that share their code, matched by their entry point (see ``families.toml``)."""

    name: str
    title: str
    package: str
    entry_points: tuple[str, ...]
    success: Success | None = None  # None: judged by return alone (Gymnasium MuJoCo, dm_control)

    def checks(self) -> list[Check]:
        """The measurements of this family, oldest MuJoCo first."""
        return sorted(
            (c for c in compat_checks() if c.family == self.name),
            key=lambda c: version_key(c.mujoco),
        )

    def never_built(self) -> tuple[str, ...]:
        """Ids that failed on every version on which the rest of the family built (Gymnasium's
        Pusher-v4 needs mujoco < 3): they say nothing about the family's range."""
        building = [set(c.failed) for c in self.checks() if c.built > 0]
        return tuple(sorted(set.intersection(*building))) if building else ()

    def _family_builds(self, c: Check) -> bool:
        return c.built > 0 and set(c.failed) <= set(self.never_built())

    def builds_on(self, env_id: str | None = None) -> list[str]:
        """The MuJoCo versions this family (all but `never_built`), or one id of it, was
        measured to build on, oldest first."""
        return [
            c.mujoco
            for c in self.checks()
            if (self._family_builds(c) if env_id is None else c.built_id(env_id))
        ]

    def fails_on(self, env_id: str | None = None) -> list[str]:
        """The MuJoCo versions on which the family (all but `never_built`), or this id, did
        not build."""
        return [
            c.mujoco
            for c in self.checks()
            if not (self._family_builds(c) if env_id is None else c.built_id(env_id))
        ]

    def range_text(self, env_id: str | None = None) -> str:
        """The measured versions in words: ``3.3.0–3.11.0 (fails on 3.12.0, 4.0.1)``; for the
        family, ``3.3.0–4.0.1 (not Pusher-v4)`` names the ids that never built."""
        good, bad = self.builds_on(env_id), self.fails_on(env_id)
        if not good and not bad:
            return "not measured"
        text = "none measured" if not good else good[0]
        if len(good) > 1:
            text = f"{good[0]}–{good[-1]}"
        notes = [f"fails on {_versions_text(bad)}"] if bad else []
        never = self.never_built() if env_id is None and good else ()
        if never:
            names = ", ".join(never[:3]) + (f" and {len(never) - 3} more" if len(never) > 3 else "")
            notes.append(f"not {names}")
        return text + (f" ({'; '.join(notes)})" if notes else "")

    def version_problem(self, env_id: str, installed: str) -> str | None:
        """Why ``installed`` is the wrong MuJoCo for ``env_id`` (an id, or an id and one task as
        `Check.built_id` reads it) of this family, or None when it is not known to be.

        A version on which the id was measured to fail, or one outside the range of versions on
        which it was measured to build, is wrong; a version inside that range, or an id never
        measured to build, is not known to be.
        """
        good, bad = self.builds_on(env_id), self.fails_on(env_id)
        if not good:
            return None
        if installed not in bad:
            if installed in good:
                return None
            if version_key(good[0]) <= version_key(installed) <= version_key(good[-1]):
                return None
        return (
            f"{self.title} builds on mujoco {self.range_text(env_id)}, measured ({COMPAT_FILE}), "
            f"and mujoco {installed} is installed; use a venv with mujoco=={good[-1]}"
        )


@dataclass(frozen=True)
class Variants:
    """A registered id whose required kwarg names a task: one `list` row per task."""

    id: str
    kwarg: str
    values_from: str

    def values(self) -> list[str]:
        """The task names, read from the installed package (``module:attribute`` keys).

        Returns:
            The names in the package's order; empty when the package cannot be imported.
        """
        module, _, attribute = self.values_from.partition(":")
        try:
            mapping = getattr(importlib.import_module(module), attribute)
            return [str(k) for k in mapping.keys()]  # noqa: SIM118 - a mapping, not any iterable
        except Exception:  # noqa: BLE001 - a package that does not import has no tasks here
            return []


@functools.cache
def families_data() -> dict[str, Any]:
    """``families.toml`` as parsed: its ``package``, ``family`` and ``variants`` tables (every
    other function here reads them through this one, so a test can stand in another)."""
    text = (resources.files("mjinspect") / "data" / "families.toml").read_text("utf-8")
    return tomllib.loads(text)


def packages() -> tuple[Package, ...]:
    """The packages ``families.toml`` names, in its order."""
    return tuple(
        Package(
            pypi=p["pypi"],
            module=p["module"],
            install=p["install"],
            extra=p["extra"],
            note=p.get("note", ""),
            id_prefixes=tuple(p["id_prefixes"]),
            wraps=tuple(p.get("wraps", ())),
        )
        for p in families_data()["package"]
    )


def families() -> tuple[Family, ...]:
    """The families ``families.toml`` names, in its order."""
    return tuple(
        Family(f["name"], f["title"], f["package"], tuple(f["entry_points"]), _success(f))
        for f in families_data()["family"]
    )


def _success(family: dict[str, Any]) -> Success | None:
    data = family.get("success")
    if data is None:
        return None
    return Success(
        key=data["key"],
        protocol=data["protocol"],
        source=data["source"],
        steps=data.get("steps"),
        steps_by_prefix=tuple(data.get("steps_by_prefix", {}).items()),
    )


def variants() -> tuple[Variants, ...]:
    """The task variants ``families.toml`` names."""
    return tuple(
        Variants(v["id"], v["kwarg"], v["values_from"]) for v in families_data()["variants"]
    )


@functools.cache
def compat_checks() -> tuple[Check, ...]:
    """Every measurement in ``compat.toml``."""
    path = resources.files("mjinspect") / "data" / "compat.toml"
    if not path.is_file():
        return ()
    checks = tomllib.loads(path.read_text("utf-8")).get("check", [])
    return tuple(Check(**{**c, "failed": tuple(c.get("failed", ()))}) for c in checks)


def entry_point_name(spec: EnvSpec) -> str | None:
    """The entry point of ``spec`` as ``module:qualname`` (a ``functools.partial`` by its function;
    a vector-only id by its vector entry point), or None when it has neither."""
    ep = spec.entry_point if spec.entry_point is not None else spec.vector_entry_point
    if ep is None:
        return None
    if isinstance(ep, str):
        return ep
    func = ep.func if isinstance(ep, functools.partial) else ep
    module = getattr(func, "__module__", None) or ""
    return f"{module}:{getattr(func, '__qualname__', type(func).__qualname__)}"


def family_of(spec: EnvSpec) -> Family | None:
    """The family whose entry-point prefix the id's entry point begins with, if any."""
    name = entry_point_name(spec)
    if name is None:
        return None
    for family in families():
        if name.startswith(family.entry_points):
            return family
    return None


def package_versions(spec: EnvSpec | None) -> dict[str, str]:
    """The installed versions of the package that registers ``spec``'s family and of the ones it
    wraps (``{"shimmy": "2.1.0", "dm-control": "1.0.52"}``); empty for Gymnasium's own ids and
    ids of no known family."""
    family = None if spec is None else family_of(spec)
    package = (
        None if family is None else next((p for p in packages() if p.pypi == family.package), None)
    )
    if package is None:
        return {}
    names = (package.pypi, *package.wraps)
    return {name: installed_version(name) or "not installed" for name in names}


def package_claiming(env_id: str) -> Package | None:
    """The package whose id prefixes ``env_id`` begins with (for ids not registered here)."""
    return next((p for p in packages() if p.claims(env_id)), None)


def mujoco_version() -> str:
    """The installed MuJoCo's version."""
    return installed_version("mujoco") or "not installed"
