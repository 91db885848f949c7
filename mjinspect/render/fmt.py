"""Number, range and text formatting shared by the terminal and Markdown renderers."""

from __future__ import annotations

import html
import json
import math
import re
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol, SupportsFloat

from mjinspect.introspect.report import DerivationKind, Transform

if TYPE_CHECKING:  # annotations only: importing fmt stays cheap and needs no report
    from mjinspect.introspect.report import (
        ActionEffect,
        Derivation,
        GoalShape,
        ObservationReport,
        ObsRow,
    )


class MeanStd(Protocol):
    """What `stat` formats: a mean and its standard deviation over seeds (None for one seed),
    e.g. a bench ``Stat``."""

    @property
    def mean(self) -> float: ...

    @property
    def std(self) -> float | None: ...


def count(n: int, noun: str) -> str:
    """``1 run``, ``2 runs``: a count with its noun in the singular or the plural."""
    return f"{n} {noun}{'s' if n != 1 else ''}"


def num(x: SupportsFloat | None, digits: int = 4) -> str:
    """A number (a Python or numpy one) in at most ``digits`` significant digits; ``-`` for
    None."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    value = float(x)
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value == 0:
        return "0"
    text = f"{value:.{digits}g}"
    if "e+" in text and abs(value) < 1e9:  # 23000, not 2.3e+04
        return f"{value:.0f}"
    return text


def threshold(part: GoalShape) -> str:
    """A sparse goal reward's switch: ``≤ 0.05`` (reached at the threshold), ``< 0.3`` (not),
    the bare number when that is unknown, ``-`` for none; ``part`` is a ``GoalShape``."""
    if part.threshold is None:
        return "-"
    signs: dict[bool | None, str] = {True: "≤ ", False: "< "}
    compare = signs.get(part.inclusive, "")
    return compare + num(part.threshold)


def sentence(text: str) -> str:
    """``text`` with its first letter upper-case."""
    return text[:1].upper() + text[1:]


def stat(value: MeanStd | None, digits: int = 1) -> str:
    """A mean ± std over seeds: ``-133.2 ± 12.0``; the mean alone for one seed; ``n/a`` for None.

    ``value`` is anything with ``mean`` and ``std`` (None for one seed), e.g. a bench ``Stat``.
    """
    if value is None:
        return "n/a"
    if value.std is None:
        return f"{value.mean:.{digits}f}"
    return f"{value.mean:.{digits}f} ± {value.std:.{digits}f}"


def measured(value: SupportsFloat | None, digits: int = 3) -> str:
    """A machine-dependent measurement, marked so that ``site build --check`` masks it."""
    return f'<span class="mji-measured" title="measured while building">{num(value, digits)}</span>'


def yaml(value: str | float | None) -> str:
    """A YAML scalar for ``value`` (JSON strings are YAML)."""
    return json.dumps(value, ensure_ascii=False)


def transform(row: ObsRow) -> str:
    """An observation row's transform with its parameters: ``clip [-1, 1]``, ``scale × 0.5``,
    ``difference − xpos[12] (target)``, ``offset + 0.5``, ``env attribute goal[0]``, or
    ``unattributed: why`` (``row`` is an ``ObsRow``), then what ``step()`` adds to it
    (`step_path`)."""
    return _transform(row) + step_path(row)


def step_path(row: ObsRow) -> str:
    """What ``step()`` does to an index after the observer (``row`` an ``ObsRow``):
    ``"; step() clips to [-0.525, 0.525]"``, ``"; step() adds noise ± 0.01"``, or ``""``."""
    text = ""
    if row.step_clip is not None:
        text += f"; step() clips to {rng(row.step_clip)}"
    if row.step_noise:
        text += f"; step() adds noise ± {num(row.step_noise, 3)}"
    return text


def _transform(row: ObsRow) -> str:
    kind = row.transform
    if kind == Transform.UNATTRIBUTED:
        return f"unattributed: {row.note}" if row.note else kind
    if kind == Transform.CONSTANT:
        return f"constant {num(row.offset)}"
    if kind == Transform.ATTRIBUTE:
        return f"env attribute {row.source}"
    if kind == Transform.PREVIOUS:
        return f"previous step's {row.source}"
    if kind == Transform.DERIVED and row.derivation is not None:
        return derived(row)
    if kind == Transform.LINEAR and row.terms:
        text = " ".join(
            f"{'−' if t.weight < 0 else '+'} {num(abs(t.weight))}·{t.field}[{t.element}]"
            f" ({t.entity})"
            for t in row.terms
        ).removeprefix("+ ")
        if row.offset is not None:
            text += f" {'−' if row.offset < 0 else '+'} {num(abs(row.offset))}"
        return text
    text = kind
    if row.clip is not None:
        text += f" {rng(row.clip)}"
    if row.threshold is not None:
        text += f" > {num(row.threshold)}"
    if row.minus is not None:
        text += f" − {row.minus.field}[{row.minus.element}] ({row.minus.entity})"
    if row.scale is not None:
        text += f", then × {num(row.scale)}" if row.minus is not None else f" × {num(row.scale)}"
    if row.offset is not None:
        text += f" {'−' if row.offset < 0 else '+'} {num(abs(row.offset))}"
    if row.noise:
        text += f" (noise ± {num(row.noise, 3)})"
    return text


def derivation(d: Derivation) -> str:
    """A derived quantity (a ``Derivation``): ``velocity of site object0 (lin_x)``,
    ``Euler angles (rxyz) of site object0: x``, ``position of body left_hand in the frame of body
    torso: x``, ``distance from body rightclaw to body leftclaw``."""
    who = entity(d.obj_type, d.label)
    ref = entity(d.ref_type, d.ref_label) if d.ref_label is not None else None
    if d.kind == DerivationKind.VELOCITY:
        part = ("ang_x", "ang_y", "ang_z", "lin_x", "lin_y", "lin_z")[d.component]
        return f"velocity of {who} ({part}, Jacobian · qvel)"
    if d.kind == DerivationKind.EULER:
        return f"Euler angles ({d.axes}) of {who}: {'xyz'[d.component]}"
    if d.kind == DerivationKind.QUATERNION:
        assert d.axes is not None, "a quaternion derivation names its component order"
        return f"quaternion ({d.axes}) of {who}: q{d.axes[d.component]}"
    if d.kind == DerivationKind.RELATIVE:
        return f"position of {who} in the frame of {ref}: {'xyz'[d.component]}"
    return f"distance from {who} to {ref}"


def derived(row: ObsRow) -> str:
    """A ``derived`` row's transform: the quantity, less another, times a scale, clipped
    (ValueError for a row without a ``derivation``)."""
    if row.derivation is None:
        raise ValueError(f"observation row {row.index} is not a derived row")
    text = derivation(row.derivation)
    if row.derivation_minus is not None:
        text = f"{text} − {derivation(row.derivation_minus)}"
    if row.scale is not None:
        text = (
            f"({text}) × {num(row.scale)}"
            if row.derivation_minus is not None
            else (f"{text} × {num(row.scale)}")
        )
    if row.clip is not None:
        text = f"clip({text}, {num(row.clip[0])}, {num(row.clip[1])})"
    return text


# What each `DeadRule` proves, in words (the rules: `mjinspect.introspect.observation.liveness`).
DEAD_RULE_TEXT = {
    "constant": "nothing in MjData or the env's attributes moves it, and it stayed constant "
    "over every reset and step of the rollout",
    "world_body": "cfrc_ext, cvel or cinert of the world body, which MuJoCo keeps at zero",
    "untouchable_body": "cfrc_ext of a body that no contact, connect/weld equality or "
    "xfrc_applied can reach",
    "unactuated_dof": "qfrc_actuator of a dof that no actuator reaches",
}


def liveness(row: ObsRow) -> str:
    """``dead (constant)``, ``dead (world_body)``… for an index proved dead, with its rule;
    ``idle`` for one that merely stayed still along the rollout; empty for a live one."""
    if row.dead:
        return f"dead ({row.dead_rule})" if row.dead_rule is not None else "dead"
    return "idle" if getattr(row, "idle", False) else ""


def liveness_summary(o: ObservationReport) -> str:
    """One sentence: how many indices are dead and by which rules, how many idle and in what
    rollout, e.g. ``2 dead, proved (constant: 2); 30 idle (constant over 1000 random steps with
    11 resets, not proved)``."""
    rules: dict[str, int] = {}
    for row in o.rows:
        if row.dead:
            rules[str(row.dead_rule)] = rules.get(str(row.dead_rule), 0) + 1
    dead = f"{o.dead} dead"
    if rules:
        dead += ", proved (" + ", ".join(f"{k}: {n}" for k, n in sorted(rules.items())) + ")"
    if o.idle_steps is None:
        return dead + "; idle not known (no rollout)"
    resets = f" with {o.idle_resets} resets" if o.idle_resets is not None else ""
    return f"{dead}; {o.idle} idle (constant over {o.idle_steps} random steps{resets}, not proved)"


def observation_notes(o: ObservationReport) -> list[str]:
    """What an observation report says beyond its rows (an ``ObservationReport``): how the
    observation was read, its ``Dict`` keys, fields the env could not be probed in, notes."""
    lines = []
    if o.observer:
        lines.append(f"Read with {o.observer}.")
    keys = [k for k in o.keys if k.name is not None]
    if keys:
        parts = []
        for k in keys:
            part = f"{k.name} {k.offset}–{k.offset + k.size - 1} ({k.size}"
            part += f", {k.unattributed} unattributed" if k.unattributed else ""
            part += f", {k.outside_bounds} left the space's bounds" if k.outside_bounds else ""
            parts.append(part + ")")
        lines.append("Keys in the flattened observation: " + "; ".join(parts) + ".")
    box = [k for k in o.keys if k.name is None and k.outside_bounds]
    for k in box:
        lines.append(
            f"{k.outside_bounds} indices left the observation space's bounds in the rollout: "
            "the space is not a true range of this env's observations."
        )
    for item in o.not_probed:
        lines.append(f"Not probed (the env's code raised on random values): {item}.")
    lines.extend(o.notes)
    return lines


def _spans(indices: list[int]) -> list[tuple[int, int]]:
    """Consecutive runs of ``indices``: ``[0, 1, 2, 5]`` → ``[(0, 2), (5, 5)]``."""
    out: list[tuple[int, int]] = []
    for i in indices:
        if out and i == out[-1][1] + 1:
            out[-1] = (out[-1][0], i)
        else:
            out.append((i, i))
    return out


def _span_text(key: str | None, lo: int, hi: int) -> str:
    name = f"{key}" if key is not None else "index"
    if key is None:
        return f"index {lo}" if lo == hi else f"indices {lo}–{hi}"
    return f"{name}[{lo}]" if lo == hi else f"{name}[{lo}–{hi}]"


def row_notes(o: ObservationReport) -> list[str]:
    """What the rows of an observation report are, said in words for the kinds a table reads
    badly: previous-step copies (a frame stack), constants (padding), env attributes (a goal,
    and where it is drawn), and each note the rows carry, over runs of consecutive indices."""
    groups: dict[tuple[str | None, ...], list[int]] = {}
    for row in o.rows:
        what: tuple[str | None, ...]
        if row.transform == Transform.PREVIOUS:
            what = (Transform.PREVIOUS, row.key, "")
        elif row.transform == Transform.CONSTANT:
            what = (Transform.CONSTANT, row.key, num(row.offset))
        elif row.transform == Transform.ATTRIBUTE:
            what = (
                Transform.ATTRIBUTE,
                row.key,
                (row.source or "").rsplit("[", 1)[0],
                row.note or "",
            )
        elif row.note:
            what = ("note", row.key, row.note)
        else:
            continue
        groups.setdefault(what, []).append(row.index)
    lines = []
    by_index = {(row.key, row.index): row for row in o.rows}
    for what, indices in groups.items():
        kind, key = what[0], what[1]
        for lo, hi in _spans(indices):
            span = _span_text(key, lo, hi)
            first, last = by_index[(key, lo)], by_index[(key, hi)]
            if kind == Transform.PREVIOUS:
                src = first.source if lo == hi else f"{first.source} … {last.source}"
                lines.append(f"{span}: the previous step's {src} (a frame stack).")
            elif kind == Transform.CONSTANT:
                lines.append(f"{span}: constant {what[2]} (padding: no state moves it).")
            elif kind == Transform.ATTRIBUTE:
                src = first.source if lo == hi else f"{first.source} … {last.source}"
                extra = f"; {what[3]}" if what[3] else ""
                lines.append(f"{span}: the env's attribute {src}{extra}.")
            else:
                lines.append(f"{span}: {what[2]}.")
    return lines


def obs_index(row: ObsRow) -> str:
    """An observation row's index, with its ``Dict`` key when it has one: ``desired_goal[2]``."""
    return f"{row.key}[{row.index}]" if row.key is not None else str(row.index)


