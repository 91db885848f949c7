"""Which registered tasks of each env family get a page of their own: the atlas's plan.

Read from the registry and `mjinspect list`'s catalog rows only, never a per-env table:

- **Reward variants.** Ids of one family with the same entry point, version and registered kwargs
  except ``reward_type`` (``FetchReach-v4`` and ``FetchReachDense-v4``, ``AdroitHandDoor-v1`` and
  ``AdroitHandDoorSparse-v1``) are one task: the first registered has the page, which lists the
  others with the ``reward_type`` they register.
- **Versions.** Of the ids that differ only in their ``-vN`` suffix (``Ant-v4``, ``Ant-v5``) the
  newest has the page; the older ones link to it, and the next older one is described beside it
  for the page comparing the two (``mjinspect diff``).
- Ids with one required task kwarg (Meta-World's ``MT1``, ``families.toml [[variants]]``) have a
  page per task.
- An env whose constructor takes a seed that defaults to None is described seeded (`SEEDS`):
  Meta-World's ``seed=0`` (with None it samples its goal and object positions unseeded, so no
  two processes describe the same reset state), dm_control composer envs' ``random_state=0``
  (Maze forage draws a new maze), dm_control suite tasks' ``task_kwargs={'random': 0}`` (lqr
  draws its joint stiffness when the model is made); its page says so in its kwargs.

Everything else a family registers is listed on its index page with why it has no page.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from mjinspect.introspect.report import CatalogRow
from mjinspect.site.tasks import TaskVersion, safe_name, task_version

REWARD_KWARG = "reward_type"


class Relation(StrEnum):
    """How a registered id relates to the pages."""

    PAGE = "page"  # it has the page
    VARIANT = "variant"  # the same task with another reward_type
    OLDER = "older"  # an older version of a task with a page
    NOT_BUILT = "not built"  # it does not build with this install (the catalog says why)


@dataclass(frozen=True)
class AtlasRow:
    """One registered id (one task of an id with tasks) of a family, as the index lists it."""

    row: CatalogRow  # what `mjinspect list` says of it: sizes, dt, time limit, flags
    relation: Relation
    page: str | None  # the slug of the page that describes it (its own or its task's)
    note: str  # "reward_type='dense'", "v4 of Ant-v5", why it does not build …


@dataclass(frozen=True)
class AtlasTask:
    """A task with a page: its id (and task kwargs), page name and the ids folded into it."""

    env_id: str
    kwargs: dict[str, Any]
    slug: str
    title: str
    variants: tuple[str, ...] = ()  # reward variants' ids
    older: tuple[str, ...] = ()  # older versions' ids, newest first
    companion: str | None = None  # the next older version, described for the comparison page


@dataclass(frozen=True)
class FamilyAtlas:
    """The plan of one family: its pages and every id it registers."""

    name: str  # families.toml name (gymnasium, fetch, metaworld …)
    title: str
    package: str
    tasks: tuple[AtlasTask, ...]
    rows: tuple[AtlasRow, ...] = field(default_factory=tuple)


def _stable(value: Any) -> str:
    """A text that is equal for equal registered kwargs (functions by name, dicts sorted)."""

    def clean(v: Any) -> Any:
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in sorted(v.items(), key=lambda kv: str(kv[0]))}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if callable(v) and hasattr(v, "__qualname__"):
            return f"{getattr(v, '__module__', '')}:{v.__qualname__}"
        if isinstance(v, (str, int, float, bool)) or v is None:
            return v
        return repr(v)

    return json.dumps(clean(value), sort_keys=True)


def task_slug(env_id: str, kwargs: dict[str, Any]) -> str:
    """The page name of an id and its task kwargs: ``Meta-World_MT1_reach-v3``."""
    return safe_name("_".join([env_id, *_naming(kwargs)]))


def task_title(env_id: str, kwargs: dict[str, Any], prefixes: Iterable[str] = ()) -> str:
    """The navigation title: the task's kwargs value where it has one (``reach-v3``), else the id
    without a package's ``dm_control/``-style prefix."""
    if _naming(kwargs):
        return safe_name(" ".join(_naming(kwargs)))
    for prefix in prefixes:
        if prefix.endswith("/") and env_id.startswith(prefix):
            return safe_name(env_id[len(prefix) :])
    return safe_name(env_id)


