"""The reward section's claims (`mjinspect.audit.reward`) against the report's reward.

- a term's weight argument and its default, against ``report.reward.terms`` (``weight_kwarg``,
  ``weight``) and ``report.reward.weights``; its sign ("A negative reward"), against the term's
  values over the rollout (the info value the sum check adds); a "fixed value" against them too;
- the total's formula against the sum check (``report.reward.sum_check``): which info terms sum
  to the reward, their signs and the constant;
- ``frame_skip``/``frametime``/``dt`` against the model's options;
- a goal reward's sparse values and threshold, dense form and per-task count against
  ``report.reward.goal`` (measured by calling ``compute_reward`` at chosen distances);
- the values of a whole reward ("10 for success and -0.1 otherwise") against the rollout's.

A claim about another reward variant than the audited id's (``reward_type``) is judged on that
variant's env when the audit can build it (`mjinspect.audit.check.dense`), else not judged; one
under another condition, or that a later version's note explains, is not judged; nor is one whose
truth the report does not measure.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit import history as hist
from mjinspect.audit import reward as rw
from mjinspect.audit.check.common import Checked, Where, num_text
from mjinspect.audit.check.dense import check_variant_goal, check_variant_terms
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.probes.variant import Variants
from mjinspect.introspect.report import EnvReport, GoalKind, RewardKind, RewardTerm

SPACE = "reward"
_GENERIC = {"reward", "cost", "penalty", "bonus", "weight"}
_TOL = 1e-9


def _close(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return False
    return math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-12)


def _stem(name: str) -> str:
    """A term's name without the words every term has: ``quad_ctrl_cost`` → ``quadctrl``."""
    return "".join(w for w in name.lower().split("_") if w and w not in _GENERIC)


def term_of(
    report: EnvReport, name: str, kwarg: str | None
) -> tuple[RewardTerm | None, str | None]:
    """The report's term a documented term names, and how it was tied: by its info key (or a
    key the sum check found equal to it), by its weight argument, or by its name's stem (one
    term only); (None, None) when none is."""
    r = report.reward
    assert r is not None
    by_key = {t.key: t for t in r.terms}
    key = r.sum_check.aliases.get(name, name)
    if key in by_key:
        return by_key[key], "info key"
    if kwarg is not None:
        tied = [t for t in r.terms if t.weight_kwarg == kwarg]
        if len(tied) == 1:
            return tied[0], f"weight argument {kwarg}"
    stem = _stem(name)
    if stem:
        like = [
            t
            for t in r.terms
            if (s := _stem(t.key)) and (s.startswith(stem) or stem.startswith(s) or s in stem)
        ]
        if len(like) == 1:
            return like[0], "name"
    return None, None


def _later_note(
    later: Sequence[hist.VersionNote], names: Sequence[str], *, fixes: bool, keys: bool = True
) -> hist.VersionNote | None:
    """The later version's note that explains a claim on ``names`` (a term, its argument, its
    info key): one that adds, removes, restores or changes it (``fixes``: or fixes it); with
    ``keys`` False only a note naming it backquoted, not as an info key. One about the reward
    function ("now always includes `contact_cost`") is preferred."""
    kinds = ("added", "removed", "restored", "renamed", "replaced", "other", "excluded")
    kinds += ("fixed",) if fixes else ()
    found = [
        n
        for n in later
        if n.kind in kinds
        and any(name and (name in n.names or (keys and name in n.info_keys)) for name in names)
    ]
    return min(found, key=lambda n: "reward function" not in n.text.lower(), default=None)


def _variant(report: EnvReport) -> str | None:
    value = report.target.kwargs.get("reward_type", report.constructor.get("reward_type"))
    return str(value).lower() if isinstance(value, str) else None


def _other_variant(a: Checked, claim: Any, words: str, variant: str | None) -> bool:
    """Whether ``claim`` speaks of another reward variant than the id's (then not judged)."""
    said = getattr(claim, "variant", None)
    if said is None or variant is None or said == variant:
        return False
    a.not_judged.append(NotJudged(claim.line, words, _why_other(said, variant)))
    return True


def _why_other(said: str, variant: str | None) -> str:
    return f"said of the `{said}` reward variant; this id's reward_type is '{variant}'"


