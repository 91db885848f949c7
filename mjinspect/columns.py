"""Observation columns by name: the `Layout` training code reads an env's observation with.

A `Layout` holds the verified `ObsRow` of every index of the *flattened* observation (a ``Dict``
observation in its space's key order, as ``gymnasium.spaces.flatten`` and
``FlattenObservation`` lay it out) and gives each one a name built from what it reads, never
from its position:

- ``qpos.rootz``, ``qvel.bthigh`` — an ``MjData`` field, the entity, and the component when the
  entity has several (``cfrc_ext.torso.torque_x``, ``qpos.root.qw``); a joint's one angle,
  position or velocity, or a one-number sensor, has none.
- ``qpos.hinge.sin`` / ``qpos.hinge.cos`` — the two trigonometric reads of one angle;
  ``sensordata.palm_touch.gt_0`` — an indicator, 1 where the value exceeds the threshold.
- ``site_xpos.object0-robot0:grip.x`` — a difference ``a − b`` of two entities.
- ``quat.pegHead.qx``, ``euler_szyx.Object.z``, ``vel.torso.lin_x``, ``pos_in_torso.ball.x``,
  ``dist.a-b`` — a quantity MuJoCo derives (a quaternion, Euler angles, a frame velocity, a
  position in another body's frame, a distance).
- ``goal.0``, ``_target_pos.2`` — an env attribute that is not in ``MjData``.
- ``prev.<name>`` — the previous step's value of the index named ``<name>``.
- ``const.<i>``, ``unattributed.<i>`` — padding, and an index mjinspect could not attribute
  (``i`` is its index within its key).

A ``Dict`` key prefixes its indices' names (``desired_goal.goal.0``…; a nested key ``a/b`` gives
``a.b.``). Names use letters, digits and ``_ : + -`` between dots, so they are safe as CSV headers
and column labels; a name that would repeat gets ``~2``, ``~3``… Two layouts (Ant-v4 and Ant-v5)
can be joined by name: the same reading of the same element has the same name.

`Layout` is pure data: it reads no env. `mjinspect.api.layout` makes one from a live env or id.
"""

from __future__ import annotations

import csv
import dataclasses
import fnmatch
import io
import re
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjinspect.introspect.report import (
    DerivationKind,
    ObservationReport,
    ObsKeyReport,
    ObsRow,
    Transform,
    Verification,
)

__all__ = ["Layout", "Slice", "column_names"]

# Components that are the whole of an entity's element in that field: left out of names.
_SCALAR_COMPONENTS = frozenset(
    {
        "angle",
        "position",
        "velocity",
        "angular velocity",
        "torque",
        "force",
        "touch",
        "act",
        "jointpos",
        "jointvel",
    }
)
_UNSAFE = re.compile(r"[^A-Za-z0-9_:+\-]+")
_INDEX = re.compile(r"\[([^\]]*)\]")


def _segment(text: object) -> str:
    """``text`` as one name segment: runs of other characters become ``_``, none at the ends."""
    out = _UNSAFE.sub("_", str(text)).strip("_")
    return out or "_"


def _component(row: ObsRow) -> str | None:
    """A row's component as a name segment: ``qx (xyzw)`` → ``qx``, ``x in the frame of torso``
    → ``x``; None for a scalar element."""
    comp = row.component
    if comp is None or comp in _SCALAR_COMPONENTS:
        return None
    return comp.split(" ")[0]


def _attribute(source: str) -> list[str]:
    """``goal['bottom burner'][0]`` → ``goal``, ``bottom_burner``, ``0``."""
    head = source.split("[", 1)[0]
    return [_segment(head)] + [_segment(m.strip("'\"")) for m in _INDEX.findall(source)]


def _entity(row: ObsRow) -> str:
    entity = _segment(row.entity) if row.entity is not None else str(row.element)
    if row.minus is not None:
        entity += "-" + _segment(row.minus.entity)
    return entity


def _linear(row: ObsRow) -> list[str]:
    terms = row.terms or ()
    fields = {t.field for t in terms}
    comps = {t.component for t in terms}
    signed = "".join(
        ("-" if t.weight < 0 else "+") + _segment(t.entity if t.entity else t.element)
        for t in terms
    ).removeprefix("+")
    out = [fields.pop() if len(fields) == 1 else "linear", signed or "_"]
    comp = comps.pop() if len(comps) == 1 else None
    if comp is not None and comp not in _SCALAR_COMPONENTS:
        out.append(_segment(comp))
    return out


