"""The overview page's data: questions asked across tasks, answered from their reports alone.

Which tasks observe ``cfrc_ext`` and whether it stays at zero over the random rollout, which
observe or reward contact forces at all, which move mocap bodies, which have ``Dict``
observations and which of their keys are goals or env attributes, which stack the previous step's
observation, which have dead or unattributed indices; and the sizes and control rates of every
task side by side, grouped by family. Nothing here names a task: every fact is read from its
`EnvReport` (observation rows, action rows, model, target, rollout statistics), so a task added to
the site is answered for without an edit here.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TypeVar

from mjinspect.introspect.report import ActionRow, EnvReport, ObsRow, Transform
from mjinspect.site.described import Described
from mjinspect.site.tasks import Task

# MjData fields of contact and constraint forces: the external (contact) force on each body, the
# force between each body and its parent, the constraint forces of every active constraint, and
# those constraint forces in joint space (contacts, joint limits and equalities together).
CONTACT_FIELDS = ("cfrc_ext", "cfrc_int", "efc_force", "qfrc_constraint")
# MuJoCo sensor types that measure contact or the forces a site transmits.
CONTACT_SENSORS = ("touch", "force", "torque", "contact")
# The action effects that move mocap bodies (``mocap_pos += scale·a`` and the like).
MOCAP_FIELDS = ("mocap_pos", "mocap_quat")
# The keys a goal-conditioned reward ``compute_reward(achieved_goal, desired_goal, info)`` takes
# (Gymnasium-Robotics' GoalEnv API); a key is a goal key only when the report has such a reward.
GOAL_KEYS = ("achieved_goal", "desired_goal")
# How an action index's values reach MjData (`ActionRow.mapping`), in words.
MAPPING_WORDS = {
    "ctrl": "",
    "affine": "scaled",
    "delta": "delta",
    "state": "state-relative",
    "mixed": "mixed",
    "nonlinear": "nonlinear",
}
T = TypeVar("T")
NO_FAMILY = "Other tasks"  # the tasks ``family_of`` does not name
ALL_TASKS = "All tasks"  # the one group without ``family_of``


@dataclass(frozen=True)
class Count:
    """``n`` observation or action indices of one kind (a field, a key, an action kind)."""

    name: str
    n: int


@dataclass(frozen=True)
class SizeRow:
    """A task's sizes and control rate."""

    task: Task
    obs_size: int | None  # the flattened observation (a Dict's keys together)
    obs_keys: tuple[Count, ...]  # a Dict observation's keys and their sizes; () for a Box
    layout: bool  # the observation layout was derived and verified
    action_size: int | None
    action_kind: str | None  # ctrl, scaled ctrl, mocap, … (see `action_kind`)
    action_parts: tuple[Count, ...]  # how many action indices write what, e.g. scaled ctrl: 27
    timestep: float  # s, MjModel.opt.timestep
    substeps: int | None  # mj_step calls per env.step, counted on a real step
    dt: float | None  # s, one env.step
    max_episode_steps: int | None
    time_limit: float | None  # s, max_episode_steps × dt
    episodes: int  # completed episodes of the seeded random rollout
    episode_min: int | None
    episode_max: int | None
    physics: str | None  # where the env keeps its MjModel


@dataclass(frozen=True)
class FamilySizes:
    """One family's tasks, in site order."""

    family: str
    rows: tuple[SizeRow, ...]


@dataclass(frozen=True)
class CfrcRow:
    """A task that observes ``cfrc_ext``: how many indices, of how many bodies, how many dead."""

    task: Task
    family: str
    indices: int
    bodies: int
    dead: int  # proved constant (`ObsRow.dead_rule`: the world body, an untouchable body)
    zero: int  # dead or idle, and exactly 0 at every rollout step
    dead_bodies: tuple[str, ...]  # bodies all of whose cfrc_ext indices are proved dead
    kwargs: tuple[tuple[str, str], ...]  # constructor kwargs named after contact forces
    idle: int = 0  # not proved dead, constant over the seeded random rollout