def _value_of(report: EnvReport, kwarg: str, defaults: Mapping[str, Any] | None) -> Any:
    """A weight argument's default as the env has it: the value in effect when the audited id
    does not set it, else the constructor's default; None when unknown."""
    r = report.reward
    assert r is not None
    if kwarg not in report.target.kwargs and kwarg in r.weights:
        return r.weights[kwarg]
    if defaults is not None and kwarg in defaults:
        return defaults[kwarg]
    return None


def _check_term(
    a: Checked,
    report: EnvReport,
    c: rw.TermClaim,
    defaults: Mapping[str, Any] | None,
    later: Sequence[hist.VersionNote],
) -> str | None:
    """The claims of one term's bullet; returns the info key it is tied to."""
    where = Where(c.line, c.section)
    term, how = term_of(report, c.name, c.weight.kwarg if c.weight else None)
    names = [c.name] + ([c.weight.kwarg] if c.weight else []) + ([term.key] if term else [])
    if c.weight is not None:
        note = _later_note(later, [c.weight.kwarg], fixes=False)
        value = _value_of(report, c.weight.kwarg, defaults)
        retied = (
            term is not None
            and term.weight_kwarg not in (None, c.weight.kwarg)
            and how != f"weight argument {c.weight.kwarg}"
        )
        if note is not None:
            a.not_judged.append(NotJudged(c.line, c.weight.words, hist.cite(note)))
        elif value is None or c.weight.default is None or not isinstance(value, (int, float)):
            if not retied:  # else the finding below says which argument weights it
                why = f"the env has no argument {c.weight.kwarg}"
                a.not_judged.append(NotJudged(c.line, c.weight.words, why))
        else:
            a.checked += 1
            if not _close(float(value), c.weight.default):
                a.find(
                    FindingKind.REWARD_WEIGHT,
                    Where(c.weight.line or c.line, c.section),
                    f"{c.name}: {c.weight.words}",
                    f"{c.weight.kwarg} is {num_text(float(value))} in the env",
                    space=SPACE,
                )
        tie = term is not None and how != f"weight argument {c.weight.kwarg}"
        if tie and note is None and term is not None and term.weight_kwarg is not None:
            a.checked += 1
            if term.weight_kwarg != c.weight.kwarg:
                a.find(
                    FindingKind.REWARD_WEIGHT,
                    Where(c.weight.line or c.line, c.section),
                    f"{c.name}: {c.weight.words}",
                    f"info[{term.key!r}] is weighted by {term.weight_kwarg}",
                    space=SPACE,
                )
    if not (c.negative or c.fixed):
        return term.key if term else None
    words = c.negative or "a reward of fixed value"
    note = _later_note(later, names, fixes=True)
    if term is None:
        why = "no info term of the report is tied to it (by key, weight argument or name)"
        a.not_judged.append(NotJudged(c.line, f"{c.name}: {words}", why))
        return None
    if note is not None:
        a.not_judged.append(NotJudged(c.line, f"{c.name}: {words}", hist.cite(note)))
        return term.key
    s = term.stats
    if c.negative:
        a.checked += 1
        if s.max > _TOL:
            a.find(
                FindingKind.REWARD_SIGN,
                Where(c.negative_line or c.line, c.section),
                f"{c.name}: {c.negative}",
                f"info[{term.key!r}], which the reward adds, reached +{num_text(s.max)} "
                f"(range {num_text(s.min)} to {num_text(s.max)} over the rollout)",
                space=SPACE,
            )
    if c.fixed and c.weight is not None:
        value = _value_of(report, c.weight.kwarg, defaults)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            a.checked += 1
            seen = {s.min, s.max}
            if not (_close(s.max, float(value)) and seen <= {0.0, s.max}):
                a.find(
                    FindingKind.REWARD_VALUE,
                    where,
                    f"{c.name}: a reward of fixed value {c.weight.kwarg}",
                    f"info[{term.key!r}] ranged {num_text(s.min)} to {num_text(s.max)}; "
                    f"{c.weight.kwarg} is {num_text(float(value))}",
                    space=SPACE,
                )
    return term.key


def _condition_holds(report: EnvReport, f: rw.FormulaClaim, version: str | None) -> bool | None:
    """Whether the formula's condition holds for the audited id (None: unconditional or not
    known)."""
    if not f.condition:
        return None
    if f.version is not None and version is not None and f.version != version:
        return False
    for kw, said in f.condition.items():
        have = report.target.kwargs.get(kw, report.constructor.get(kw))
        if have is None:
            return None
        ok, value = ds.parse_default(f"`{said}`")
        if not ok or value != have:
            return False
    return True


