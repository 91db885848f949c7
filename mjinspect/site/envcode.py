"""What a task page says of the env's code: the ``gym.make`` call that builds it (with the import
that registers its id), the constructor's arguments with their defaults, the values this page's
id is made with and their annotations, and the env's own description quoted from its docstring.

Read from the installed package (signatures and docstrings, no env is built) and stored beside
each report as ``<out>/reports/<family>/<slug>.code.json`` with the versions of mjinspect and of
the package it was read from. A build where the package is not importable (Meta-World beside
mujoco 4), or where the family was not measured to build on the installed MuJoCo, keeps the
stored file, as the stored audits do (`mjinspect.audit.stored`), so pages render the same from
committed files everywhere.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import json
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mjinspect.errors import UserError
from mjinspect.introspect.report import EnvReport, from_jsonable, to_jsonable

REPORTS = "reports"
SUFFIX = ".code.json"


@dataclass(frozen=True)
class Argument:
    """One named parameter of the env's constructor (its ``__init__``s, or the function
    ``gym.make`` calls). Values are Python literals as text (``0.5``, ``'ant.xml'``), an object
    by its type (``<DMCEnv>``)."""

    name: str
    default: str | None  # None: the parameter has no default (required)
    value: str | None  # what ``gym.make`` passes for this page: its kwargs, the id's, the default
    given_by: str  # where ``value`` comes from: page, registration or default
    annotation: str | None  # as written in the signature; None where there is none


@dataclass(frozen=True)
class QuoteLine:
    """One line of a quoted docstring: prose (Markdown kept, HTML escaped outside code spans),
    a heading of the docstring (shown demoted, as bold text), a code line (literal) or a blank."""

    kind: str  # text, heading, code or blank
    text: str


@dataclass(frozen=True)
class Quote:
    """The env's description, quoted from its class docstring."""

    owner: str  # module.Class whose docstring it is
    package: str  # the distribution and version it was read from: ``gymnasium 1.4.0``
    section: str | None  # the docstring section quoted (``Description``); None: its 1st paragraph
    lines: tuple[QuoteLine, ...]
    note: str | None = None  # why it is another class's docstring (a v4 class has none)


@dataclass(frozen=True)
class EnvCode:
    """What a task page shows of the env's code."""

    env_id: str
    kwargs: dict[str, Any]  # the page's kwargs (its report's)
    imports: tuple[str, ...]  # the modules whose import registers the id (``gymnasium_robotics``)
    make_kwargs: tuple[tuple[str, str], ...]  # the page's kwargs as ``(name, literal)``
    creator: str  # module.qualname of what ``gym.make`` calls
    creator_kind: str  # ``class`` or ``function``
    arguments: tuple[Argument, ...]
    quote: Quote | None
    no_quote: str | None  # why there is no quote

    @property
    def fence(self) -> str:
        """A code fence longer than any run of backticks in the ``gym.make`` call."""
        runs = [len(r) for _, v in self.make_kwargs for r in re.findall(r"`+", v)]
        return "`" * max([3, *(n + 1 for n in runs)])


@dataclass(frozen=True)
class StoredCode:
    """An `EnvCode` and the versions it was read with (mjinspect's and its package's)."""

    versions: dict[str, str]
    code: EnvCode


# --------------------------------------------------------------------------- reading the code


def literal(value: Any) -> str:
    """A constructor value as Python source text; an object (not plain data) by its type."""
    from mjinspect.introspect.constructor import plain

    shown = plain(value)
    if isinstance(shown, str) and not isinstance(value, str):
        return shown  # ``<DMCEnv>``: named, not a string
    return repr(shown)


def _registering_modules(env_id: str) -> tuple[str, ...]:
    """The modules to import (and ``gym.register_envs``) before ``gym.make(env_id)``: the
    ``families.toml`` package of its family, or the package its id's prefix names."""
    from mjinspect.introspect import families

    by_pypi = {p.pypi: p for p in families.packages()}
    package = families.package_claiming(env_id)
    if package is None:
        return ()
    return (by_pypi.get(package.pypi, package).module,)


def _spec(env_id: str, modules: tuple[str, ...]) -> Any:
    import gymnasium as gym

    for module in modules:
        importlib.import_module(module)
    return gym.spec(env_id)


def _creator(spec: Any) -> Callable[..., Any]:
    from gymnasium.envs.registration import load_env_creator

    entry = spec.entry_point
    return load_env_creator(entry) if isinstance(entry, str) else entry


def _qualified(obj: Any) -> str:
    obj = obj.func if isinstance(obj, functools.partial) else obj
    return f"{obj.__module__}.{obj.__qualname__}"


def _passed_on(init: Any) -> set[str]:
    """The keywords an ``__init__`` passes by name to another ``__init__`` (its base's): those
    parameters of the base are fixed by the class, not arguments of the env."""
    import ast
    import textwrap

    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(init)))
    except (OSError, TypeError, SyntaxError):
        return set()
    return {
        kw.arg
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "__init__"
        for kw in node.keywords
        if kw.arg is not None
    }