def obs_source(row: ObsRow) -> str:
    """``field[element]``, ``-`` for a row fed by no ``MjData`` field, ``unattributed``."""
    if row.field is not None:
        return f"{row.field}[{row.element}]"
    return "unattributed" if row.transform == Transform.UNATTRIBUTED else "-"


def _entry(
    field: str, element: int, entity_type: str | None, label: str | None, *extra: str | None
) -> str:
    """``mocap_pos[0] (body mocap, x, m)``: an ``MjData`` entry and what it is."""
    about = [entity(entity_type, label)] if label is not None else []
    about += [str(x) for x in extra if x not in (None, "", "-")]
    return f"{field}[{element}]" + (f" ({', '.join(about)})" if about else "")


def _signed(terms: Sequence[str | tuple[float, str]]) -> str:
    """``x + 0.5 - 2·a`` from ``["x", (0.5, ""), (-2.0, "a")]``; a term's factor 1 is left out."""
    text = ""
    for k, term in enumerate(terms):
        negative, part = False, term
        if isinstance(term, tuple):
            coef, what = term
            negative = coef < 0
            size = num(abs(coef))
            part = size if not what else what if abs(coef) == 1 else f"{size}·{what}"
        if k == 0:
            text = f"-{part}" if negative else str(part)
        else:
            text += f" {'-' if negative else '+'} {part}"
    return text