@functools.cache
def _spec_kwargs(env_id: str) -> dict[str, Any]:
    """An id's registered kwargs, with the arguments its entry point binds (shimmy registers
    every dm_control task as a ``functools.partial`` of one function) under ``"<partial>"``."""
    import gymnasium as gym

    try:
        spec = gym.spec(env_id)
    except Exception:  # noqa: BLE001 - an id that no longer resolves: no kwargs to compare
        return {}
    out = dict(spec.kwargs)
    ep = spec.entry_point
    if isinstance(ep, functools.partial):
        out["<partial>"] = [list(ep.args), dict(ep.keywords)]
    return out


SEED_KWARG = "seed"
# Constructor arguments that seed what an env draws, each with the value that seeds it: a
# ``seed`` (Meta-World's), a dm_control composer env's ``random_state`` (its arena: Maze forage's
# maze, its food), a dm_control suite task's ``task_kwargs`` (the task's ``random``: lqr draws its
# joints' stiffness and damping from it when the model is made, other tasks their initial state).
SEEDS: dict[str, Any] = {SEED_KWARG: 0, "random_state": 0, "task_kwargs": {"random": 0}}


def _naming(kwargs: dict[str, Any]) -> list[str]:
    """The kwargs values that name a task (not the seeds it is described with)."""
    return [str(v) for k, v in kwargs.items() if k not in SEEDS]


@functools.cache
def seed_kwargs(env_id: str) -> tuple[tuple[str, Any], ...]:
    """The seeding arguments (`SEEDS`) the id's entry point takes and leaves unseeded (default
    None), with the values that seed them; a ``task_kwargs`` only where the entry point also
    names a ``domain_name`` (shimmy's dm_control suite loader)."""
    import inspect

    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    try:
        ep = gym.spec(env_id).entry_point
        creator = load_env_creator(ep) if isinstance(ep, str) else ep
        creator = creator.func if isinstance(creator, functools.partial) else creator
        parameters = inspect.signature(creator).parameters
    except Exception:  # noqa: BLE001 - unresolvable or not introspectable: no seed to give
        return ()
    out = []
    for name, value in SEEDS.items():
        parameter = parameters.get(name)
        if parameter is None or parameter.default is not None:
            continue
        if name == "task_kwargs" and "domain_name" not in parameters:
            continue
        out.append((name, value))
    return tuple(out)


def takes_seed(env_id: str) -> bool:
    """Whether the id's entry point takes a ``seed`` keyword that defaults to None."""
    return any(name == SEED_KWARG for name, _ in seed_kwargs(env_id))


def _version(env_id: str) -> TaskVersion:
    fid = task_version(env_id)
    return fid if fid is not None else TaskVersion(env_id, 0)


def plan_family(
    name: str,
    title: str,
    package: str,
    rows: Sequence[CatalogRow],
    *,
    prefixes: Iterable[str] = (),
    spec_kwargs: Any = None,
) -> FamilyAtlas:
    """The pages of a family from its catalog rows (in registry order), as the module says.

    ``spec_kwargs(env_id)`` gives an id's registered kwargs (default: the Gymnasium registry's).
    """
    kwargs_of = spec_kwargs or _spec_kwargs
    seed_of = seed_kwargs if spec_kwargs is None else (lambda _id: ())
    prefixes = tuple(prefixes)
    # 1. reward variants: one head per (entry point, version, kwargs but reward_type, task)
    first: dict[str, int] = {}
    head = []  # row index -> the index of its head
    for i, row in enumerate(rows):
        registered = dict(kwargs_of(row.id))
        registered.pop(REWARD_KWARG, None)
        key = _stable([row.entry_point, _version(row.id).version, registered, row.kwargs])
        head.append(first.setdefault(key, i))
    # 2. versions: of the heads with one name (and task), the newest has the page
    groups: dict[str, list[int]] = {}
    for h in sorted(set(head)):
        groups.setdefault(_stable([_version(rows[h].id).name, rows[h].kwargs]), []).append(h)
    newest_of: dict[int, int] = {}  # head -> the head with the page
    for group in groups.values():
        ordered = sorted(group, key=lambda h: -_version(rows[h].id).version)  # stable: first wins
        for h in ordered:
            newest_of[h] = ordered[0]
    tasks: dict[int, AtlasTask] = {}
    for n in sorted(set(newest_of.values())):
        row = rows[n]
        older = sorted(
            (h for h, m in newest_of.items() if m == n and h != n),
            key=lambda h: -_version(rows[h].id).version,
        )
        seeded = {k: v for k, v in seed_of(row.id) if k not in row.kwargs}
        tasks[n] = AtlasTask(
            env_id=row.id,
            kwargs=dict(row.kwargs) | seeded,
            slug=task_slug(row.id, row.kwargs),
            title=task_title(row.id, row.kwargs, prefixes),
            variants=tuple(rows[i].id for i in range(len(rows)) if head[i] == n and i != n),
            older=tuple(rows[h].id for h in older),
            companion=next((rows[h].id for h in older if rows[h].buildable), None),
        )
    listed = []
    for i, row in enumerate(rows):
        n = newest_of[head[i]]
        page: str | None = tasks[n].slug
        if i == n:
            relation, note = Relation.PAGE, ""
        elif head[i] != i:
            mine = kwargs_of(row.id).get(REWARD_KWARG)
            theirs = kwargs_of(rows[head[i]].id).get(REWARD_KWARG)
            note = (
                f"{REWARD_KWARG}={mine!r} of {rows[head[i]].id}"
                if mine != theirs
                else f"the same entry point and kwargs as {rows[head[i]].id}"
            )
            relation = Relation.VARIANT
        else:
            relation, note = Relation.OLDER, f"an older version of {rows[n].id}"
        if not row.buildable:
            relation, note = Relation.NOT_BUILT, row.reason or "does not build"
            if i == n:
                page = None
        listed.append(AtlasRow(row, relation, page, note))
    return FamilyAtlas(name, title, package, tuple(tasks.values()), tuple(listed))