def _signatures(creator: Any) -> Iterable[tuple[inspect.Signature, set[str]]]:
    """The signatures whose named parameters are the constructor's, each with the names its
    subclasses fix: the task's own ``__init__``s of a class (framework classes left out, as the
    audit leaves them), down the MRO while each passes on ``**kwargs``; else the function's."""
    from mjinspect.audit import FRAMEWORK_MODULES

    if not isinstance(creator, type):
        yield (
            inspect.signature(creator.func if isinstance(creator, functools.partial) else creator),
            set(),
        )
        return
    fixed: set[str] = set()
    for owner in creator.__mro__:
        module = getattr(owner, "__module__", "") or ""
        if owner is object or module == "typing" or module.startswith(FRAMEWORK_MODULES):
            continue
        if "__init__" not in vars(owner):
            continue
        sig = inspect.signature(owner.__init__)
        yield sig, set(fixed)
        if not any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
            return  # no other parameter reaches a base
        fixed |= _passed_on(owner.__init__)


def _annotation(param: inspect.Parameter) -> str | None:
    if param.annotation is inspect.Parameter.empty:
        return None
    text = param.annotation
    return text if isinstance(text, str) else inspect.formatannotation(text)


def arguments(creator: Any, registered: dict[str, Any], page: dict[str, Any]) -> list[Argument]:
    """The constructor's named parameters, each with its default, the value ``gym.make`` passes
    (``page``'s kwargs, else ``registered``: the id's and a partial's bound ones, else the
    default) and its annotation."""
    bound = dict(creator.keywords) if isinstance(creator, functools.partial) else {}
    registered = bound | registered
    out: dict[str, Argument] = {}
    for sig, fixed in _signatures(creator):
        for p in sig.parameters.values():
            if p.name in ("self", *out, *fixed) or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                continue
            default = None if p.default is p.empty else literal(p.default)
            if p.name in page:
                value, source = literal(page[p.name]), "page"
            elif p.name in registered:
                value, source = literal(registered[p.name]), "registration"
            else:
                value, source = default, "default"
            out[p.name] = Argument(p.name, default, value, source, _annotation(p))
    return list(out.values())


_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_SETEXT = re.compile(r"^\s*(=+|-+)\s*$")
_CODE_SPAN = re.compile(r"(`+)(.+?)\1")
_FENCE = re.compile(r"^\s*(```+|~~~+)\s*(\{?)")


def _escape_prose(text: str) -> str:
    """HTML metacharacters as entities outside code spans (in one they show as written); an
    admonition marker at the start of a line escaped, so it stays text."""
    import html

    out, last = [], 0
    for m in _CODE_SPAN.finditer(text):
        out += [html.escape(text[last : m.start()], quote=False), m.group(0)]
        last = m.end()
    out.append(html.escape(text[last:], quote=False))
    escaped = "".join(out)
    return "\\" + escaped if escaped.lstrip().startswith(("!!!", "???")) else escaped


def _section(lines: list[str]) -> tuple[str | None, list[str]]:
    """The docstring's ``Description`` section (its heading left out), else its first paragraph
    of prose."""
    for i, line in enumerate(lines):
        m = _HEADING.match(line)
        if m and m.group(2).strip().lower() == "description":
            level = len(m.group(1))
            body = []
            for nxt in lines[i + 1 :]:
                h = _HEADING.match(nxt)
                if h and len(h.group(1)) <= level:
                    break
                body.append(nxt)
            return m.group(2).strip(), body
    paragraph: list[str] = []
    for line in lines:
        if _HEADING.match(line) or not line.strip():
            if paragraph:
                break
            continue
        paragraph.append(line)
    return None, paragraph


def quote_lines(doc: str) -> tuple[str | None, tuple[QuoteLine, ...]]:
    """The section quoted from ``doc`` (see `_section`) and its lines, made safe to show inside
    a blockquote: headings (ATX or setext) become ``heading`` lines, fenced code ``code`` lines,
    a MyST directive (```` ```{figure} ````, whose files the site does not have) is left out, and
    prose keeps its Markdown with HTML escaped outside code spans."""
    section, raw = _section(inspect.cleandoc(doc).splitlines())
    out: list[QuoteLine] = []
    fence: str | None = None
    directive = False
    for line in raw:
        m = _FENCE.match(line)
        if fence is not None:
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                fence = None
            elif not directive:
                out.append(QuoteLine("code", line))
            continue
        if m:
            fence, directive = m.group(1), bool(m.group(2))
            continue
        h = _HEADING.match(line)
        if h:
            out.append(QuoteLine("heading", _escape_prose(h.group(2))))
        elif _SETEXT.match(line) and out and out[-1].kind == "text":
            out[-1] = QuoteLine("heading", out[-1].text)
        elif not line.strip():
            out.append(QuoteLine("blank", ""))
        else:
            out.append(QuoteLine("text", _escape_prose(line)))
    return section, _spaced(out)