@dataclass(frozen=True)
class ContactRow:
    """A task that observes or rewards contact or constraint forces, or takes kwargs on them."""

    task: Task
    family: str
    fields: tuple[Count, ...]  # observed contact fields and their indices
    dead: int  # of those indices, proved constant
    sensors: tuple[Count, ...]  # observed contact sensors by type, indices
    terms: tuple[str, ...]  # reward terms (info keys summed into the reward) named after contacts
    kwargs: tuple[tuple[str, str], ...]  # constructor kwargs named after contacts or cfrc


@dataclass(frozen=True)
class MocapRow:
    """A task whose actions move mocap bodies."""

    task: Task
    family: str
    indices: tuple[int, ...]  # action indices that write mocap_pos or mocap_quat
    bodies: tuple[str, ...]  # the mocap bodies they move
    fields: tuple[str, ...]
    welded: tuple[str, ...]  # bodies a weld equality ties to those mocap bodies
    other: tuple[Count, ...]  # what the other action indices do
    set_each_step: tuple[str, ...]  # mocap entries the step sets whatever the action


@dataclass(frozen=True)
class Source:
    """Where some indices of an observation key come from: an MjData field (with its entities),
    an env attribute, the previous step, a constant, or nothing found (unattributed)."""

    kind: str
    names: tuple[str, ...]  # entities, attribute entries, …
    n: int


@dataclass(frozen=True)
class KeyRow:
    """One key of a Dict observation (or the whole Box, ``name`` None): its size and sources."""

    name: str | None
    size: int
    goal: bool  # a key the goal-conditioned reward takes
    sources: tuple[Source, ...]


@dataclass(frozen=True)
class DictRow:
    """A task with a Dict observation: its keys."""

    task: Task
    family: str
    goal_reward: bool
    keys: tuple[KeyRow, ...]


@dataclass(frozen=True)
class AttributeRow:
    """A task whose observation holds env attributes (a goal, a target: not in MjData) or reads
    sites, by key."""

    task: Task
    family: str
    key: str | None
    attributes: tuple[str, ...]
    sites: tuple[str, ...]
    goal: bool


@dataclass(frozen=True)
class StackRow:
    """A task whose observation holds previous-step copies of its own indices."""

    task: Task
    family: str
    key: str | None
    indices: int
    of: tuple[str, ...]  # the indices they copy (`ObsRow.source`)


@dataclass(frozen=True)
class DeadRow:
    """A task's dead observation indices (proved constant, `ObsRow.dead_rule`) and its idle
    ones (not proved, constant over the seeded random rollout)."""

    task: Task
    family: str
    size: int
    dead: int
    by: tuple[Count, ...]  # dead ones by field (or transform: constant …), within its Dict key
    rules: tuple[Count, ...] = ()  # dead ones by the rule that proved them
    idle: int = 0


@dataclass(frozen=True)
class UnattributedRow:
    """A task with observation indices no MjData element, attribute or rule explains."""

    task: Task
    family: str
    size: int
    unattributed: int
    by_key: tuple[Count, ...]
    notes: tuple[str, ...]


@dataclass(frozen=True)
class Overview:
    """Everything the overview page shows."""

    tasks: int
    observed: int  # tasks with an observation layout
    grouped: bool  # tasks are grouped by the families ``family_of`` names
    families: tuple[FamilySizes, ...]
    cfrc: tuple[CfrcRow, ...]
    contact: tuple[ContactRow, ...]
    mocap: tuple[MocapRow, ...]
    dicts: tuple[DictRow, ...]
    attributes: tuple[AttributeRow, ...]
    stacks: tuple[StackRow, ...]
    dead: tuple[DeadRow, ...]
    unattributed: tuple[UnattributedRow, ...]
    contact_fields: tuple[str, ...] = CONTACT_FIELDS
    contact_sensors: tuple[str, ...] = CONTACT_SENSORS


