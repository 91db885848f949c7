"""A site build's plan: the tasks that get a page, the companions described for the version
pages, the version pages, the families' committed plans, and which tasks this install describes
(`plan_build`); and the options a build is given (`BuildOptions`).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mjinspect.errors import UserError
from mjinspect.introspect.versions import versions as installed_versions
from mjinspect.site.store import StoredFamily, read_family
from mjinspect.site.tasks import (
    Task,
    TaskVersion,
    VersionMember,
    VersionPair,
    default_targets,
    safe_name,
    task_for,
    task_version,
)

if TYPE_CHECKING:
    from mjinspect.introspect.families import Family
    from mjinspect.introspect.report import CatalogRow

DESCRIBE_STEPS = 5_000
DESCRIBE_SEED = 0
UNLIMITED_STEPS = 1_000

TargetSpec = str | tuple[str, Mapping[str, Any]]
"""A target given to a build: an env id or model file, or ``(env id, task kwargs)``."""

Progress = Callable[[str, int, int], None]
"""``progress(label, done, total)`` after each target is described (and pictured)."""


@dataclass(frozen=True)
class BuildOptions:
    """What a build (``write``) or a check is asked for; see `mjinspect.site.build.build_site`."""

    out: Path
    results: Path
    write: bool  # write reports, pictures and pages (False: a check, which writes only the cache)
    targets: tuple[TargetSpec, ...] = ()  # none: the atlas (or the v4 and v5 ids with ``v4``)
    pictures: bool = True
    versions: bool = True
    v4: bool = False
    jobs: int | None = None
    progress: Progress | None = None
    sweeps: Path | None = None
    only: Sequence[str] | None = None
    reports_only: bool = False
    steps: int | None = None

    @property
    def store(self) -> bool:
        """Whether described reports are stored (always for explicit targets: they are the
        cache)."""
        return self.write or bool(self.targets) or self.v4


@dataclass
class Plan:
    """The tasks with pages, the companions described for the version pages, the version pages
    and the families' plans; which tasks this install describes, and the stored meta of the
    others."""

    tasks: list[Task]
    companions: list[Task]
    pairs: list[VersionPair]  # version pages (older vs newer of one task)
    atlases: list[StoredFamily] = field(default_factory=list)
    here: set[str] = field(default_factory=set)  # slugs described (and pictured) by this install
    missing: dict[str, str] = field(default_factory=dict)  # family → why the site has none
    steps: dict[str, int] = field(default_factory=dict)  # slug → random-policy steps

    @property
    def everything(self) -> list[Task]:
        """The tasks with pages, then the companions."""
        return [*self.tasks, *self.companions]


def plan_build(options: BuildOptions) -> Plan:
    """The plan of ``options``' targets, of every v4 and v5 id (``v4``), or of the atlas."""
    if options.targets:
        plan = explicit_plan(list(options.targets), versions=options.versions)
    elif options.v4:
        plan = explicit_plan(default_targets(v4=True), versions=options.versions)
    else:
        plan = atlas_plan(
            options.out, versions=options.versions, only=options.only, write=options.write
        )
    if options.steps is not None:
        plan.steps = {t.slug: options.steps for t in plan.everything}
    return plan


def steps_for(max_episode_steps: int | None) -> int:
    """Random-policy steps for a task's statistics: five episodes, at most `DESCRIBE_STEPS`;
    `UNLIMITED_STEPS` when the registry states no time limit (dm_control keeps its own inside
    the env, and a composer task's rollout of 5000 steps takes minutes)."""
    if not max_episode_steps:
        return UNLIMITED_STEPS
    return min(DESCRIBE_STEPS, 5 * int(max_episode_steps))


def explicit_plan(targets: Sequence[TargetSpec], *, versions: bool) -> Plan:
    """Pages for ``targets`` (all described here), and the v4/v5 version pages of their ids."""
    import gymnasium as gym

    from mjinspect.introspect.targets import load

    # one task per distinct target, in order (by repr: a kwarg's value may be a dict, such as the
    # seeded dm_control tasks' task_kwargs, which does not hash)
    tasks = list({repr(t): t for t in map(_explicit_task, targets)}.values())
    slugs = [t.slug for t in tasks]
    if len(set(slugs)) != len(slugs):
        raise UserError("two targets map to the same page name; give distinct targets")
    plan = Plan(tasks, [], [], here=set(slugs))
    for t in tasks:
        if t.kind == "env" and t.target in gym.registry:
            plan.steps[t.slug] = steps_for(gym.spec(t.target).max_episode_steps)
    if not versions:
        return plan
    ids = {t.target for t in tasks if t.kind == "env"}
    names = dict.fromkeys(
        f[0] for t in tasks if t.kind == "env" and (f := task_version(t.target)) and f[1] in (4, 5)
    )
    slug_of = {t.target: t.slug for t in tasks}
    for name in names:
        members = []
        for version in (4, 5):
            env_id = f"{name}-v{version}"
            if env_id not in gym.registry:
                continue
            error = None
            if env_id not in ids:
                try:
                    load(env_id, {}).close()
                    companion = task_for(env_id)
                    plan.companions.append(companion)
                    plan.here.add(companion.slug)
                    plan.steps[companion.slug] = steps_for(gym.spec(env_id).max_episode_steps)
                except UserError as exc:
                    error = str(exc)
            members.append(VersionMember(env_id, slug_of.get(env_id), error))
        if len(members) > 1:
            plan.pairs.append(VersionPair(name, safe_name(name), tuple(members)))
    return plan