def effect(e: ActionEffect) -> str:
    """What one action index does to one ``MjData`` entry (``e`` is an ``ActionEffect``):
    ``mocap_pos[0] (body mocap, x, m) = clip(mocap_pos[0] + 0.01·a, [-0.5, 0.5])``,
    ``ctrl[3] (actuator A_ARRz → joint ARRz, gear 1) = 0.5 + 1.5·a``; ``a`` is the action
    entry."""
    terms: list[str | tuple[float, str]] = []
    if e.base is not None:
        b = e.base
        if (b.field, b.element) == (e.field, e.element):
            terms.append(f"{b.field}[{b.element}]")
        else:
            terms.append(_entry(b.field, b.element, b.entity_type, b.entity, b.component))
    if e.offset_varies:
        terms.append("c")
    elif e.offset != 0 or not terms and e.scale == 0:
        terms.append((e.offset, ""))
    if e.scale != 0:
        terms.append((e.scale, "a"))
    text = _signed(terms)
    if e.clip is not None:
        text = f"clip({text}, {rng(e.clip)})"
    if e.shared_with:
        text += f" (plus the terms of action {', '.join(str(i) for i in e.shared_with)})"
    if e.offset_varies:
        text += f"; c = {num(e.offset)} after the reset, changing with the env's state"
    who = entity(e.entity_type, e.entity) if e.entity is not None else None
    if who is not None and e.target is not None:  # an actuator: what it drives, with its gear
        who = f"{who} → {entity(e.target_type, e.target)}"
    drive = f"gear {gear(e.gear)}" if e.gear is not None else None
    head = _entry(e.field, e.element, None, who, e.component, drive, e.unit)
    return f"{head} = {text}"