def _check_formula(
    a: Checked,
    report: EnvReport,
    f: rw.FormulaClaim,
    tied: Mapping[str, str],
    kwargs_of: Mapping[str, str],
    later: Sequence[hist.VersionNote],
    superseded: int | None,
) -> None:
    r = report.reward
    assert r is not None
    sc = r.sum_check
    if superseded is not None:
        why = f"the formula of line {superseded}, said under this id's arguments, applies instead"
        a.not_judged.append(NotJudged(f.line, f.words, why))
        return
    if r.kind is not RewardKind.TERMS or not sc.ok or not sc.terms:
        why = "the report finds no info terms that sum to the reward"
        a.not_judged.append(NotJudged(f.line, f.words, why))
        return
    names = [n for _, n in f.terms] + [kwargs_of.get(n, "") for _, n in f.terms]
    note = None if f.condition else _later_note(later, names, fixes=False, keys=False)
    if note is not None:
        a.not_judged.append(NotJudged(f.line, f.words, hist.cite(note)))
        return
    keys: dict[str, str] = {}
    for _, name in f.terms:
        key = tied.get(name)
        if key is None:
            term, _how = term_of(report, name, kwargs_of.get(name))
            key = term.key if term else None
        if key is not None:
            keys[name] = key
    unknown = [n for _, n in f.terms if n not in keys]
    summed = set(sc.terms)
    stats = {t.key: t.stats for t in r.terms}
    problems: list[str] = []
    for sign, name in f.terms:
        key = keys.get(name)
        if key is None:
            continue
        if key not in summed:
            problems.append(f"{name} (info[{key!r}]) is not summed")
        elif sign < 0 and key in stats and stats[key].max > _TOL:
            problems.append(f"−{name}: info[{key!r}], added, reached +{num_text(stats[key].max)}")
    if not unknown:
        extra = [k for k in sc.terms if k not in keys.values()]
        if extra:
            problems.append(f"it also adds {', '.join(extra)}")
        if not _close(f.constant, sc.constant) and abs(f.constant - sc.constant) > 1e-6:
            problems.append(f"its constant is {num_text(sc.constant)}")
    if unknown and not problems:
        a.not_judged.append(
            NotJudged(f.line, f.words, f"no info term is tied to {', '.join(unknown)}")
        )
        return
    a.checked += 1
    if problems:
        a.find(
            FindingKind.REWARD_FORMULA,
            Where(f.line, f.section),
            f.words,
            f"reward = {' + '.join(sc.terms)}"
            + (f" + {num_text(sc.constant)}" if abs(sc.constant) > 1e-9 else "")
            + " (the sum check); "
            + "; ".join(problems),
            space=SPACE,
        )


def _check_timing(a: Checked, report: EnvReport, t: rw.TimingClaim) -> None:
    o = report.model.options
    skip, step, dt = o.frame_skip, o.timestep, o.dt
    if "frame_skip" in report.target.kwargs or skip is None or step is None:
        a.not_judged.append(NotJudged(t.line, t.words, "the id sets frame_skip, or it is unknown"))
        return
    a.checked += 1
    wrong: list[str] = []
    at: list[int | None] = []  # the line of each wrong part
    if t.frame_skip is not None and t.frame_skip != skip:
        wrong.append(f"frame_skip is {skip}")
        at.append(t.lines[0])
    if t.timestep is not None and not _close(t.timestep, step):
        wrong.append(f"the model's timestep (frametime) is {num_text(step)}")
        at.append(t.lines[1])
    if t.dt is not None:
        n, each, total = t.dt
        if n != skip or not _close(each, step) or not _close(total, dt):
            wrong.append(f"dt = {skip} × {num_text(step)} = {num_text(dt)}")
            at.append(t.lines[2])
    if wrong:
        line = next((ln for ln in at if ln is not None), t.line)
        a.find(FindingKind.TIMESTEP, Where(line, t.section), t.words, "; ".join(wrong), space=SPACE)


def _rename(words: str) -> str:
    return re.sub(r"\s+", " ", words).strip()