def overview(
    described: Sequence[Described], *, family_of: Mapping[str, str] | None = None
) -> Overview:
    """The overview's data from the described tasks.

    Args:
        described: the site's tasks with their reports, in site order.
        family_of: task slug → its family's title; tasks it does not name go under
            ``NO_FAMILY``, and without it every task is in one group, ``ALL_TASKS``. Families
            keep the order of their first task.

    Returns:
        An ``Overview``: per question, one row per task it holds for, in family order.
    """
    groups: dict[str, list[Described]] = {}
    for d in described:
        fam = ALL_TASKS if family_of is None else family_of.get(d.task.slug, NO_FAMILY)
        groups.setdefault(fam, []).append(d)
    ordered = [(fam, d) for fam, ds in groups.items() for d in ds]

    def rows(build: Callable[[Task, str, EnvReport], list[T]]) -> tuple[T, ...]:
        return tuple(row for fam, d in ordered for row in build(d.task, fam, d.report))

    return Overview(
        tasks=len(described),
        grouped=family_of is not None,
        observed=sum(d.report.observation is not None for d in described),
        families=tuple(
            FamilySizes(fam, tuple(size_row(d.task, d.report) for d in ds))
            for fam, ds in groups.items()
        ),
        cfrc=rows(_cfrc),
        contact=rows(_contact),
        mocap=rows(_mocap),
        dicts=rows(_dict),
        attributes=rows(_attributes),
        stacks=rows(_stacks),
        dead=rows(_dead),
        unattributed=rows(_unattributed),
    )


# --------------------------------------------------------------------------- sizes


def action_label(row: ActionRow) -> str:
    """What one action index does, in a few words: ``ctrl`` (written unchanged), ``scaled ctrl``,
    ``delta mocap_pos``, ``state-relative ctrl``, ``nothing``, ``unprobed``."""
    if row.mapping == "none":
        return "nothing"
    if row.mapping == "unprobed":
        return "unprobed"
    fields = "+".join(dict.fromkeys(e.field for e in row.effects)) or "-"
    word = MAPPING_WORDS.get(row.mapping, row.mapping)
    return f"{word} {fields}".strip()


def action_kind(rows: Sequence[ActionRow]) -> str | None:
    """A task's action kind: ``mocap`` when an index moves a mocap body, ``ctrl`` when every index
    is written to ``ctrl`` unchanged, ``scaled ctrl`` when every index is written to ``ctrl``
    unchanged or as offset + scale·a, the one label of `action_label` all indices share, else
    ``mixed``; None without action indices."""
    if not rows:
        return None
    if any(e.field in MOCAP_FIELDS for r in rows for e in r.effects):
        return "mocap"
    labels = {action_label(r) for r in rows}
    if labels <= {"ctrl", "scaled ctrl"}:
        return "scaled ctrl" if "scaled ctrl" in labels else "ctrl"
    return labels.pop() if len(labels) == 1 else "mixed"


def _counts(names: Iterable[str]) -> tuple[Count, ...]:
    out: dict[str, int] = {}
    for name in names:
        out[name] = out.get(name, 0) + 1
    return tuple(Count(k, v) for k, v in out.items())


def _obs_keys(r: EnvReport) -> tuple[Count, ...]:
    if r.observation is not None:
        return tuple(Count(k.name, k.size) for k in r.observation.keys if k.name is not None)
    if r.stats is not None:  # no layout: the rollout still says how the Dict flattens
        return _counts(r.stats.key)
    return ()


def size_row(task: Task, r: EnvReport) -> SizeRow:
    """One task's sizes and control rate, from its report."""
    o, a, opt, stats = r.observation, r.action, r.model.options, r.stats
    obs_size = o.size if o is not None else (len(stats.mean) if stats is not None else None)
    lengths = stats.episode_lengths if stats is not None else ()
    limit = opt.max_episode_steps
    return SizeRow(
        task=task,
        obs_size=obs_size,
        obs_keys=_obs_keys(r),
        layout=o is not None and o.verification.ok,
        action_size=a.size if a is not None else None,
        action_kind=action_kind(a.rows) if a is not None else None,
        action_parts=_counts(action_label(x) for x in a.rows) if a is not None else (),
        timestep=opt.timestep,
        substeps=r.target.substeps,
        dt=opt.dt,
        max_episode_steps=limit,
        time_limit=None if limit is None or opt.dt is None else limit * opt.dt,
        episodes=len(lengths),
        episode_min=min(lengths) if lengths else None,
        episode_max=max(lengths) if lengths else None,
        physics=r.target.physics,
    )