def entity(entity_type: str | None, label: str | None) -> str:
    """``joint hip_1``; a label that already says its kind stays ``body 4 (child of aux_1)``."""
    if label is None:
        return "-"
    if entity_type is None or label.startswith(f"{entity_type} "):
        return label
    return f"{entity_type} {label}"


def rng(pair: Sequence[float] | None, digits: int = 4) -> str:
    """``[lo, hi]`` or ``-`` when unlimited."""
    if pair is None:
        return "-"
    return f"[{num(pair[0], digits)}, {num(pair[1], digits)}]"


def vec(values: Sequence[float] | None, digits: int = 3) -> str:
    if values is None:
        return "-"
    return "(" + ", ".join(num(v, digits) for v in values) + ")"


def gear(values: Sequence[float]) -> str:
    """An actuator's gear: the scalar when only its first entry is set (joints, tendons)."""
    if not any(values[1:]):
        return num(values[0])
    return vec(values)


def controls(adr: int, n: int) -> str:
    """An actuator's ``ctrl`` indices: ``3``, or ``0–2`` for one with several controls."""
    return str(adr) if n == 1 else f"{adr}–{adr + n - 1}"


def uniform(values: Sequence[float], digits: int = 4) -> str:
    """One value when all entries agree (per-dof damping of a free joint), else the tuple."""
    if not values:
        return "-"
    if all(v == values[0] for v in values):
        return num(values[0], digits)
    return vec(values, digits)


