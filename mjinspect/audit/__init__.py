"""``mjinspect audit``: where an env's own documentation disagrees with the live env.

The documentation is the env class's docstring — the text Gymnasium's and Gymnasium-Robotics'
documentation pages are generated from (`mjinspect.audit.docstring` reads it); the truth is the
env's `EnvReport` (`mjinspect.audit.check.check_claims` holds one against the other). A class
without a docstring of its own (Gymnasium's v4 classes) is audited against the newest registered
version of the same name that has one, and the report says so.
"""

from __future__ import annotations

import hashlib
import inspect
import re
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mjinspect.audit.arguments import Measure, Probe, make_measure, make_probe
from mjinspect.audit.check import check_claims
from mjinspect.audit.check.commanded import Laws
from mjinspect.audit.docstring import read_doc
from mjinspect.audit.result import (
    AuditReport,
    AuditStatus,
    Finding,
    FindingKind,
    NotJudged,
    TableSummary,
    Unparsed,
)
from mjinspect.errors import UserError
from mjinspect.introspect.probes.resets import (
    ResetProbe,
    StateProbe,
    make_reset_probe,
    make_state_probe,
)
from mjinspect.introspect.probes.variant import Variants, make_variants
from mjinspect.introspect.report import EnvReport

__all__ = [
    "AuditReport",
    "AuditStatus",
    "Documentation",
    "Finding",
    "FindingKind",
    "NotJudged",
    "TableSummary",
    "Unparsed",
    "audit",
    "audit_of",
    "audit_report",
    "documentation",
]


@dataclass(frozen=True)
class Documentation:
    """An env's documentation and what the audit needs of its code."""

    doc: str | None  # the docstring read (None: none found)
    owner: str | None  # module.Class it belongs to
    note: str | None  # why it is another class's docstring, or why there is none
    defaults: dict[str, Any] | None  # constructor argument → the default gym.make passes
    version: str | None  # the audited id's version, "v4"
    probe: Probe | None = None  # tries an argument no signature names (audit.arguments)
    resets: ResetProbe | None = None  # measures the reset distribution (introspect.probes.resets)
    laws: Callable[[], Laws] | None = None  # reads the live env's actuator laws, on first call
    measure: Measure | None = None  # the spaces' sizes under arguments (audit.arguments)
    specs: dict[str, dict[str, Any]] | None = None  # registered id → its kwargs (check.ids)
    states: StateProbe | None = None  # element states after seeded resets (probes.resets)
    variants: Variants | None = None  # another reward variant's env (introspect.probes.variant)


def _class(entry_point: str) -> type:
    from gymnasium.envs.registration import load_env_creator

    try:
        creator = load_env_creator(entry_point)
    except (ImportError, AttributeError, ModuleNotFoundError) as exc:
        raise UserError(
            f"cannot import the env class {entry_point} ({exc}); install its package to audit it"
        ) from None
    if not isinstance(creator, type):
        raise UserError(f"{entry_point} is a function, not an env class: it has no class docstring")
    return creator