def _check_goal(a: Checked, report: EnvReport, g: rw.GoalClaim) -> None:
    r = report.reward
    goal = r.goal if r is not None else None
    words = _rename(g.words)
    if goal is None or not goal.parts:
        a.not_judged.append(NotJudged(g.line, words, "the report measures no goal reward"))
        return
    where = Where(g.line, g.section)
    parts = goal.parts
    if g.form is not None:
        _check_dense(a, where, words, parts[0] if len(parts) == 1 else None, g.form)
        return
    wrong: list[str] = []
    judged = False
    if g.reached is not None or g.not_reached is not None or g.count:
        judged = True
        for p in parts:
            name = f"[{p.key!r}]" if p.key else ""
            if p.kind is not GoalKind.SPARSE:
                wrong.append(f"compute_reward{name} is {p.kind.value}, not sparse")
                continue
            if g.reached is not None and not _close(p.reached, g.reached):
                wrong.append(f"reached{name}: {num_text(p.reached)}")
            if g.not_reached is not None and not _close(p.not_reached, g.not_reached):
                wrong.append(f"not reached{name}: {num_text(p.not_reached)}")
            counted = g.count and p.reached is not None and p.not_reached is not None
            if counted and not _close(p.reached - p.not_reached, 1.0):
                wrong.append(f"reaching {p.key} adds {num_text(p.reached - p.not_reached)}")
        if g.count:
            if goal.unreached is not None and not _close(goal.unreached, 0.0):
                wrong.append(f"with no goal reached it is {num_text(goal.unreached)}")
            if goal.additive is False:
                wrong.append("reaching several goals at once does not add up")
    if len(g.thresholds) > 1:
        why = (
            f"{len(g.thresholds)} thresholds (an angle and a distance): the report measures "
            "the switch along each goal axis, not per quantity"
        )
        a.not_judged.append(NotJudged(g.line, words, why))
    elif g.thresholds:
        t = g.thresholds[0]
        unmeasured = [p for p in parts if p.kind is GoalKind.SPARSE and p.threshold is None]
        if unmeasured:
            why = "the switch of compute_reward is not at one distance (see the report)"
            a.not_judged.append(NotJudged(g.line, f"threshold {num_text(t)}", why))
        else:
            judged = True
            for p in parts:
                if p.threshold is not None and not _close(p.threshold, t):
                    name = f" of {p.key}" if p.key else ""
                    sign = "≤" if p.inclusive else "<"
                    wrong.append(
                        f"the goal{name} is reached at ‖achieved − desired‖ {sign} "
                        f"{num_text(p.threshold)}, not {num_text(t)}"
                    )
    if not judged:
        return
    a.checked += 1
    if wrong:
        a.find(FindingKind.GOAL_REWARD, where, words, "; ".join(dict.fromkeys(wrong)), space=SPACE)


_FORMS = {
    "negative_distance": "−d (the negative distance)",
    "exp_negative_distance": "exp(−d)",
}


def _check_dense(
    a: Checked, where: Where, words: str, part: Any, form: str, *, on: str | None = None
) -> None:
    """A dense form said (``form``) against a measured `GoalShape` ``part`` (``on``: the env
    of another variant it was measured on, named in the truth)."""
    measured = f" (measured on {on})" if on else ""
    if form == "composite" or part is None:
        why = "a sum of a distance and an angle: the report measures one distance per goal"
        a.not_judged.append(NotJudged(where.line, words, why))
        return
    if part.kind is not GoalKind.DENSE or part.form is None:
        a.checked += 1
        a.find(
            FindingKind.GOAL_REWARD,
            where,
            words,
            f"compute_reward is {part.kind.value}, not dense{measured}",
            space=SPACE,
        )
        return
    if part.form.value not in _FORMS:
        a.not_judged.append(NotJudged(where.line, words, f"compute_reward is {part.form.value}"))
        return
    a.checked += 1
    scale = part.scale if part.scale is not None else 1.0
    if part.form.value != form or not _close(scale, 1.0):
        have = _FORMS[part.form.value].replace("d", f"{num_text(scale)}·d" if scale != 1 else "d")
        a.find(
            FindingKind.GOAL_REWARD,
            where,
            words,
            f"compute_reward is {have}, d = ‖achieved_goal − desired_goal‖{measured}",
            space=SPACE,
        )