_MD_SPECIAL = re.compile(r"([\\`*_{}\[\]|#!])")


def _tuples(value: object) -> object:
    if isinstance(value, (list, tuple)):
        return tuple(_tuples(v) for v in value)
    return value


def md(text: object) -> str:
    """Escape text for a Markdown table cell and for the HTML it becomes.

    HTML metacharacters become entities (so ``<script>`` renders as text) and Markdown
    punctuation is backslash-escaped (so ``*bold*`` or a ``|`` stays literal). A list reads
    like a tuple, ``(0.2, 1.0)``: a report read back from its JSON holds lists where the live
    one held tuples, and both must read the same.
    """
    escaped = html.escape(str(_tuples(text)), quote=False)
    # "~" (strikethrough) as an entity: Python-Markdown, unlike CommonMark, keeps a "\~" as is
    return _MD_SPECIAL.sub(r"\\\1", escaped).replace("~", "&#126;").replace("\n", " ")


_AFTER_SEPARATOR = re.compile(r"(?<=[._])(?=.)")
# a word with punctuation a browser may break at ("-", "/", "]["), but for the escapes' "\\"
_PUNCTUATED = re.compile(r"[^\s<>]*[^\w\s.<>\\][^\s<>]*")


def breakable(escaped: str) -> str:
    """Escaped text (`md`'s) with a ``<wbr>`` after each ``.`` and ``_``, the only places a
    browser may then break an identifier (CSS ``word-break: keep-all`` in the tables), and each
    word with other punctuation (``a-b``, ``goal['x'][0]``) held on one line:
    ``qpos.<wbr>root\\_<wbr>x``."""
    parts = _AFTER_SEPARATOR.split(escaped)
    return "<wbr>".join(_PUNCTUATED.sub(_held, p) for p in parts)


def _held(match: re.Match[str]) -> str:
    return f'<span class="mji-nobr">{match.group(0)}</span>'


_ATTR_PLAIN = re.compile(r"[A-Za-z0-9 .-]")


def attr(text: object) -> str:
    """Text for a quoted HTML attribute inside a Markdown table cell: every character but ASCII
    letters, digits, space, ``.`` and ``-`` as a numeric character reference, so that no quote,
    ``<``, ``&``, Markdown punctuation or the cell's ``|`` survives, and the attribute still reads
    the text unchanged (``element.dataset``)."""
    return "".join(c if _ATTR_PLAIN.fullmatch(c) else f"&#{ord(c)};" for c in str(text))


def code(text: object) -> str:
    """Inline code span that survives any content (backticks inside, HTML)."""
    s = str(text).replace("\n", " ")
    ticks = "`"
    while ticks in s:
        ticks += "`"
    pad = " " if s.startswith("`") or s.endswith("`") else ""
    return f"{ticks}{pad}{s}{pad}{ticks}"