# --------------------------------------------------------------------------- the index page


@dataclass(frozen=True)
class IndexRow:
    """A task of a family's index page: its page, sizes, how actions act, and its checks."""

    task: AtlasTask
    described: Any  # mjinspect.site.described.Described, or None when the build has none
    observation: str  # "31" or "observation 25 · achieved_goal 3 · desired_goal 3"
    action: str  # "8"
    acts: str  # "ctrl", "delta mocap_pos; affine ctrl" …
    dt: float | None
    episode: int | None  # max episode steps
    layout: str  # verified, FAILED, no layout (why), not described (why)


@dataclass(frozen=True)
class FamilyPage:
    """What a family's index page shows."""

    name: str
    title: str
    package: str
    versions: dict[str, str]
    rows: tuple[IndexRow, ...]
    registered: tuple[AtlasRow, ...]  # every id the family registers
    pages: frozenset[str] = frozenset()  # the slugs that have a page (a report) on this site


def observation_sizes(report: Any) -> str:
    """``31``, or a Dict observation's size per key: ``observation 25 · desired_goal 3``."""
    obs = report.observation
    if obs is None:
        return "-"
    named = [k for k in obs.keys if k.name is not None]
    if not named:
        return str(obs.size)
    return " · ".join(f"{k.name} {k.size}" for k in named)


def action_kinds(report: Any) -> str:
    """How the action acts, from the probed action layout (`mjinspect.site.overview`'s words):
    ``ctrl``, ``scaled ctrl``, ``mocap``, one shared label such as ``delta ctrl``, or ``mixed``."""
    from mjinspect.site.overview import action_kind

    action = report.action
    return (action_kind(action.rows) if action is not None else None) or "-"


def _layout(d: Any) -> str:
    if d is None or d.report is None:
        return "not described" + (f": {d.error}" if d is not None and d.error else "")
    if d.layout_error is not None:
        return f"no layout: {d.layout_error}"
    obs = d.report.observation
    if obs is None:
        return "-"
    return "verified" if obs.verification.ok else "FAILED"


def family_rows(stored: Any, described: dict[str, Any]) -> FamilyPage:
    """The index page of a family (`mjinspect.site.store.StoredFamily`), from its plan and the
    tasks' described reports by slug."""
    rows = []
    for task in stored.atlas.tasks:
        d = described.get(task.slug)
        r = d.report if d is not None else None
        opts = r.model.options if r is not None else None
        rows.append(
            IndexRow(
                task=task,
                described=d,
                observation=observation_sizes(r) if r is not None else "-",
                action=str(r.action.size) if r is not None and r.action is not None else "-",
                acts=action_kinds(r) if r is not None else "-",
                dt=(opts.dt if opts.dt is not None else opts.timestep) if opts else None,
                episode=opts.max_episode_steps if opts else None,
                layout=_layout(d),
            )
        )
    atlas = stored.atlas
    pages = frozenset(r.task.slug for r in rows if r.described is not None and r.described.report)
    return FamilyPage(
        atlas.name,
        atlas.title,
        atlas.package,
        dict(stored.versions),
        tuple(rows),
        atlas.rows,
        pages,
    )


__all__ = [
    "FamilyPage",
    "IndexRow",
    "action_kinds",
    "family_rows",
    "observation_sizes",
    "AtlasRow",
    "AtlasTask",
    "FamilyAtlas",
    "Relation",
    "plan_family",
    "task_slug",
    "task_title",
]
