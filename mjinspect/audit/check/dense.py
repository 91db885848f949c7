"""Reward claims said of another variant than the audited id's, judged on that variant's env
(`mjinspect.introspect.probes.variant`).

- a goal-conditioned dense form ("the negative Euclidean distance") against the variant's
  ``compute_reward`` shape, with `mjinspect.audit.check.reward`'s dense judging;
- a ``step()`` term's bullet that says a distance ("increasing negative reward the further away
  the palm of the hand is from the door handle", "negative cost equal to the … Euclidean
  distance …") — its sign and its stated scale ("scaled by a factor of `0.1`") — against the
  weight ``w`` measured by translating a root body of the model: the root the bullet's words
  name (a word equal to a word of a body's or site's name in its subtree: ``palm``), else, for
  the only distance bullet, the only root whose translation changes the reward. A root two
  distance bullets name is used for neither (the distance measured is one of them, not both);
  a bullet under another (a condition's) is not judged: the probe's state may not meet it;
- a velocity penalty's bullet ("It equals the norm of all the joint velocities … scaled by a
  factor of `0.00001`") against the reward's response to scaled joint velocities: linear in
  ‖qvel‖ (a norm) or quadratic (a sum of squares), and its coefficient.

Every other claim of those bullets is not judged, with why.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

from mjinspect.audit import reward as rw
from mjinspect.audit.check.common import Checked, Where, num_text
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.probes.variant import DistanceResponse, Variant

SPACE = "reward"
_NUMBER = r"-?\d+(?:\.\d+)?"
_DISTANCE = re.compile(
    r"\bfurther away\b|\b(?:computed as|equal to) the (?:\d dimensional )?Euclidean\s+distance",
    re.I,
)
_NEGATIVE = re.compile(r"\b(?:increasing )?negative (?:reward|cost)\b", re.I)
_SCALE = re.compile(rf"\bscaled by (?:a factor of )?`(?P<f>{_NUMBER})`")
_NORM = re.compile(r"\b(?:the )?norm of (?:all )?(?:the )?joint velocities\b", re.I)
_SQUARES = re.compile(r"\bsum of (?:the )?squares? of (?:all )?(?:the )?joint velocities\b", re.I)
_WORD = re.compile(r"[a-z]{3,}")


def _close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-12)


def _tidy(x: float) -> str:
    return num_text(float(f"{x:.9g}"))


def _sentence(text: str, at: int) -> str:
    """The sentence of ``text`` around the character ``at`` (after a bullet's ``name:``)."""
    start = max(text.rfind(". ", 0, at) + 2, text.find(":") + 1 if text.find(":") < at else 0)
    end = text.find(". ", at)
    return text[start : end if end >= 0 else len(text)].strip().rstrip(".")


def _words(text: str) -> set[str]:
    return set(_WORD.findall(text.lower()))


def _named_roots(v: Variant, text: str) -> list[str]:
    """The root bodies of ``v``'s model whose subtree has a body or site a word of ``text``
    names (a word of the name split at ``_``: ``palm``, ``S_handle`` → ``handle``)."""
    words = _words(text)
    return [r for r, parts in v.root_names().items() if parts & words]


def _response(
    v: Variant, c: rw.TermClaim, roots: Sequence[str], only: bool
) -> tuple[DistanceResponse | None, str]:
    """The distance response a bullet is tied to, or None and why."""
    found = [r for r in (v.distance(n) for n in roots) if r.weight]
    if not found and only:
        moving = [r for r in (v.distance(n) for n in v.root_bodies()) if r.weight != 0.0]
        if len(moving) == 1 and moving[0].weight is not None:
            return moving[0], ""
        return None, (
            "no root body its words name changes the reward, and "
            f"{len(moving)} roots' translations do"
        )
    if not found:
        return None, "translating the root bodies its words name does not change the reward"
    weights = {_tidy(r.weight or 0.0) for r in found}
    if len(weights) > 1:
        return None, "translating the roots its words name gives distances of other weights"
    return found[0], ""


def _judge_distance(
    a: Checked, c: rw.TermClaim, v: Variant, r: DistanceResponse, label: str
) -> None:
    assert r.weight is not None
    w = r.weight
    pair = " − ".join(r.pairs[0]) if len(r.pairs) == 1 else "a moved and a fixed point"
    how = (
        f"{v.label}'s step() changes the reward by {_tidy(w)} × ‖{pair}‖ (translating "
        f"the root body {r.root}, the state otherwise held)"
    )
    neg = _NEGATIVE.search(c.text)
    scale = _SCALE.search(c.text)
    if neg:
        a.checked += 1
        if w > 0:
            a.find(
                FindingKind.REWARD_SIGN,
                Where(c.line, c.section),
                f"{label}: {_sentence(c.text, neg.start())}",
                f"{how}: the reward grows with the distance",
                space=SPACE,
            )
    if scale:
        a.checked += 1
        said = float(scale.group("f"))
        if not _close(abs(w), said):
            a.find(
                FindingKind.REWARD_WEIGHT,
                Where(c.line_at(scale.start()), c.section),
                f"{label}: {scale.group(0)}",
                f"{how}: the distance's weight is {_tidy(abs(w))}, not {num_text(said)}",
                space=SPACE,
            )


def _judge_velocity(a: Checked, c: rw.TermClaim, v: Variant, label: str) -> str | None:
    """Judges a velocity bullet; returns why it is not judged, or None."""
    vel = v.velocity()
    if vel.linear is None or vel.quadratic is None:
        return vel.why or "the velocity response was not measured"
    norm = _NORM.search(c.text)
    squares = _SQUARES.search(c.text)
    scale = _SCALE.search(c.text)
    said = float(scale.group("f")) if scale else None
    lin, quad = vel.linear, vel.quadratic
    if lin == 0 and quad == 0:
        return "the reward does not change with the joint velocities"
    if lin != 0 and quad != 0:
        return "the reward changes with both ‖qvel‖ and ‖qvel‖²"
    measured = (
        f"{v.label}'s step() adds {_tidy(quad)} × Σ qvel² (the squared norm)"
        if quad
        else f"{v.label}'s step() adds {_tidy(lin)} × ‖qvel‖ (the norm)"
    )
    said_at = norm or squares or scale
    where = Where(c.line_at(said_at.start()) if said_at else c.line, c.section)
    words = (norm or squares).group(0) if (norm or squares) else ""
    a.checked += 1
    if (norm and quad) or (squares and lin):
        a.find(
            FindingKind.REWARD_FORM,
            where,
            f"{label}: {words}" + (f"; {scale.group(0)}" if scale else ""),
            f"{measured}, measured with every joint velocity scaled together",
            space=SPACE,
        )
        return None
    if said is not None:
        a.checked += 1
        if not _close(abs(lin or quad), said):
            a.find(
                FindingKind.REWARD_WEIGHT,
                where,
                f"{label}: {scale.group(0) if scale else ''}",
                f"{measured}: its weight is {_tidy(abs(lin or quad))}, not {num_text(said)}",
                space=SPACE,
            )
    return None


def check_variant_terms(
    a: Checked, terms: Sequence[rw.TermClaim], v: Variant | None, other: str
) -> None:
    """The term bullets ``terms`` (all said of the variant ``v`` builds, ``other`` being why they
    are not this id's) judged on ``v`` where its probes isolate them; the rest not judged."""
    why_env = None if v is not None else "the registry knows no env of that variant"
    if v is not None and v.why:
        why_env = v.why
    distance = [c for c in terms if _DISTANCE.search(c.text)]
    roots = {c.line: _named_roots(v, c.text) if v and not why_env else [] for c in distance}
    for c in terms:
        label = c.name
        words = f"{c.name}: " + (c.text.split(":", 1)[-1].strip()[:120])
        if why_env:
            a.not_judged.append(NotJudged(c.line, words, f"{other}; {why_env}"))
            continue
        assert v is not None
        why: str | None = "its probe isolates no claim of this bullet"
        if _NORM.search(c.text) or _SQUARES.search(c.text):
            why = _judge_velocity(a, c, v, label)
        elif c in distance and c.nested:
            why = "a bullet under a condition: the probed state may not meet it"
        elif c in distance:
            shared = [
                n for n in roots[c.line] if any(n in roots[o.line] for o in distance if o is not c)
            ]
            if shared:
                why = f"the root {shared[0]} is named by another distance bullet too"
            else:
                r, why = _response(v, c, roots[c.line], only=len(distance) == 1)
                if r is not None:
                    _judge_distance(a, c, v, r, label)
                    why = (
                        None
                        if (_NEGATIVE.search(c.text) or _SCALE.search(c.text))
                        else ("it states neither a sign nor a scale")
                    )
        claimed = c.weight or c.negative or c.fixed or c.stated or c in distance
        if why and claimed:
            a.not_judged.append(NotJudged(c.line, words, f"{other}; on {v.label}: {why}"))


def check_variant_goal(
    a: Checked, g: rw.GoalClaim, words: str, v: Variant | None, other: str, dense: Any
) -> None:
    """A dense goal form said of ``v``'s variant, judged on its ``compute_reward`` (``dense``:
    `mjinspect.audit.check.reward`'s judging of one part)."""
    shape = v.goal_shape() if v is not None and g.form is not None else None
    if shape is None:
        why = (
            "the registry knows no env of that variant"
            if v is None
            else v.why or "its compute_reward's shape was not measured (or no dense form said)"
        )
        a.not_judged.append(NotJudged(g.line, words, f"{other}; {why}"))
        return
    assert v is not None and g.form is not None
    dense(a, Where(g.line, g.section), words, shape, g.form, on=v.label)