# --------------------------------------------------------------------------- action facts


def _mocap(task: Task, family: str, r: EnvReport) -> list[MocapRow]:
    a = r.action
    if a is None:
        return []
    moving = [x for x in a.rows if any(e.field in MOCAP_FIELDS for e in x.effects)]
    if not moving:
        return []
    effects = [e for x in moving for e in x.effects if e.field in MOCAP_FIELDS]
    bodies = tuple(dict.fromkeys(e.entity or "-" for e in effects))
    welds = [q for q in r.model.equalities if q.type == "weld"]
    welded = [q.obj2 for q in welds if q.obj1 in bodies] + [
        q.obj1 for q in welds if q.obj2 in bodies
    ]
    others = [x for x in a.rows if x not in moving]
    return [
        MocapRow(
            task=task,
            family=family,
            indices=tuple(x.index for x in moving),
            bodies=bodies,
            welded=tuple(dict.fromkeys(welded)),
            fields=tuple(dict.fromkeys(e.field for e in effects)),
            other=_counts(action_label(x) for x in others),
            set_each_step=tuple(
                dict.fromkeys(
                    f"{e.field} ({e.entity or '-'})"
                    for e in a.set_each_step
                    if e.field in MOCAP_FIELDS
                )
            ),
        )
    ]


# --------------------------------------------------------------------------- observation facts


def _flat_index(r: EnvReport, row: ObsRow) -> int:
    """The index of ``row`` in the flattened observation (the rollout statistics' index)."""
    if row.key is None or r.observation is None:
        return row.index
    offsets = {k.name: k.offset for k in r.observation.keys}
    return offsets.get(row.key, 0) + row.index


def _zero(r: EnvReport, row: ObsRow) -> bool:
    """A dead or idle row that was exactly 0 at every step of the rollout."""
    s = r.stats
    if not (row.dead or row.idle) or s is None:
        return False
    i = _flat_index(r, row)
    return i < len(s.min) and s.min[i] == 0.0 and s.max[i] == 0.0


def _kwargs(r: EnvReport, *words: str) -> tuple[tuple[str, str], ...]:
    """Constructor kwargs whose name contains one of ``words``, with their values in use."""
    return tuple(
        (k, repr(v)) for k, v in r.constructor.items() if any(w in k.lower() for w in words)
    )


def _cfrc(task: Task, family: str, r: EnvReport) -> list[CfrcRow]:
    if r.observation is None:
        return []
    rows = [row for row in r.observation.rows if row.field == "cfrc_ext"]
    if not rows:
        return []
    by_body: dict[str, list[ObsRow]] = {}
    for row in rows:
        by_body.setdefault(row.entity or "-", []).append(row)
    dead_bodies = tuple(b for b, rs in by_body.items() if all(x.dead for x in rs))
    return [
        CfrcRow(
            task=task,
            family=family,
            indices=len(rows),
            bodies=len(by_body),
            dead=sum(row.dead for row in rows),
            zero=sum(_zero(r, row) for row in rows),
            dead_bodies=dead_bodies,
            kwargs=_kwargs(r, "contact", "cfrc"),
            idle=sum(row.idle for row in rows),
        )
    ]


def _contact(task: Task, family: str, r: EnvReport) -> list[ContactRow]:
    kwargs = _kwargs(r, "contact", "cfrc")
    fields: tuple[Count, ...] = ()
    sensors: tuple[Count, ...] = ()
    dead = 0
    if r.observation is not None:
        sensor_type = {s.label: s.type for s in r.model.sensors}
        observed = [row for row in r.observation.rows if row.field in CONTACT_FIELDS]
        touching = [
            row
            for row in r.observation.rows
            if row.field == "sensordata" and sensor_type.get(row.entity or "") in CONTACT_SENSORS
        ]
        fields = _counts(row.field or "-" for row in observed)
        sensors = _counts(sensor_type[row.entity or ""] for row in touching)
        dead = sum(row.dead for row in (*observed, *touching))
    terms = tuple(t.key for t in r.reward.terms if "contact" in t.key) if r.reward else ()
    if not (fields or sensors or terms or kwargs):
        return []
    return [ContactRow(task, family, fields, dead, sensors, terms, kwargs)]


