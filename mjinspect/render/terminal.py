"""The rich terminal view of a report: a body tree and tables. Model names are markup-escaped."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

from rich.cells import cell_len
from rich.console import Console, Group, RenderableType
from rich.markup import escape
from rich.panel import Panel
from rich.syntax import Syntax
from rich.table import Table
from rich.text import Text
from rich.tree import Tree

from mjinspect.introspect.report import (
    ActionReport,
    EnvReport,
    Joint,
    ModelReport,
    ObsRow,
    Options,
    RewardReport,
    Sensor,
    Tendon,
    Transform,
)
from mjinspect.render.fmt import (
    controls,
    count,
    gear,
    liveness,
    liveness_summary,
    num,
    observation_notes,
    rng,
    sentence,
    uniform,
    vec,
)
from mjinspect.render.fmt import effect as fmt_effect
from mjinspect.render.fmt import entity as fmt_entity
from mjinspect.render.fmt import obs_index as fmt_obs_index
from mjinspect.render.fmt import obs_source as fmt_obs_source
from mjinspect.render.fmt import threshold as fmt_threshold
from mjinspect.render.fmt import transform as fmt_transform


def _name(label: str, named: bool) -> str:
    return escape(label) if named else f"[italic]{escape(label)}[/] [dim](unnamed)[/]"


def _table(title: str, *columns: str) -> Table:
    table = Table(title=title, title_justify="left", title_style="bold", header_style="bold cyan")
    for c in columns:
        table.add_column(escape(c), overflow="fold")  # "field[element]" is text, not markup
    return table


# A rich markup tag as rich's own parser reads one (`rich.markup.RE_TAGS`): "[bold]" and "[/]"
# are tags, "[2]" in "qpos[2]" is text. Parsing every cell with `Text.from_markup` is 16× slower.
_TAG = re.compile(r"(\\*)\[([a-z#/@][^\[]*?)\]")


def _untag(match: re.Match[str]) -> str:
    backslashes = len(match.group(1))
    kept = "\\" * (backslashes // 2)  # each pair of backslashes prints as one
    if backslashes % 2:  # an escaped "[": printed as text
        return f"{kept}[{match.group(2)}]"
    return kept


def cell_width(cell: object) -> int:
    """Width in terminal cells of a table cell's longest line as rich prints it: its markup tags
    (``[bold]``, ``[/]``) take no room, escaped brackets (``\\[b]``) print as text, ``qpos[2]``
    is text, and wide characters count as rich counts them; 0 for a cell that is not a string
    (a renderable)."""
    if not isinstance(cell, str):
        return 0
    return max((cell_len(_TAG.sub(_untag, line)) for line in cell.split("\n")), default=0)


# A column whose longest cell is at most this wide is never wrapped (``qpos[2]``, ``torque_x``,
# ``[-1, 1]``): a narrow terminal shrinks the long columns (names, notes) instead.
SHORT_CELL = 16
HEADER_WORD = 8  # a header word longer than this may be cut to keep the cells below it whole


def _shrink(widths: list[int], floors: list[int], excess: int) -> int:
    """Take up to ``excess`` columns of room from ``widths``, none below its floor, each in
    proportion to its room; returns the excess left."""
    room = [max(0, w - f) for w, f in zip(widths, floors, strict=True)]
    total = sum(room)
    if excess <= 0 or total == 0:
        return excess
    cut = min(excess, total)
    for i, r in enumerate(room):
        take = min(r, -(-cut * r // total), excess)  # ceiling share, so the cut is met
        widths[i] -= take
        excess -= take
    return excess


def fit_columns(table: Table, *, width: int | None = None, cap: int = 60) -> Table:
    """Give every column a fixed width from its longest cell (at most ``cap``).

    Rich otherwise measures every cell of every column, which for a 500-joint table costs more
    than the whole report. When the table is wider than ``width`` (the console's), room is taken
    first from headers longer than their cells (the header wraps), then from columns of long cells
    (names, notes) down to `SHORT_CELL`, and only then from every column, so that short cells —
    addresses, components, units, numbers — stay whole as long as they can.
    """
    headers, cells_w = [], []
    for column in table.columns:
        cells = getattr(column, "_cells", None)
        if cells is None or any(not isinstance(c, str) for c in cells):
            return table  # a renderable cell: leave the table to rich
        header = Text.from_markup(str(column.header)).plain
        headers.append((len(header), max((len(w) for w in header.split()), default=0)))
        cells_w.append(max((cell_width(c) for c in cells), default=0))
    fitted = [max(1, min(max(h, c), cap)) for (h, _), c in zip(headers, cells_w, strict=True)]
    if width is not None:
        # one space of padding either side of each column and one rule after it, plus the first
        excess = sum(fitted) + 3 * len(fitted) + 1 - width
        # a header wraps at its spaces: its longest word and the cells below it stay whole
        cell_floor = [
            max(1, min(max(c, word), cap)) for (_, word), c in zip(headers, cells_w, strict=True)
        ]
        excess = _shrink(fitted, cell_floor, excess)
        excess = _shrink(fitted, [min(w, SHORT_CELL) for w in cell_floor], excess)
        _shrink(fitted, [1] * len(fitted), excess)
    for column, w in zip(table.columns, fitted, strict=True):
        column.width = w
    return table


def body_tree(m: ModelReport) -> Tree:
    def label(i: int) -> str:
        b = m.bodies[i]
        joints = ", ".join(f"{escape(m.joints[j].label)} ({m.joints[j].type})" for j in b.joints)
        geoms = ", ".join(f"{g.type}" for g in b.geoms)
        parts = [f"[bold]{_name(b.label, b.named)}[/]", f"{num(b.mass)} kg"]
        if joints:
            parts.append(f"[green]joints[/] {joints}")
        if geoms:
            parts.append(f"[blue]geoms[/] {geoms}")
        if b.sites:
            parts.append("[magenta]sites[/] " + ", ".join(escape(s.label) for s in b.sites))
        return " · ".join(parts)

    root = Tree(label(0))

    def grow(node: Tree, i: int) -> None:
        for c in m.bodies[i].children:
            grow(node.add(label(c)), c)

    grow(root, 0)
    return root


def _head_panel(r: EnvReport) -> Panel:
    """The target, the versions, the model's counts, its kwargs and where its physics is."""
    c = r.model.counts
    head = (
        f"[bold]{escape(r.target.id)}[/]  ({r.target.kind})\n"
        + "  ".join(f"{k} {escape(v)}" for k, v in r.versions.items())
        + f"\nbodies {c.nbody}  joints {c.njnt}  nq {c.nq}  nv {c.nv}  actuators {c.nu}  "
        f"geoms {c.ngeom}  sites {c.nsite}  tendons {c.ntendon}  sensors {c.nsensor}"
    )
    if r.target.kwargs:
        head += "\nkwargs " + ", ".join(f"{k}={v!r}" for k, v in r.target.kwargs.items())
    if r.target.physics is not None:
        n = r.target.substeps
        steps = f"; one env.step = {n} MuJoCo step{'s' if n != 1 else ''}" if n else ""
        head += f"\nphysics at {escape(r.target.physics)}{steps}"
    return Panel(head, title="mjinspect describe", expand=False)


def _options_table(o: Options) -> Table:
    """Timestep, the env's frame skip and step limit, integrator, solver and gravity."""
    opts = _table("Options", "option", "value")
    opts.add_row("timestep", f"{num(o.timestep)} s")
    if o.frame_skip is not None:
        opts.add_row("frame_skip", str(o.frame_skip))
        opts.add_row("dt = timestep × frame_skip", f"{num(o.dt)} s")
    if o.max_episode_steps is not None:
        opts.add_row("max episode steps", str(o.max_episode_steps))
    for x in o.episode_limits:
        how = "confirmed" if x.confirmed else "not confirmed"
        if x.ended_there is not None:
            how += f"; {count(x.ended_there, 'rollout episode')} ended there"
        if x.longer:
            how += f", {x.longer} lasted longer: it does not decide"
        opts.add_row(f"  limit {escape(x.source)}", f"{x.steps} ({how})")
    opts.add_row("integrator", o.integrator)
    opts.add_row("solver", f"{o.solver} ({o.iterations} it, tol {num(o.tolerance)})")
    opts.add_row("cone / jacobian", f"{o.cone} / {o.jacobian}")
    opts.add_row("gravity", f"{vec(o.gravity)} m/s²")
    return opts


def _joints_table(joints: Sequence[Joint]) -> Table:
    """Each joint: its body, addresses and widths in qpos and qvel, range, damping and the rest."""
    t = _table(
        "Joints",
        "id",
        "joint",
        "type",
        "body",
        "qpos adr",
        "w",
        "dof adr",
        "w",
        "range",
        "range°",
        "damping",
        "armature",
        "stiffness",
        "friction",
    )
    for j in joints:
        t.add_row(
            str(j.id),
            _name(j.label, j.named),
            j.type,
            escape(j.body_label),
            str(j.qpos_adr),
            str(j.qpos_width),
            str(j.dof_adr),
            str(j.dof_width),
            rng(j.range) + ("" if j.range is None else (" m" if j.type == "slide" else " rad")),
            rng(j.range_deg),
            uniform(j.damping),
            uniform(j.armature),
            num(j.stiffness),
            uniform(j.frictionloss),
        )
    return t


def _actuator_renderables(m: ModelReport, note: str | None) -> list[RenderableType]:
    """The actuators in ctrl order, after the action-order warning ``note`` if any."""
    out: list[RenderableType] = []
    if note:
        out.append(Panel(escape(note), title="⚠ action order", border_style="yellow"))
    t = _table(
        "Actuators (ctrl order)",
        "ctrl",
        "actuator",
        "target",
        "qpos adr",
        "dof adr",
        "gear",
        "ctrlrange",
        "forcerange",
        "generalized force",
        "dyn/gain/bias",
    )
    for a in m.actuators:
        gen = rng(a.generalized_force_range)
        if a.generalized_force_range is not None:
            gen += f" {a.force_unit}"
        t.add_row(
            controls(a.ctrl_adr, a.ctrl_num),
            _name(a.label, a.named),
            f"{a.target_type} {escape(a.target)}",
            num(a.target_qpos_adr),
            num(a.target_dof_adr),
            gear(a.gear),
            rng(a.ctrlrange),
            rng(a.forcerange),
            gen,
            f"{a.dyntype}/{a.gaintype}/{a.biastype}",
        )
    out.append(t)
    return out


def _tendons_table(tendons: Sequence[Tendon]) -> Table:
    """Each tendon's kind, path (with a fixed tendon's coefficients) and range."""
    t = _table("Tendons", "id", "tendon", "kind", "path", "range")
    for td in tendons:
        path = " → ".join(
            f"{e.type} {escape(e.target)}" + ("" if e.coef is None else f"×{num(e.coef)}")
            for e in td.path
        )
        t.add_row(str(td.id), _name(td.label, td.named), td.kind, path, rng(td.range))
    return t


def _sensors_table(sensors: Sequence[Sensor]) -> Table:
    """Each sensor's type, the object it reads, and its slice of ``sensordata``."""
    t = _table("Sensors", "id", "sensor", "type", "object", "dim", "adr")
    for s in sensors:
        t.add_row(
            str(s.id),
            _name(s.label, s.named),
            s.type,
            f"{s.object_type} {escape(s.object)}",
            str(s.dim),
            str(s.adr),
        )
    return t


def _constraints_table(m: ModelReport) -> Table:
    """Equality constraints, then contact pairs and exclusions."""
    t = _table("Equality constraints and contact rules", "kind", "name", "type", "first", "second")
    for e in m.equalities:
        t.add_row("equality", escape(e.label), e.type, escape(e.obj1), escape(e.obj2))
    for cr in m.contacts:
        t.add_row(f"contact {cr.kind}", escape(cr.label), "-", escape(cr.first), escape(cr.second))
    return t


def _model_renderables(r: EnvReport) -> list[RenderableType]:
    """The model section: head, options, body tree, then the tables of what the model has."""
    m = r.model
    out: list[RenderableType] = [_head_panel(r), _options_table(m.options)]
    out.append(Panel(body_tree(m), title="Body tree", title_align="left", expand=False))
    if m.joints:
        out.append(_joints_table(m.joints))
    if m.actuators:
        # an env's warning comes from its action layout; a model file's actions are its ctrl
        note = None
        if r.action is not None and r.action.order_differs:
            note = r.action.order_note
        elif r.target.kind != "env" and m.action_order_differs:
            note = m.action_order_note
        out += _actuator_renderables(m, note)
    if m.tendons:
        out.append(_tendons_table(m.tendons))
    if m.sensors:
        out.append(_sensors_table(m.sensors))
    if m.equalities or m.contacts:
        out.append(_constraints_table(m))
    return out


def obs_table(
    rows: list[ObsRow] | tuple[ObsRow, ...],
    *,
    title: str = "Observation layout",
    stats: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
    names: Sequence[str] | None = None,
) -> Table:
    """The observation layout as a table; ``names``: the rows' column names
    (`mjinspect.columns`), shown beside the index when given."""
    columns = ["index", "field[element]", "entity", "component", "transform", "unit", "dead / idle"]
    if names is not None:
        columns.insert(1, "name")
    if stats is not None:
        columns += ["mean", "std"]
    t = _table(title, *columns)
    for position, row in enumerate(rows):
        if row.transform == Transform.UNATTRIBUTED:
            src, entity = "[red]unattributed[/]", "-"
        else:
            src = escape(fmt_obs_source(row))
            entity = escape(fmt_entity(row.entity_type, row.entity))
        cells = [
            escape(fmt_obs_index(row)),
            src,
            entity,
            escape(row.component or "-"),
            escape(fmt_transform(row)),
            escape(row.unit),
            f"[yellow]{escape(liveness(row))}[/]" if row.dead else escape(liveness(row)),
        ]
        if names is not None:
            cells.insert(1, escape(names[position]))
        if stats is not None:
            cells += [num(stats[0][position]), num(stats[1][position])]
        t.add_row(*cells)
    return t


def _action_renderables(act: ActionReport) -> list[RenderableType]:
    """The action layout: the actuator table when every index is its ``ctrl`` entry, else what
    each index writes; then how it was probed."""
    out: list[RenderableType] = []
    if act.note is not None:
        out.append(Panel(escape(act.note), title="⚠ action probing", border_style="yellow"))
    if act.identity:
        t = _table(
            "Action layout",
            "action",
            "actuator",
            "target",
            "qpos adr",
            "dof adr",
            "bounds",
            "gear",
            "generalized force",
        )
        for a in act.rows:
            gen = rng(a.generalized_force_range)
            if a.generalized_force_range is not None:
                gen += f" {a.force_unit}"
            t.add_row(
                str(a.index),
                escape(a.actuator or "-"),
                f"{a.target_type} {escape(a.target or '-')}",
                num(a.qpos_adr),
                num(a.dof_adr),
                rng((a.low, a.high)),
                "-" if a.gear is None else gear(a.gear),
                gen,
            )
    else:
        t = _table("Action layout", "action", "bounds", "mapping", "writes")
        for a in act.rows:
            writes = [fmt_effect(e) for e in a.effects]
            if a.unexplained:
                writes.append(f"moves {', '.join(a.unexplained)} in a way no fit explains")
            t.add_row(
                str(a.index), rng((a.low, a.high)), a.mapping, escape("\n".join(writes) or "-")
            )
    out.append(t)
    if act.set_each_step:
        lines = "\n".join(fmt_effect(e) for e in act.set_each_step)
        out.append(f"Set by every step whatever the action:\n{escape(lines)}")
    v = act.verification
    if v is not None:
        status = "[green]verified[/]" if v.ok else "[red]FAILED[/]"
        what = "each index i is written to ctrl\\[i] unchanged" if act.identity else "probed"
        failed = f"; not rebuilt: {escape(', '.join(v.failed))}" if v.failed else ""
        out.append(
            f"Action layout {status} ({what}): {act.probes} env.step calls stopped before the "
            f"physics advanced, rebuilt on {v.vectors} action vectors, largest error "
            f"{num(v.max_abs_error, 3)}{failed}."
        )
    return out


def _reward_terms(rw: RewardReport) -> list[RenderableType]:
    """The info terms that sum to the reward (or fail to), with the sum check."""
    out: list[RenderableType] = []
    t = _table("Reward terms", "term", "weight kwarg", "weight", "mean", "std", "min", "max")
    for term in rw.terms:
        s = term.stats
        t.add_row(
            escape(term.key),
            escape(term.weight_kwarg or "-"),
            num(term.weight),
            num(s.mean),
            num(s.std),
            num(s.min),
            num(s.max),
        )
    s = rw.reward_stats
    t.add_row("[bold]reward[/]", "", "", num(s.mean), num(s.std), num(s.min), num(s.max))
    out.append(t)
    sc = rw.sum_check
    ok = "[green]sum to the reward[/]" if sc.ok else "[red]do NOT sum to the reward[/]"
    const = f" plus a constant {num(sc.constant)}" if sc.constant else ""
    note = f" {escape(sc.note)}" if sc.note else ""
    out.append(
        f"Terms {ok}{const} over {sc.steps} steps (largest residual "
        f"{num(sc.max_abs_residual, 3)}).{note}"
    )
    return out


def _reward_explained(rw: RewardReport) -> list[RenderableType]:
    """A reward that is not a sum of info terms: goal-conditioned, info values, or nothing."""
    out: list[RenderableType] = []
    goal = rw.goal
    if goal is not None and goal.parts:
        t = _table(
            "Goal-conditioned reward (compute_reward probed)",
            "goal key",
            "size",
            "kind",
            "form",
            "threshold",
            "reached",
            "not reached",
        )
        for part in goal.parts:
            t.add_row(
                escape(part.key or "-"),
                str(part.size),
                part.kind,
                escape(part.form or "-"),
                fmt_threshold(part),
                num(part.reached),
                num(part.not_reached),
            )
        out.append(t)
    title = "Info values (not reward terms)" if rw.info_values else "Reward"
    t = _table(title, "info key" if rw.info_values else "", "mean", "std", "min", "max")
    for value in rw.info_values:
        s = value.stats
        t.add_row(escape(value.key), num(s.mean), num(s.std), num(s.min), num(s.max))
    s = rw.reward_stats
    t.add_row("[bold]reward[/]", num(s.mean), num(s.std), num(s.min), num(s.max))
    out.append(t)
    out.append(escape(sentence(rw.summary)))
    return out


def reward_renderables(rw: RewardReport) -> list[RenderableType]:
    """The reward section: terms and their sum check, or what else the reward was found to be;
    what could not be computed; termination and reset facts."""
    out: list[RenderableType] = []
    out += _reward_terms(rw) if rw.kind == "terms" else _reward_explained(rw)
    for problem in rw.not_computed:
        out.append(f"[yellow]Not computed[/]: {escape(problem)}")
    term = rw.termination
    facts = [f"terminate_when_unhealthy {num(term.terminate_when_unhealthy)}"]
    facts += [f"{k} {v}" for k, v in term.healthy_ranges.items()]
    facts += [
        f"max_episode_steps {num(term.max_episode_steps)}",
        f"reset_noise_scale {num(term.reset_noise_scale)}",
        f"early termination {num(100 * term.early_termination_fraction, 3)}% of "
        f"{term.episodes} random episodes",
    ]
    out.append(Panel(escape("; ".join(facts)), title="Termination and reset", expand=False))
    return out


def _env_renderables(r: EnvReport) -> list[RenderableType]:
    out: list[RenderableType] = []
    if r.observation is not None:
        o = r.observation
        v = o.verification
        status = "[green]verified[/]" if v.ok else "[red]FAILED[/]"
        stats = (r.stats.mean, r.stats.std) if r.stats is not None else None
        out.append(obs_table(o.rows, title=f"Observation layout ({o.size})", stats=stats))
        out.append(
            f"Layout {status}: rebuilt from MjData on {v.states} random states, largest error "
            f"{num(v.max_abs_error, 3)}; {o.unattributed} unattributed; "
            f"{escape(liveness_summary(o))}."
        )
        out.extend(escape(line) for line in observation_notes(o))
    if r.action is not None:
        out += _action_renderables(r.action)
    if r.reward is not None:
        out += reward_renderables(r.reward)
    if r.stats is not None:
        s = r.stats
        lengths = s.episode_lengths
        mean_len = num(sum(lengths) / len(lengths)) if lengths else "-"
        flattened = ""
        if s.key:  # a Dict observation: its keys in the order the statistics flatten them
            sizes: dict[str, int] = {}
            for key in s.key:
                sizes[key] = sizes.get(key, 0) + 1
            flattened = (
                " Dict observation flattened in key order: "
                + ", ".join(f"{escape(k)} ({n})" for k, n in sizes.items())
                + "."
            )
        out.append(
            f"Random policy: {s.steps} steps (seed {s.seed}), {len(lengths)} episodes, "
            f"mean length {mean_len}, {num(s.steps_per_second, 3)} env steps/s.{flattened}"
            + (f" [yellow]The rollout stopped early[/]: {escape(s.stopped)}." if s.stopped else "")
        )
    return out


def _source_renderables(r: EnvReport) -> list[RenderableType]:
    if r.reward is None or not r.reward.source:
        return []
    return [
        Panel(
            Syntax(text, "python", theme="ansi_dark", word_wrap=True),
            title=escape(name),
            title_align="left",
        )
        for name, text in r.reward.source.items()
    ]


def render(report: EnvReport, console: Console, *, source: bool = False) -> None:
    """Print the whole report to ``console``; ``source`` adds the env's observation/reward code."""
    parts = [*_model_renderables(report), *_env_renderables(report)]
    parts = [fit_columns(p, width=console.width) if isinstance(p, Table) else p for p in parts]
    if source:
        parts += _source_renderables(report)
    elif report.reward is not None and report.reward.source:
        names = ", ".join(report.reward.source)
        parts.append(f"[dim]Source of {escape(names)}: add --source, or use --format markdown.[/]")
    console.print(Group(*parts))


def print_lines(
    lines: list[str], console: Console, *, style: Callable[[str], str] = escape
) -> None:
    for line in lines:
        console.print(style(line))


def catalog_table(rows: list) -> Table:
    """The ``mjinspect list`` table (rows are ``CatalogRow``); a Dict observation's size is its
    keys' together, marked ``dict``; the last column says what ``describe`` needs beside the id."""
    t = _table(
        "Registered MuJoCo envs",
        "id",
        "obs",
        "act",
        "bodies",
        "joints",
        "actuators",
        "dt (s)",
        "max steps",
        "describe with / note",
    )
    for r in rows:
        task = "".join(f" {k}={v}" for k, v in r.kwargs.items())
        label = escape(r.id) + (f"[dim]{escape(task)}[/]" if task else "")
        if r.buildable:
            t.add_row(
                label,
                num(r.obs_dim) + (" dict" if r.obs_keys else ""),
                num(r.action_dim),
                num(r.nbody),
                num(r.njnt),
                num(r.nu),
                num(r.dt),
                num(r.max_episode_steps),
                escape(r.flags),
            )
        else:
            t.add_row(
                f"[dim]{label}[/]",
                "-",
                "-",
                "-",
                "-",
                "-",
                "-",
                num(r.max_episode_steps),
                f"[yellow]not buildable[/]: {escape(r.reason or '')}",
            )
    return t