def _derived(row: ObsRow) -> list[str]:
    d = row.derivation
    assert d is not None
    label = _segment(d.label)
    if d.kind == DerivationKind.QUATERNION:
        prefix = "quat"
    elif d.kind == DerivationKind.EULER:
        prefix = f"euler_{d.axes}" if d.axes else "euler"
    elif d.kind == DerivationKind.VELOCITY:
        prefix = "vel"
    elif d.kind == DerivationKind.RELATIVE:
        prefix = f"pos_in_{_segment(d.ref_label)}"
    elif d.kind == DerivationKind.DISTANCE:
        prefix, label = "dist", f"{label}-{_segment(d.ref_label)}"
    else:
        prefix = _segment(d.kind)
    if row.derivation_minus is not None:
        label += "-" + _segment(row.derivation_minus.label)
    comp = _component(row)
    return [prefix, label] + (
        [_segment(comp)] if comp and d.kind != DerivationKind.DISTANCE else []
    )


def _own(row: ObsRow) -> list[str]:
    """A row's name segments, its key aside (``previous`` rows are named by `column_names`)."""
    t = row.transform
    if t == Transform.UNATTRIBUTED or (row.field is None and t not in _FIELDLESS):
        return ["unattributed", str(row.index)]
    if t == Transform.CONSTANT:
        return ["const", str(row.index)]
    if t == Transform.ATTRIBUTE:
        return _attribute(row.source or str(row.index))
    if t == Transform.LINEAR:
        return _linear(row)
    if t == Transform.DERIVED:
        return _derived(row)
    out = [_segment(row.field), _entity(row)]
    comp = _component(row)
    if comp is not None:
        out.append(_segment(comp))
    if t in (Transform.SIN, Transform.COS):
        out.append(t)
    if t == Transform.INDICATOR and row.threshold is not None:
        out.append("gt_" + _segment(format(row.threshold, "g")))
    return out


_FIELDLESS = frozenset(
    {
        Transform.CONSTANT,
        Transform.ATTRIBUTE,
        Transform.LINEAR,
        Transform.DERIVED,
        Transform.PREVIOUS,
    }
)


def _key_segments(key: str | None) -> list[str]:
    return [] if key is None else [_segment(part) for part in key.split("/")]


def _source(source: str | None) -> tuple[str | None, int] | None:
    """``obs[3]`` → (None, 3); ``observation[3]`` → ("observation", 3)."""
    if source is None:
        return None
    m = re.fullmatch(r"(.*)\[(\d+)\]", source)
    if m is None:
        return None
    key = None if m.group(1) == "obs" else m.group(1)
    return key, int(m.group(2))


def column_names(rows: Sequence[ObsRow]) -> tuple[str, ...]:
    """One unique, CSV-safe name per row (see the module docstring), in the rows' order."""
    own = [_own(r) for r in rows]
    where = {(r.key, r.index): i for i, r in enumerate(rows)}
    for i, row in enumerate(rows):
        if row.transform != Transform.PREVIOUS:
            continue
        src = _source(row.source)
        j = where.get(src) if src is not None else None
        if j is None or rows[j].transform == Transform.PREVIOUS:
            own[i] = ["prev", "unattributed", str(row.index)]
        else:
            other = _key_segments(rows[j].key) if rows[j].key != row.key else []
            own[i] = ["prev", *other, *own[j]]
    names: list[str] = []
    seen: dict[str, int] = {}
    for row, segments in zip(rows, own, strict=True):
        name = ".".join(_key_segments(row.key) + segments)
        count = seen.get(name, 0) + 1
        seen[name] = count
        names.append(name if count == 1 else f"{name}~{count}")
    return tuple(names)


@dataclass(frozen=True)
class Slice:
    """A contiguous run of columns that read one field (or one entity, by ``entity``):
    ``obs[start:stop]``, named ``name`` (``qpos``, ``cfrc_ext``, ``observation.site_xpos`` …;
    ``~2`` … when a name repeats), with its columns' ``names``."""

    name: str
    start: int
    stop: int
    names: tuple[str, ...]

    @property
    def slice(self) -> slice:
        return slice(self.start, self.stop)

    def __len__(self) -> int:
        return self.stop - self.start