def _source(row: ObsRow) -> tuple[str, str | None]:
    """What feeds ``row``, as (kind, name): an MjData field and its entity, an env attribute and
    its entry, the previous step and the index it copies, a constant, a derived quantity."""
    if row.transform == Transform.ATTRIBUTE:
        return "env attribute", row.source
    if row.transform == Transform.PREVIOUS:
        return "previous step", row.source
    if row.transform == Transform.CONSTANT:
        return "constant", None
    if row.transform == Transform.UNATTRIBUTED:
        return "unattributed", None
    if row.derivation is not None:
        return f"{row.derivation.kind} of {row.derivation.obj_type}", row.derivation.label
    if row.field is None and row.terms:
        return "+".join(dict.fromkeys(t.field for t in row.terms)), row.entity
    return row.field or row.transform, row.entity


def _sources(rows: Sequence[ObsRow]) -> tuple[Source, ...]:
    kinds: dict[str, dict[str, None]] = {}
    counts: dict[str, int] = {}
    for row in rows:
        kind, name = _source(row)
        kinds.setdefault(kind, {})
        if name is not None:
            kinds[kind][name] = None
        counts[kind] = counts.get(kind, 0) + 1
    return tuple(Source(k, tuple(names), counts[k]) for k, names in kinds.items())


def _goal(r: EnvReport, key: str | None) -> bool:
    return (
        key is not None
        and r.reward is not None
        and r.reward.goal is not None
        and key.split("/")[0] in GOAL_KEYS
    )


def _by_key(r: EnvReport) -> dict[str | None, list[ObsRow]]:
    out: dict[str | None, list[ObsRow]] = {}
    for row in r.observation.rows if r.observation is not None else ():
        out.setdefault(row.key, []).append(row)
    return out


def _dict(task: Task, family: str, r: EnvReport) -> list[DictRow]:
    o = r.observation
    if o is None or not any(k.name is not None for k in o.keys):
        return []
    rows = _by_key(r)
    keys = tuple(
        KeyRow(k.name, k.size, _goal(r, k.name), _sources(rows.get(k.name, ()))) for k in o.keys
    )
    goal_reward = r.reward is not None and r.reward.goal is not None
    return [DictRow(task, family, goal_reward, keys)]


def _attributes(task: Task, family: str, r: EnvReport) -> list[AttributeRow]:
    out = []
    for key, rows in _by_key(r).items():
        attributes = tuple(
            row.source or "-" for row in rows if row.transform == Transform.ATTRIBUTE
        )
        sites = tuple(dict.fromkeys(row.entity or "-" for row in rows if row.entity_type == "site"))
        if attributes or sites:
            out.append(AttributeRow(task, family, key, attributes, sites, _goal(r, key)))
    return out


def _stacks(task: Task, family: str, r: EnvReport) -> list[StackRow]:
    out = []
    for key, rows in _by_key(r).items():
        previous = [row for row in rows if row.transform == Transform.PREVIOUS]
        if previous:
            of = tuple(row.source or "-" for row in previous)
            out.append(StackRow(task, family, key, len(previous), of))
    return out


def _dead(task: Task, family: str, r: EnvReport) -> list[DeadRow]:
    o = r.observation
    if o is None or not (o.dead or o.idle):
        return []
    what = [(row.field or row.transform, row.key) for row in o.rows if row.dead]
    by = _counts(f"{field} ({key})" if key is not None else field for field, key in what)
    rules = _counts(str(row.dead_rule) for row in o.rows if row.dead)
    return [DeadRow(task, family, o.size, o.dead, by, rules, o.idle)]


def _unattributed(task: Task, family: str, r: EnvReport) -> list[UnattributedRow]:
    o = r.observation
    if o is None or not o.unattributed:
        return []
    rows = [row for row in o.rows if row.transform == Transform.UNATTRIBUTED]
    by_key = _counts(row.key for row in rows if row.key is not None)
    notes = tuple(dict.fromkeys(row.note for row in rows if row.note))
    return [UnattributedRow(task, family, o.size, o.unattributed, by_key, notes)]