def _qualified(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def _own_doc(cls: type) -> str | None:
    doc = vars(cls).get("__doc__")
    return doc if isinstance(doc, str) and doc.strip() else None


# The classes whose ``__init__`` parameters are the framework's, not the task's: those
# `mjinspect.introspect.constructor.task_classes` leaves out of an env's constructor, here for a
# class.
FRAMEWORK_MODULES = ("gymnasium.core", "gymnasium.envs.mujoco.mujoco_env", "gymnasium.utils")


def _defaults(cls: type, spec_kwargs: dict[str, Any]) -> dict[str, Any]:
    """Every named parameter of the task's own ``__init__``s and the value ``gym.make`` gives
    it: the registration's kwarg, else the signature's default."""
    from mjinspect.introspect.constructor import plain

    out: dict[str, Any] = {}
    for owner in cls.__mro__:
        module = getattr(owner, "__module__", "") or ""
        if owner is object or module == "typing" or module.startswith(FRAMEWORK_MODULES):
            continue
        if "__init__" not in vars(owner):
            continue
        for p in inspect.signature(owner.__init__).parameters.values():
            if p.name == "self" or p.name in out or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                continue
            value = spec_kwargs.get(p.name, p.default)
            out[p.name] = None if value is inspect.Parameter.empty else plain(value)
    return out


def _laws_of(env_id: str, kwargs: dict[str, Any] | None) -> Callable[[], Laws]:
    """Reads ``env_id``'s actuator laws from a live env the first time it is called."""
    from mjinspect.introspect.laws import live_laws

    read: list[Laws] = []

    def laws() -> Laws:
        if not read:
            read.append(live_laws(env_id, kwargs))
        return read[0]

    return laws


def documentation(
    entry_point: str, env_id: str | None = None, kwargs: dict[str, Any] | None = None
) -> Documentation:
    """The docstring that documents the env of ``entry_point`` (registered as ``env_id``, made
    with ``kwargs`` for the live reads).

    Raises:
        UserError: the env's class cannot be imported, or is a function.
    """
    from gymnasium.envs.registration import parse_env_id, registry

    cls = _class(entry_point)
    spec = registry.get(env_id) if env_id else None
    spec_kwargs = dict(spec.kwargs) if spec is not None else {}
    version = None
    if env_id:
        ns, name, number = parse_env_id(env_id)
        version = None if number is None else f"v{number}"
    doc, owner, note = _own_doc(cls), _qualified(cls), None
    if doc is None and env_id:
        newer = []
        for other_id, other in registry.items():
            o_ns, o_name, o_number = parse_env_id(other_id)
            if (o_ns, o_name) != (ns, name) or o_number is None or other_id == env_id:
                continue
            if not isinstance(other.entry_point, str):
                continue
            try:
                other_cls = _class(other.entry_point)
            except UserError:
                continue
            if _own_doc(other_cls) is not None:
                newer.append((o_number, other_id, other_cls))
        if newer:
            _, other_id, other_cls = max(newer, key=lambda t: t[0])
            doc, owner = _own_doc(other_cls), _qualified(other_cls)
            note = (
                f"{_qualified(cls)} has no docstring of its own; audited against the docstring "
                f"of {other_id} ({owner}), the newest version of {name} that has one"
            )
    if doc is None:
        note = f"{_qualified(cls)} has no docstring (nor has another version of it)"
    live = env_id is not None and spec is not None
    probe = make_probe(env_id) if live and env_id else None
    measure = make_measure(env_id) if live and env_id else None
    resets = make_reset_probe(env_id) if live and env_id else None
    laws = _laws_of(env_id, kwargs) if env_id else None
    states = make_state_probe(env_id) if live and env_id else None
    variants = make_variants(env_id) if live and env_id else None
    return Documentation(
        doc,
        owner if doc else None,
        note,
        _defaults(cls, spec_kwargs),
        version,
        probe,
        resets,
        laws,
        measure,
        {k: dict(s.kwargs) for k, s in registry.items()},
        states,
        variants,
    )


def docstring_digest(doc: str) -> str:
    return hashlib.sha256(doc.encode("utf-8")).hexdigest()


def audit_report(report: EnvReport, docs: Documentation) -> AuditReport:
    """The audit of ``report`` against its documentation ``docs`` (see the module docstring)."""
    target, kwargs = report.target.id, dict(report.target.kwargs)
    if docs.doc is None:
        return AuditReport(target, kwargs, AuditStatus.NO_DOCSTRING, None, docs.note, None)
    parsed = read_doc(docs.doc)
    found = check_claims(
        report,
        parsed,
        docs.doc,
        defaults=docs.defaults,
        version=docs.version,
        probe=docs.probe,
        resets=docs.resets,
        laws=docs.laws,
        measure=docs.measure,
        specs=docs.specs,
        states=docs.states,
        variants=docs.variants,
    )
    status = AuditStatus.AUDITED
    note = docs.note
    if not found.checked:
        status = AuditStatus.NO_CLAIMS
        note = (
            f"the docstring of {docs.owner} has no table, size, info key or argument the audit "
            "reads"
        )
    counts = Counter(str(f.kind) for f in found.findings)
    return AuditReport(
        target=target,
        kwargs=kwargs,
        status=status,
        documented_by=docs.owner,
        note=note,
        docstring_sha256=docstring_digest(docs.doc),
        findings=tuple(found.findings),
        unparsed=tuple(found.unparsed),
        not_judged=tuple(found.not_judged),
        tables=tuple(found.tables),
        claims_checked=found.checked,
        counts=dict(sorted(counts.items())),
    )


def audit(
    target: str,
    *,
    kwargs: dict[str, Any] | None = None,
    cache: bool = True,
) -> AuditReport:
    """Audit a registered env's documentation against its (cached) report.

    Args:
        target: a registered env id (``"Ant-v5"``).
        kwargs: its constructor kwargs; the documentation describes the defaults, so findings
            under other kwargs can be the kwargs' doing.
        cache: reuse the report `mjinspect.describe` cached (the first audit describes).

    Raises:
        UserError: a model file, an unknown id, an env class that cannot be imported.
    """
    from mjinspect.api import describe

    if re.search(r"\.(xml|urdf|mjcf)$", target, re.I):
        raise UserError(f"'{target}' is a model file: it has no documentation; give an env id")
    report = describe(target, kwargs=kwargs, cache=cache)
    if report.target.kind != "env":
        raise UserError(f"'{target}' is not a registered env: it has no documentation to audit")
    return audit_of(report)


def audit_of(report: EnvReport) -> AuditReport:
    """The audit of an env's report against the docstring of the env's class (imported).

    An env a function makes (shimmy's dm_control ids, Meta-World's MT1) has no class docstring:
    its audit says so.

    Raises:
        UserError: the env's class cannot be imported here.
    """
    entry = report.target.entry_point
    if report.target.kind != "env":
        return AuditReport(
            report.target.id,
            {},
            AuditStatus.NO_DOCSTRING,
            None,
            "a model file has no documentation to audit",
            None,
        )
    if not entry:
        return AuditReport(
            report.target.id,
            dict(report.target.kwargs),
            AuditStatus.NO_DOCSTRING,
            None,
            "the env is made by a function, not by an env class (its registration names no "
            "class): there is no class docstring to audit",
            None,
        )
    kwargs = dict(report.target.kwargs)
    return audit_report(report, documentation(entry, report.target.id, kwargs))