def _explicit_task(target: TargetSpec) -> Task:
    """The page of a target given as a string (env id or model file) or as ``(env id, task
    kwargs)`` (``("Meta-World/MT1", {"env_name": "reach-v3"})``)."""
    from mjinspect.site.atlas import task_slug, task_title

    if isinstance(target, str):
        return task_for(target)
    env_id, kwargs = target
    task = task_for(env_id)
    return dataclasses.replace(
        task,
        slug=task_slug(env_id, kwargs),
        title=task_title(env_id, kwargs),
        task_kwargs=tuple(sorted(kwargs.items())),
    )


def _describes_here(family: Family, stored: StoredFamily | None) -> str | None:
    """Why this install does not describe ``family`` (None: it does). It does when the family's
    package is installed, the installed MuJoCo is one the family was measured to build on, and
    its committed reports were not made on a newer MuJoCo."""
    from mjinspect.introspect.families import mujoco_version, packages, version_key

    package = next((p for p in packages() if p.pypi == family.package), None)
    if package is not None and not package.importable:
        return f"{package.pypi} is not installed; {package.how_to_install()}"
    installed = mujoco_version()
    good = family.builds_on()
    if good and not version_key(good[0]) <= version_key(installed) <= version_key(good[-1]):
        return (
            f"{family.title} builds on mujoco {family.range_text()} and mujoco {installed} is "
            f"installed; build it in a venv with its pins (`bash scripts/build-site`)"
        )
    made = None if stored is None else stored.versions.get("mujoco")
    if made is not None and version_key(made) > version_key(installed):
        return f"its reports were made on the newer mujoco {made}"
    return None


def atlas_plan(out: Path, *, versions: bool, only: Sequence[str] | None, write: bool) -> Plan:
    """Pages for every task of every family (`mjinspect.site.atlas`): described here where the
    family builds here (and ``write``), else read from its committed reports."""
    from mjinspect.catalog import env_catalog
    from mjinspect.introspect import families as registry

    plan = Plan([], [], [])
    rows = None
    known = {f.name for f in registry.families()}
    unknown = sorted(set(only or ()) - known)
    if unknown:
        raise UserError(f"unknown family {unknown[0]!r}; choose from {', '.join(sorted(known))}")
    for fam in registry.families():
        stored = read_family(out, fam.name)
        why_not = _describes_here(fam, stored)
        here = write and why_not is None and (only is None or fam.name in only)
        if here:
            if rows is None:
                rows = env_catalog()
            stored = _family_plan(fam, [r for r in rows if r.family == fam.title])
        elif stored is None:
            plan.missing[fam.name] = why_not or "not built yet: run `mjinspect site build`"
            continue
        plan.atlases.append(stored)
        _add_family(plan, stored, fam.name, here=here, versions=versions)
    return plan


def _family_plan(family: Family, rows: list[CatalogRow]) -> StoredFamily:
    """A family planned afresh from its catalog rows (`mjinspect.site.atlas.plan_family`)."""
    from mjinspect.introspect.families import packages
    from mjinspect.site.atlas import plan_family

    package = next((p for p in packages() if p.pypi == family.package), None)
    prefixes = package.id_prefixes if package is not None else ()
    atlas = plan_family(family.name, family.title, family.package, rows, prefixes=prefixes)
    return StoredFamily(atlas, _family_versions(rows))


def _add_family(plan: Plan, stored: StoredFamily, name: str, *, here: bool, versions: bool) -> None:
    """The tasks of a family's plan (and, with ``versions``, their companions and version
    pages) added to ``plan``; described here when ``here``."""
    atlas = stored.atlas
    limits = {(r.row.id, repr(sorted(r.row.kwargs.items()))): r.row for r in atlas.rows}
    pages = {r.page: r.row for r in atlas.rows if r.relation == "page"}
    for t in atlas.tasks:
        task = Task(t.env_id, t.slug, t.title, "env", name, tuple(sorted(t.kwargs.items())))
        plan.tasks.append(task)
        # the page's own row (its kwargs are the task's, without the seed it is described with)
        row = pages.get(t.slug)
        plan.steps[t.slug] = steps_for(row.max_episode_steps if row is not None else None)
        if here:
            plan.here.add(t.slug)
        if not versions or t.companion is None:
            continue
        companion = Task(t.companion, safe_name(t.companion), safe_name(t.companion), "env", name)
        plan.companions.append(companion)
        crow = limits.get((t.companion, repr([])))
        plan.steps[companion.slug] = steps_for(crow.max_episode_steps if crow else None)
        if here:
            plan.here.add(companion.slug)
        pair = (task_version(t.env_id) or TaskVersion(t.env_id, 0)).name
        members = (VersionMember(t.companion, None, None), VersionMember(t.env_id, t.slug, None))
        plan.pairs.append(VersionPair(pair, safe_name(pair), members))


def _family_versions(rows: Sequence[CatalogRow]) -> dict[str, str]:
    """The versions of this install and of the package the family's ids come from."""
    import gymnasium as gym

    from mjinspect.introspect.families import package_versions

    extra: dict[str, str] = {}
    for row in rows[:1]:
        with contextlib.suppress(Exception):
            extra = package_versions(gym.spec(row.id))
    return installed_versions() | extra