def _check_value(a: Checked, report: EnvReport, v: rw.ValueClaim) -> None:
    r = report.reward
    if r is None:
        a.not_judged.append(NotJudged(v.line, v.words, "the report has no reward"))
        return
    s = r.reward_stats
    where = Where(v.line, v.section)
    if v.per_step is not None:
        a.checked += 1
        if not _close(s.max, v.per_step):
            a.find(
                FindingKind.REWARD_VALUE,
                where,
                v.words,
                f"the reward's largest value over the rollout was {num_text(s.max)}",
                space=SPACE,
            )
        return
    allowed = [x for x in (v.success, v.otherwise) if x is not None]
    a.checked += 1
    seen = [s.min] if _close(s.min, s.max) else [s.min, s.max]
    off = [x for x in seen if not any(_close(x, y) for y in allowed)]
    if off or (len(seen) == 2 and s.std > 0 and len(allowed) < 2):
        a.find(
            FindingKind.REWARD_VALUE,
            where,
            v.words,
            f"the reward ranged {num_text(s.min)} to {num_text(s.max)} over the rollout",
            space=SPACE,
        )
        return
    unseen = [x for x in allowed if not any(_close(x, y) for y in seen)]
    if v.success is not None and v.success in unseen:
        why = f"no rollout step gave {num_text(v.success)}: the reward at success is not measured"
        a.not_judged.append(NotJudged(v.line, f"{num_text(v.success)} for success", why))


def check_reward(
    a: Checked,
    report: EnvReport,
    doc: ds.Doc,
    *,
    defaults: Mapping[str, Any] | None,
    version: str | None,
    later: Sequence[hist.VersionNote] = (),
    variants: Variants | None = None,
) -> None:
    """Every claim of the reward section of ``doc`` against ``report.reward`` (see the module
    docstring): findings and not-judged claims go to ``a``; a claim said of another reward
    variant is judged on that variant's env when ``variants`` builds it
    (`mjinspect.audit.check.dense`)."""
    claims = rw.read_reward(doc)
    if report.reward is None:
        for c in (*claims.terms, *claims.formulas, *claims.goals, *claims.values):
            a.not_judged.append(NotJudged(c.line, _words(c), "the report has no reward"))
        return
    variant = _variant(report)
    tied: dict[str, str] = {}
    kwargs_of: dict[str, str] = {}
    others: dict[str, list[rw.TermClaim]] = {}
    for c in claims.terms:
        if c.weight is not None:
            kwargs_of[c.name] = c.weight.kwarg
        if variants is not None and c.variant and variant and c.variant != variant:
            others.setdefault(c.variant, []).append(c)
            continue
        if not _has_claim(c) or _other_variant(a, c, _words(c), variant):
            continue
        if c.stated and not (c.weight or c.negative or c.fixed):
            why = "the report ties no info term to it: the values step() adds are not measured"
            a.not_judged.append(NotJudged(c.line, _words(c), why))
            continue
        key = _check_term(a, report, c, defaults, later)
        if key is not None:
            tied[c.name] = key
    holds = {f.line: _condition_holds(report, f, version) for f in claims.formulas}
    applying = next((line for line, ok in holds.items() if ok), None)
    for f in claims.formulas:
        if f.condition and not holds[f.line]:
            said = ", ".join(f"{k}={v}" for k, v in f.condition.items())
            said += f" on {f.version}" if f.version else ""
            a.not_judged.append(NotJudged(f.line, f.words, f"said of {said}, not this id"))
            continue
        superseded = applying if (applying is not None and applying != f.line) else None
        _check_formula(a, report, f, tied, kwargs_of, later, superseded)
    for t in claims.timings:
        _check_timing(a, report, t)
    for said, terms in others.items():
        check_variant_terms(
            a, terms, variants(said) if variants else None, _why_other(said, variant)
        )
    for g in claims.goals:
        if variants is not None and g.variant and variant and g.variant != variant:
            v = variants(g.variant)
            why = _why_other(g.variant, variant)
            check_variant_goal(a, g, _rename(g.words), v, why, _check_dense)
        elif not _other_variant(a, g, _rename(g.words), variant):
            _check_goal(a, report, g)
    for v in claims.values:
        if not _other_variant(a, v, v.words, variant):
            _check_value(a, report, v)


def _has_claim(c: rw.TermClaim) -> bool:
    return bool(c.weight or c.negative or c.fixed or c.stated)


def _words(c: Any) -> str:
    if isinstance(c, rw.TermClaim):
        return f"{c.name}: " + "; ".join(
            [w for w in (c.weight.words if c.weight else None, c.negative) if w] + list(c.stated)
        )
    return _rename(getattr(c, "words", ""))
