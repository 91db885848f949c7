"""Markdown through jinja2 templates (``templates/``); every model name passes the ``md`` filter."""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Any

import jinja2

from mjinspect.columns import column_names
from mjinspect.introspect.report import EnvReport
from mjinspect.render import fmt


@cache
def environment() -> jinja2.Environment:
    """The one jinja2 environment for generated text: StrictUndefined, shared filters."""
    root = resources.files("mjinspect.templates")
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(root)),
        undefined=jinja2.StrictUndefined,
        autoescape=jinja2.select_autoescape(enabled_extensions=("html", "htm", "xml")),
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters.update(
        num=fmt.num,
        rng=fmt.rng,
        vec=fmt.vec,
        gear=fmt.gear,
        controls=fmt.controls,
        effect=fmt.effect,
        entity=fmt.entity,
        transform=fmt.transform,
        step_path=fmt.step_path,
        uniform=fmt.uniform,
        md=fmt.md,
        attr=fmt.attr,
        code=fmt.code,
        count=fmt.count,
        stat=fmt.stat,
        threshold=fmt.threshold,
        sentence=fmt.sentence,
        measured=fmt.measured,
        yaml=fmt.yaml,
        obs_index=fmt.obs_index,
        obs_source=fmt.obs_source,
        observation_notes=fmt.observation_notes,
        liveness=fmt.liveness,
        liveness_summary=fmt.liveness_summary,
        row_notes=fmt.row_notes,
        column_names=column_names,
        wbr=_wbr,
        ident=_ident,
        command=_command,
    )
    env.globals["dead_rules"] = fmt.DEAD_RULE_TEXT  # what each rule proves, for the tables
    env.globals["unindexed"] = _unindexed
    return env


# The site's Markdown becomes HTML (Python-Markdown): its pages set ``break_names`` so a name in a
# table may break after a "." or "_" and nowhere else; the describe command's Markdown stays plain.
@jinja2.pass_context
def _wbr(context: jinja2.runtime.Context, escaped: str) -> str:
    """Escaped text (`fmt.md`'s) with ``<wbr>`` break points on the site, unchanged elsewhere."""
    return fmt.breakable(escaped) if context.get("break_names") else escaped


@jinja2.pass_context
def _ident(context: jinja2.runtime.Context, text: object) -> str:
    """An identifier as code: ``<code>`` with ``<wbr>`` break points on the site, a code span
    elsewhere."""
    if context.get("break_names"):
        return f"<code>{fmt.breakable(fmt.md(text))}</code>"
    return fmt.code(text)


@jinja2.pass_context
def _command(context: jinja2.runtime.Context, text: object) -> str:
    """A shell command as code: on the site each word is held on one line, so a narrow cell
    breaks it between words and never inside ``--config`` or ``ddpg-all``; a code span
    elsewhere."""
    if context.get("break_names"):
        words = str(text).split()
        return (
            "<code>"
            + " ".join(f'<span class="mji-nobr">{fmt.md(w)}</span>' for w in words)
            + "</code>"
        )
    return fmt.code(text)


# The site's search index would otherwise hold every table cell (8 MB over the atlas) and show a
# whole table as the snippet of a hit; its pages set ``unindex_tables`` so a table's section
# heading carries Material's ``data-search-exclude`` (attr_list), and the names are found in the
# compact list at the top of the page instead (``site/names.md.j2``).
@jinja2.pass_context
def _unindexed(context: jinja2.runtime.Context) -> str:
    """The attr_list that keeps a heading's section out of the site's search index, or ``""``
    outside the site (the describe command's Markdown)."""
    return " { data-search-exclude }" if context.get("unindex_tables") else ""


def render(template: str, **context: Any) -> str:
    """Render ``template`` (a path under ``templates/``) with ``context``."""
    return environment().get_template(template).render(**context)


def describe_markdown(report: EnvReport) -> str:
    """The whole describe report as Markdown."""
    return render("describe.md.j2", r=report)