_Criterion = str | Collection[str] | None


def _as_set(value: _Criterion) -> frozenset[str] | None:
    if value is None:
        return None
    if isinstance(value, str):
        return frozenset({value})
    return frozenset(value)


class Layout:
    """The named, verified columns of an env's flattened observation.

    Build one with `mjinspect.layout` (from an env or an id); every index has a `ObsRow` saying
    which ``MjData`` element (or env attribute, previous-step copy or constant) feeds it, and a
    stable name. ``len(layout)`` is the observation's flat size.
    """

    def __init__(
        self,
        rows: Sequence[ObsRow],
        *,
        keys: Sequence[ObsKeyReport] = (),
        names: Sequence[str] | None = None,
        verification: Verification | None = None,
        target: str | None = None,
        idle: Callable[[], np.ndarray] | np.ndarray | None = None,
        idle_steps: int | None = None,
        idle_resets: int | None = None,
    ) -> None:
        self._rows = tuple(rows)
        self._names = tuple(names) if names is not None else column_names(self._rows)
        if len(self._names) != len(self._rows):
            raise ValueError(f"names: {len(self._names)} given for {len(self._rows)} rows")
        self.keys: tuple[ObsKeyReport, ...] = tuple(keys)
        self.verification = verification
        self.target = target
        self._idle = idle
        self.idle_steps = idle_steps
        self.idle_resets = idle_resets
        self._index = {n: i for i, n in enumerate(self._names)}

    @classmethod
    def from_report(
        cls,
        report: ObservationReport,
        *,
        target: str | None = None,
        idle: Callable[[], np.ndarray] | np.ndarray | None = None,
        idle_steps: int | None = None,
        idle_resets: int | None = None,
    ) -> Layout:
        """The layout of an `ObservationReport` (``describe``'s ``observation``).

        ``dead`` is the report's proof (``ObsRow.dead``, ``dead_rule``). ``idle`` is the report's
        own idle flags when it was made with a rollout, unless a mask (or a function making one,
        with the ``idle_steps``/``idle_resets`` of its rollout) is given instead.
        """
        if idle is None and report.idle_steps is not None:
            idle = np.array([r.idle for r in report.rows], dtype=bool)
            idle_steps, idle_resets = report.idle_steps, report.idle_resets
        return cls(
            report.rows,
            keys=report.keys,
            verification=report.verification,
            target=target,
            idle=idle,
            idle_steps=idle_steps,
            idle_resets=idle_resets,
        )

    # ------------------------------------------------------------------ what it holds
    @property
    def names(self) -> tuple[str, ...]:
        """One name per flat index (see `mjinspect.columns`)."""
        return self._names

    @property
    def size(self) -> int:
        return len(self._rows)

    def __len__(self) -> int:
        return len(self._rows)

    def __repr__(self) -> str:
        what = f" of {self.target!r}" if self.target else ""
        return f"<Layout{what}: {self.size} columns>"

    @property
    def dead(self) -> np.ndarray:
        """Boolean mask: the columns proved constant by construction (no rollout is run).

        Each one's `ObsRow.dead_rule` (`dead_rules`) names the rule that proved it:
        ``constant`` (nothing in ``MjData`` or the env's attributes moves it: padding, a value
        the env writes), ``world_body`` (``cfrc_ext``, ``cvel`` or ``cinert`` of the world body,
        which MuJoCo keeps at zero), ``untouchable_body`` (``cfrc_ext`` of a body no contact,
        connect/weld equality or ``xfrc_applied`` can reach) or ``unactuated_dof``
        (``qfrc_actuator`` of a dof no actuator reaches); the proofs are in
        `mjinspect.introspect.observation.liveness`. A column that merely stayed still is
        `idle`.
        """
        return np.fromiter((r.dead for r in self._rows), dtype=bool, count=self.size)

    @property
    def dead_known(self) -> bool:
        """Always True: `dead` is the rows' proof and needs no rollout (`idle_known` says whether
        the idle columns can be told)."""
        return True

    @property
    def dead_rules(self) -> tuple[str | None, ...]:
        """Per column, the rule that proved it dead (see `dead`), None for the others."""
        return tuple(None if r.dead_rule is None else str(r.dead_rule) for r in self._rows)

    @property
    def idle_known(self) -> bool:
        """Whether this layout can tell the idle columns (made from a rollout, or able to run
        one when asked)."""
        return self._idle is not None

    @property
    def idle(self) -> np.ndarray:
        """Boolean mask: the columns not proved dead that stayed constant over a seeded
        random-policy rollout of ``idle_steps`` steps with ``idle_resets`` resets (every
        ``reset()`` and ``step()`` observation). Idle is no proof: such a column may move under
        another policy (a goal never re-drawn, a body that did not touch anything).

        The first use runs that rollout (on a copy of the env) when the layout was made without
        one; it is kept afterwards.

        Raises:
            ValueError: the layout was made without a way to run the rollout.
        """
        if self._idle is None:
            raise ValueError(
                "this layout does not know which columns are idle: make it with "
                "mjinspect.layout(env) (which runs the rollout when asked) or from a report "
                "described with rollout statistics"
            )
        if callable(self._idle):
            mask = np.asarray(self._idle(), dtype=bool)
            if mask.shape != (self.size,):
                raise ValueError(f"idle mask: shape {mask.shape}, expected ({self.size},)")
            self._idle = mask & ~self.dead
        mask = self._idle
        assert isinstance(mask, np.ndarray)
        return mask.copy()

    @property
    def rows(self) -> tuple[ObsRow, ...]:
        """The verified `ObsRow` of every flat index (``idle`` set from `idle` when known)."""
        if self._idle is None:
            return self._rows
        idle = self.idle
        return tuple(
            r if r.idle == bool(d) else dataclasses.replace(r, idle=bool(d))
            for r, d in zip(self._rows, idle, strict=True)
        )

    def index(self, name: str) -> int:
        """The flat index of the column called ``name``.

        Raises:
            ValueError: no column has that name (the message names close ones).
        """
        try:
            return self._index[name]
        except KeyError:
            raise ValueError(self._unknown("column", name, self._names)) from None

    def key_of(self, i: int) -> str | None:
        """The ``Dict`` key flat index ``i`` belongs to (None for a ``Box``)."""
        return self._row(i).key

    def _row(self, i: int) -> ObsRow:
        if not isinstance(i, (int, np.integer)) or not -self.size <= int(i) < self.size:
            raise ValueError(
                f"observation index {i!r} is out of range: this layout has indices "
                f"0..{self.size - 1}"
            )
        return self._rows[int(i)]

    # ------------------------------------------------------------------ selecting
    @staticmethod
    def _unknown(what: str, value: str, existing: Iterable[str | None]) -> str:
        import difflib

        pool = sorted({e for e in existing if e is not None})
        close = difflib.get_close_matches(value, pool, n=3)
        hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
        shown = ", ".join(pool[:40]) + (" …" if len(pool) > 40 else "")
        return f"no {what} {value!r} in this layout{hint} ({what}s: {shown or 'none'})"

    def _check(self, what: str, wanted: frozenset[str] | None, have: Iterable[str | None]) -> None:
        if wanted is None:
            return
        pool = set(have)
        for value in sorted(wanted):
            if value not in pool:
                raise ValueError(self._unknown(what, value, pool))

    def mask(
        self,
        *,
        key: _Criterion = None,
        field: _Criterion = None,
        entity: _Criterion = None,
        component: _Criterion = None,
        transform: _Criterion = None,
        name: _Criterion = None,
        dead: bool | None = None,
        idle: bool | None = None,
    ) -> np.ndarray:
        """Boolean mask of the columns `select` selects (the same arguments; none: all)."""
        rows = self._rows
        m = np.ones(self.size, dtype=bool)
        for what, wanted, get in (
            ("key", _as_set(key), lambda r: r.key),
            ("field", _as_set(field), lambda r: r.field),
            ("entity", _as_set(entity), lambda r: r.entity),
            ("component", _as_set(component), lambda r: r.component),
            ("transform", _as_set(transform), lambda r: r.transform),
        ):
            if wanted is None:
                continue
            values = [get(r) for r in rows]
            if what == "key" and all(v is None for v in values):
                raise ValueError(
                    f"no key {sorted(wanted)[0]!r}: this observation is a Box, not a Dict"
                )
            self._check(what, wanted, values)
            m &= np.fromiter((v in wanted for v in values), dtype=bool, count=self.size)
        patterns = _as_set(name)
        if patterns is not None:
            hit = np.zeros(self.size, dtype=bool)
            for pattern in sorted(patterns):
                one = np.fromiter(
                    (fnmatch.fnmatchcase(n, pattern) for n in self._names),
                    dtype=bool,
                    count=self.size,
                )
                if not one.any():
                    raise ValueError(self._unknown("column", pattern, self._names))
                hit |= one
            m &= hit
        if dead is not None:
            m &= self.dead == bool(dead)
        if idle is not None:
            m &= self.idle == bool(idle)
        return m

    def select(
        self,
        *,
        key: _Criterion = None,
        field: _Criterion = None,
        entity: _Criterion = None,
        component: _Criterion = None,
        transform: _Criterion = None,
        name: _Criterion = None,
        dead: bool | None = None,
        idle: bool | None = None,
    ) -> np.ndarray:
        """Flat indices (ascending, ``int64``) of the columns that match every criterion given.

        Each criterion is a value or a collection of values, any of which may match: ``key``
        (a ``Dict`` key, ``"a/b"`` when nested), ``field`` (``"cfrc_ext"``), ``entity``
        (``"torso"``), ``component`` (``"torque_x"``), ``transform`` (``"clip"``), ``name``
        (column names or ``fnmatch`` patterns, ``"cfrc_ext.*"``), ``dead`` (True: only the
        columns proved constant by construction, see `dead`; False: only the others), ``idle``
        (True: only the columns not proved dead that stayed still over the rollout, see `idle`;
        False: only the others).

        Examples:
            >>> import mjinspect
            >>> lay = mjinspect.layout("Ant-v5")
            >>> lay.select(field="cfrc_ext", entity="torso").tolist()
            [27, 28, 29, 30, 31, 32]

        Raises:
            ValueError: a value no column has (the message lists those that exist), or a
                selection that matches nothing.
        """
        criteria = {
            "key": key,
            "field": field,
            "entity": entity,
            "component": component,
            "transform": transform,
            "name": name,
            "dead": dead,
            "idle": idle,
        }
        m = self.mask(**criteria)  # type: ignore[arg-type]
        if not m.any():
            what = ", ".join(f"{k}={v!r}" for k, v in criteria.items() if v is not None)
            raise ValueError(f"the selection {what} matches no column (each value exists alone)")
        return np.flatnonzero(m).astype(np.int64)

    def take(self, indices: Sequence[int] | np.ndarray) -> Layout:
        """The layout of ``obs[indices]``: those columns, in that order, names unchanged.

        Raises:
            ValueError: an index out of range, or one given twice.
        """
        idx = [int(i) for i in np.asarray(indices, dtype=np.int64).reshape(-1)]
        for i in idx:
            self._row(i)
        if len(set(idx)) != len(idx):
            raise ValueError("take: an index is given twice; a layout names each column once")
        idle = self._idle
        if callable(idle):
            parent = self

            def idle_fn() -> np.ndarray:
                return parent.idle[idx]

            sub_idle: Callable[[], np.ndarray] | np.ndarray | None = idle_fn
        else:
            sub_idle = None if idle is None else idle[idx]
        return Layout(
            [self._rows[i] for i in idx],
            names=[self._names[i] for i in idx],
            verification=self.verification,
            target=self.target,
            idle=sub_idle,
            idle_steps=self.idle_steps,
            idle_resets=self.idle_resets,
        )

    def slices(self, by: str = "field") -> tuple[Slice, ...]:
        """The observation cut into contiguous runs of one ``field`` (or one ``entity``, or one
        Dict ``key``), each a `Slice` with its name and the names of its columns.

        Examples:
            >>> {s.name: (s.start, s.stop) for s in mjinspect.layout("HalfCheetah-v5").slices()}
            {'qpos': (0, 8), 'qvel': (8, 17)}

        Raises:
            ValueError: ``by`` is not ``field``, ``entity`` or ``key``.
        """
        if by not in ("field", "entity", "key"):
            raise ValueError(f"slices(by={by!r}): choose 'field', 'entity' or 'key'")
        groups: list[tuple[str, int, int]] = []
        for i, segments in enumerate(self._group_names(by)):
            if groups and groups[-1][0] == segments and groups[-1][2] == i:
                groups[-1] = (segments, groups[-1][1], i + 1)
            else:
                groups.append((segments, i, i + 1))
        seen: dict[str, int] = {}
        out = []
        for name, start, stop in groups:
            count = seen.get(name, 0) + 1
            seen[name] = count
            out.append(
                Slice(
                    name=name if count == 1 else f"{name}~{count}",
                    start=start,
                    stop=stop,
                    names=self._names[start:stop],
                )
            )
        return tuple(out)

    def _group_names(self, by: str) -> list[str]:
        out = []
        for row, name in zip(self._rows, self._names, strict=True):
            prefix = _key_segments(row.key)
            rest = name.split(".")[len(prefix) :]
            if by == "key":
                out.append(".".join(prefix) or "obs")
                continue
            if rest and rest[0] == "prev":
                head = ["prev"]
                rest = rest[1:]
            else:
                head = []
            keep = 1 if by == "field" else 2
            out.append(".".join(prefix + head + rest[:keep]))
        return out

    # ------------------------------------------------------------------ text
    def explain(self, i: int) -> str:
        """The line ``mjinspect obs`` prints for flat index ``i``, e.g.
        ``obs[27] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m``.

        Raises:
            ValueError: ``i`` is out of range.
        """
        from mjinspect.render.explain import explain

        row = self._row(i)
        if self._idle is not None and not callable(self._idle):
            row = dataclasses.replace(row, idle=bool(self._idle[int(i)]))
        return explain(row)

    def to_records(self) -> list[dict[str, Any]]:
        """One plain dict per column: ``index`` (flat), ``name``, ``key``, ``key_index``,
        ``field``, ``element``, ``entity``, ``entity_type``, ``component``, ``transform``,
        ``unit``, ``dead``, ``dead_rule`` (the rule that proved it, None), ``idle`` (None when
        not known) and ``explain`` (the one-line text)."""
        from mjinspect.render.explain import explain

        idle: np.ndarray | None = self.idle if self._idle is not None else None
        out = []
        for i, (row, name) in enumerate(zip(self._rows, self._names, strict=True)):
            d = None if idle is None else bool(idle[i])
            shown = row if d is None else dataclasses.replace(row, idle=d)
            out.append(
                {
                    "index": i,
                    "name": name,
                    "key": row.key,
                    "key_index": row.index,
                    "field": row.field,
                    "element": row.element,
                    "entity": row.entity,
                    "entity_type": row.entity_type,
                    "component": row.component,
                    "transform": row.transform,
                    "unit": row.unit,
                    "dead": row.dead,
                    "dead_rule": None if row.dead_rule is None else str(row.dead_rule),
                    "idle": d,
                    "explain": explain(shown),
                }
            )
        return out

    def to_csv(self, path: Any = None) -> str:
        """`to_records` as CSV text with a header row; also written to ``path`` (atomically)
        when given."""
        records = self.to_records()
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(records[0]) if records else ["index"])
        writer.writeheader()
        for rec in records:
            writer.writerow({k: "" if v is None else v for k, v in rec.items()})
        text = buf.getvalue()
        if path is not None:
            from mjinspect.atomic import atomic_write_text

            atomic_write_text(path, text)
        return text

    def to_dict(self, obs: Any) -> dict[str, Any]:
        """A (batch of) flat observation(s) as ``{name: column}`` — e.g. for a DataFrame.

        Raises:
            ValueError: the last axis of ``obs`` is not this layout's size.
        """
        arr = np.asarray(obs)
        if arr.ndim == 0 or arr.shape[-1] != self.size:
            raise ValueError(
                f"observation: last axis has {arr.shape[-1] if arr.ndim else 0} values, "
                f"this layout has {self.size} columns"
            )
        return {n: arr[..., i] for i, n in enumerate(self._names)}