def _spaced(lines: list[QuoteLine]) -> tuple[QuoteLine, ...]:
    """``lines`` with a blank around each heading and each run of code lines (so a heading is
    its own paragraph and code is not read as the paragraph's continuation), none doubled,
    none at either end."""
    out: list[QuoteLine] = []
    for line in lines:
        previous = out[-1].kind if out else "blank"
        starts_block = line.kind == "heading" or (line.kind == "code" and previous != "code")
        ends_block = previous == "heading" or (previous == "code" and line.kind != "code")
        if previous != "blank" and line.kind != "blank" and (starts_block or ends_block):
            out.append(QuoteLine("blank", ""))
        if line.kind != "blank" or (out and out[-1].kind != "blank"):
            out.append(line)
    while out and out[-1].kind == "blank":
        out.pop()
    return tuple(out)


def _package_of(owner: str) -> str:
    import importlib.metadata

    from mjinspect.audit.stored import module_distributions

    top = owner.split(".")[0]
    dists = module_distributions().get(top, [])
    if not dists:
        return top
    return f"{dists[0]} {importlib.metadata.version(dists[0])}"


def _quote(report: EnvReport) -> tuple[Quote | None, str | None]:
    from mjinspect.audit import documentation

    entry = report.target.entry_point
    if not entry:
        return None, "the env is made by a function, not by an env class: it has no class docstring"
    try:
        docs = documentation(entry, report.target.id, dict(report.target.kwargs))
    except UserError as exc:
        return None, str(exc)
    if docs.doc is None or docs.owner is None:
        return None, docs.note
    section, lines = quote_lines(docs.doc)
    if not lines:
        return None, f"the docstring of {docs.owner} has no description"
    return Quote(docs.owner, _package_of(docs.owner), section, lines, docs.note), None


def env_code(report: EnvReport) -> EnvCode:
    """What the page of ``report`` (an env's) shows of its code, read from the installed package.

    Raises:
        UserError: the id does not resolve here (its package is not installed).
    """
    env_id, page = report.target.id, dict(report.target.kwargs)
    modules = _registering_modules(env_id)
    try:
        spec = _spec(env_id, modules)
        creator = _creator(spec)
    except Exception as exc:  # noqa: BLE001 - a package missing or broken here: the stored copy
        raise UserError(f"{env_id} does not resolve here ({type(exc).__name__}: {exc})") from None
    quote, no_quote = _quote(report)
    return EnvCode(
        env_id=env_id,
        kwargs=page,
        imports=modules,
        make_kwargs=tuple((k, literal(v)) for k, v in page.items()),
        creator=_qualified(creator),
        creator_kind="class" if isinstance(creator, type) else "function",
        arguments=tuple(arguments(creator, dict(spec.kwargs), page)),
        quote=quote,
        no_quote=no_quote,
    )


# --------------------------------------------------------------------------- the store


def code_path(out: Path, family: str, slug: str) -> Path:
    return out / REPORTS / family / f"{slug}{SUFFIX}"


def read_code(out: Path, family: str, slug: str) -> StoredCode | None:
    """The stored code of a task, or None when there is none (or it is not readable)."""
    try:
        text = code_path(out, family, slug).read_text(encoding="utf-8")
        return from_jsonable(StoredCode, json.loads(text))
    except (OSError, ValueError, TypeError):
        return None


def _versions(code: EnvCode) -> dict[str, str]:
    from mjinspect import __version__

    out = {"mjinspect": __version__}
    top = code.creator.split(".")[0]
    package = _package_of(code.creator)
    if package != top:
        name, version = package.split(" ", 1)
        out[name] = version
    return out


def stored_code(report: EnvReport) -> StoredCode:
    """`env_code` of ``report`` with the versions it was read with (see `env_code`)."""
    code = env_code(report)
    return StoredCode(_versions(code), code)


def _dump(stored: StoredCode) -> str:
    return json.dumps(to_jsonable(stored), ensure_ascii=False, indent=1) + "\n"


def refresh_codes(out: str | Path, tasks: Iterable[tuple[str, str]]) -> dict[str, str]:
    """(Re)read the code of each ``(family, slug)`` task with a stored report under ``out``,
    writing its file only when the content changes; a task of a family not measured to build
    on the installed MuJoCo, or whose id does not resolve here, keeps its stored file.

    Returns:
        ``{family/slug: why}`` of the tasks not read here.
    """
    from mjinspect.atomic import atomic_write_text
    from mjinspect.audit.stored import not_built_here

    root = Path(out)
    kept: dict[str, str] = {}
    for family, slug in tasks:
        report_file = root / REPORTS / family / f"{slug}.json"
        why = not_built_here(family)
        if why is None and not report_file.is_file():
            why = "no stored report"
        if why is None:
            try:
                report = from_jsonable(EnvReport, json.loads(report_file.read_bytes()))
                stored = stored_code(report)
            except UserError as exc:
                why = str(exc)
        if why is not None:
            kept[f"{family}/{slug}"] = why
            continue
        target = code_path(root, family, slug)
        text = _dump(stored)
        if not target.is_file() or target.read_text(encoding="utf-8") != text:
            atomic_write_text(target, text)
    return kept
