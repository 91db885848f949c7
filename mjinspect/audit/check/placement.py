"""Starting-state placements (`mjinspect.audit.placement`) against the states the env's seeded
resets give (`mjinspect.introspect.probes.resets.make_state_probe`).

A claim's word is resolved to model elements by what the model and the docstring say, never by
a table of envs: bodies and sites whose name has a token the word starts with or that starts
with it ("gripper" → ``robot0:gripper_link``, ``robot0:grip``), the elements named in a
docstring table row whose text has the word ("pen" → the row's ``object:joint`` → its body),
and an unnamed body holding a matched one (the frame a robot is mounted on). "target"/"goal" is
the goal (``desired_goal``) where the observation has one. A stated value fits an element when
every reset puts it within the tolerance of the digits written (half a unit of the last digit,
at least 0.001, at most 0.05; quaternions up to sign, after normalising). When no element fits,
the truth is the element named exactly the word, else the body welded to a mocap body among them
(the one the action moves), else the only one; several
elements and no fit, or a word that resolves to nothing, is not judged; so is a position no
element of the word fits but another named element holds at every reset (the word is in doubt).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from mjinspect.audit import docstring as ds
from mjinspect.audit.check.common import Checked, Where
from mjinspect.audit.placement import PlaceClaim
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.probes.resets import StateProbe, StateSample
from mjinspect.introspect.report import EnvReport

_AXES = {"x": 0, "y": 1, "z": 2}
_CAP = 0.05  # the widest tolerance a written value gets (m, or a quaternion component)
_FLOOR = 1e-3  # the narrowest: a millimetre, or 0.001 of a unit quaternion's component
_GOAL_WORDS = ("target", "goal")


def check_placements(
    a: Checked,
    report: EnvReport,
    doc: ds.Doc,
    claims: Sequence[PlaceClaim],
    states: StateProbe | None,
) -> None:
    """Each placement claim against the measured resets (see the module docstring): a
    ``starting_state`` finding where no reset gives the stated value or range, not judged
    where the element or the states are unknown."""
    for c in claims:
        why = None
        if report.target.kwargs:
            why = "the env was made with kwargs; its resets are measured under the defaults"
        sample = states() if states is not None and why is None else None
        if why is None and sample is None:
            why = "the element states after reset were not measured"
        if why is not None or sample is None:
            a.not_judged.append(NotJudged(c.line, c.words, why or ""))
            continue
        judge = {"value": _value, "offset": _offset, "midair": _midair, "zero": _zero}[c.kind]
        judge(a, report, doc, c, sample)


def _tokens(name: str) -> list[str]:
    return [t.rstrip("0123456789") for t in re.split(r"[^a-z0-9]+", name.lower()) if t]


def _word_matches(word: str, name: str) -> bool:
    w = word.lower().removesuffix("s") if len(word) > 4 else word.lower()
    return any(
        t == w or (len(t) >= 4 and w.startswith(t)) or (len(w) >= 4 and t.startswith(w))
        for t in _tokens(name)
    )


def _vocabulary(word: str, report: EnvReport, doc: ds.Doc) -> set[str]:
    """The bodies a docstring table row naming ``word`` names in another cell."""
    joints = {j.label: j.body_label for j in report.model.joints}
    bodies = {b.label for b in report.model.bodies if b.named}
    sites = {s.label for b in report.model.bodies for s in b.sites if s.named}
    out: set[str] = set()
    stem = word.removesuffix("s") if len(word) > 4 else word
    pattern = re.compile(rf"\b{re.escape(stem)}s?\b", re.I)
    for t in doc.tables:
        for row in t.rows:
            if not any(pattern.search(cell) for cell in row.cells):
                continue
            for cell in row.cells:
                name = cell.strip().strip("`").strip()
                if name in joints:
                    out.add(joints[name])
                elif name in bodies or name in sites:
                    out.add(name)
    return out


def _elements(word: str, report: EnvReport, doc: ds.Doc, s: StateSample) -> list[tuple[str, str]]:
    """(kind body/site, name) of every element ``word`` may name."""
    named = {n for n in s.bodies + s.sites if n and _word_matches(word, n)}
    named |= _vocabulary(word, report, doc)
    out = [("body", n) for n in s.bodies if n in named]
    for i, n in enumerate(s.bodies):
        p = s.parents[i]
        if n in named and p > 0 and not s.bodies[p] and ("body", f"#{p}") not in out:
            out.append(("body", f"#{p}"))  # the unnamed frame holding it
    out += [("site", n) for n in s.sites if n in named]
    return out


def _series(s: StateSample, kind: str, name: str, axes: str) -> np.ndarray | None:
    """The element's stated components over the resets, (n, len(axes)); None if unmeasured."""
    if kind == "goal":
        if s.goal is None:
            return None
        if axes == "wxyz":
            return s.goal[:, 3:7] if s.goal.shape[1] >= 7 else None
        return s.goal[:, [_AXES[x] for x in axes]] if s.goal.shape[1] >= 3 else None
    i = int(name[1:]) if name.startswith("#") else None
    if kind == "site":
        arr = s.site_xpos[:, s.sites.index(name)]
        return None if axes == "wxyz" else arr[:, [_AXES[x] for x in axes]]
    i = s.bodies.index(name) if i is None else i
    if axes == "wxyz":
        return s.xquat[:, i]
    return s.xpos[:, i][:, [_AXES[x] for x in axes]]


def _tolerance(c: PlaceClaim) -> np.ndarray:
    return np.array([min(max(0.5 * 10.0**-d, _FLOOR), _CAP) for d in c.digits])


def _fits(c: PlaceClaim, series: np.ndarray) -> bool:
    stated = np.array(c.value)
    tol = _tolerance(c)
    if c.axes == "wxyz":
        stated = stated / np.linalg.norm(stated)
        q = series / np.linalg.norm(series, axis=1, keepdims=True)
        err = np.minimum(np.abs(q - stated).max(axis=1), np.abs(q + stated).max(axis=1))
        return bool((err <= tol.max()).all())
    return bool((np.abs(series - stated) <= tol).all())


def _label(kind: str, name: str) -> str:
    if name.startswith("#"):
        return f"the unnamed body {name}"
    return "the goal (desired_goal)" if kind == "goal" else f"{kind} {name}"


def _show(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"


def _truth_of(
    cands: list[tuple[str, str]], s: StateSample, word: str | None = None
) -> tuple[str, str] | None:
    """The element a failed claim is said of: the one named exactly ``word``, else the
    mocap-welded body among ``cands``, else the only candidate; None when several remain."""
    exact = [k for k in cands if word and k[1].lower() == word.lower()]
    if len(exact) == 1:
        return exact[0]
    welded = [k for k in cands if k[0] == "body" and k[1] in s.welded]
    if len(welded) == 1:
        return welded[0]
    return cands[0] if len(cands) == 1 else None


def _resolve(
    report: EnvReport, doc: ds.Doc, c: PlaceClaim, s: StateSample
) -> list[tuple[str, str]] | str:
    """The candidates ``c.subject`` names, or why it is not judged."""
    if not c.subject:
        return "the sentence names no element"
    if c.subject in _GOAL_WORDS and s.goal is not None:
        return [("goal", "desired_goal")]
    cands = _elements(c.subject, report, doc, s)
    if not cands:
        return f"'{c.subject}' names no body or site of the model"
    return cands


def _value(a: Checked, report: EnvReport, doc: ds.Doc, c: PlaceClaim, s: StateSample) -> None:
    def skip(why: str) -> None:
        a.not_judged.append(NotJudged(c.line, c.words, why))

    cands = _resolve(report, doc, c, s)
    if isinstance(cands, str):
        return skip(cands)
    series = {k: v for k in cands if (v := _series(s, k[0], k[1], c.axes)) is not None}
    if not series:
        return skip(f"no element '{c.subject}' names has a measured {c.axes}")
    if c.random:
        fixed = {k: v for k, v in series.items() if np.ptp(v, axis=0).max() <= 1e-9}
        if len(fixed) != len(series):
            return skip("a value plus a random offset, and the resets vary: not separated")
    a.checked += 1
    if any(_fits(c, v) for v in series.values()):
        return
    truth = _truth_of(list(series), s, c.subject)
    if truth is None:
        return skip(
            f"several elements match '{c.subject}' "
            f"({', '.join(n for _, n in list(series)[:4])}…) and the value fits none"
        )
    v = series[truth]
    if other := _fits_elsewhere(c, s, series):
        held = ", ".join(_label(*k) for k in other[:3]) + (" …" if len(other) > 3 else "")
        return skip(
            f"the value is where {held} {'is' if len(other) == 1 else 'are'} at every reset, "
            f"while {_label(*truth)} is at {_show(v[0])}: the docs' '{c.subject}' may name "
            f"{'it' if len(other) == 1 else 'one of them'}"
        )
    what = "orientation (w, x, y, z)" if c.axes == "wxyz" else f"({', '.join(c.axes)})"
    still = np.ptp(v, axis=0).max() <= 1e-9
    at = (
        f"is always at {_show(v[0])}"
        if still
        else f"ranges over {_show(v.min(0))}–{_show(v.max(0))}"
    )
    extra = " and never varies (no random offset)" if c.random and still else ""
    others = [
        f"{_label(*k)} {_show(series[k][0])}" for k in series if k != truth and k[0] == "site"
    ][:2]
    also = f"; {', '.join(others)}" if others else ""
    welded = " (welded to a mocap body: what the action moves)" if truth[1] in s.welded else ""
    also += _joint_note(report, c, truth, s)
    a.find(
        FindingKind.STARTING_STATE,
        Where(c.line, c.section),
        c.words,
        f"over {s.n} seeded resets the {what} of {_label(*truth)}{welded} {at}{extra}{also}",
    )


def _fits_elsewhere(
    c: PlaceClaim, s: StateSample, tried: dict[tuple[str, str], np.ndarray]
) -> list[tuple[str, str]]:
    """The named bodies and sites outside ``tried`` (the elements the claim's word names) that
    every reset puts at the stated position (sites first); empty when there is none.

    A position of two or more coordinates, not all zero, that another element holds to the
    digits written may be that element's under a looser name (Adroit Pen's "target" at (0,
    -0.2, 0.25) is site eps_ball, the goal the reward and the observation measure; body target
    is a display copy beside it): the word, not the value, is in doubt, so the claim is not
    judged. Orientations are left out (the identity quaternion is every unrotated body's)."""
    if c.axes == "wxyz" or len(c.axes) < 2 or not np.any(np.abs(c.value) > _tolerance(c)):
        return []
    others = [("site", n) for n in s.sites if n] + [("body", n) for n in s.bodies if n]
    return [
        k
        for k in others
        if k not in tried and (v := _series(s, k[0], k[1], c.axes)) is not None and _fits(c, v)
    ]


def _joint_note(report: EnvReport, c: PlaceClaim, truth: tuple[str, str], s: StateSample) -> str:
    """ "; the qpos of its slide joints is the stated value" when a body's own slide joints hold
    the stated numbers (a position given in joint coordinates, not in the world's)."""
    body = next((b for b in report.model.bodies if b.label == truth[1]), None)
    if body is None or truth[0] != "body" or c.axes == "wxyz":
        return ""
    slides = [j for j in report.model.joints if j.id in body.joints and j.type == "slide"]
    if len(slides) != len(c.axes):
        return ""
    q = np.array([s.qpos[0, j.qpos_adr] for j in slides])
    if not (np.abs(q - np.array(c.value)) <= _tolerance(c)).all():
        return ""
    names = ", ".join(j.label for j in slides)
    return f"; the stated numbers are the qpos of its slide joints {names} {_show(q)}"


def _offset(a: Checked, report: EnvReport, doc: ds.Doc, c: PlaceClaim, s: StateSample) -> None:
    if s.goal is None or s.goal.shape[1] < 3:
        a.not_judged.append(NotJudged(c.line, c.words, "the env has no desired_goal measured"))
        return
    cands = _resolve(report, doc, c, s)
    if isinstance(cands, str):
        a.not_judged.append(NotJudged(c.line, c.words, cands))
        return
    idx = [_AXES[x] for x in c.axes]
    lo, hi = c.value
    tol = _tolerance(c).max()
    offs = {
        k: s.goal[:, idx] - v for k in cands if (v := _series(s, k[0], k[1], c.axes)) is not None
    }
    a.checked += 1
    if any(((o >= lo - tol) & (o <= hi + tol)).all() for o in offs.values()):
        return
    truth = _truth_of(list(offs), s, c.subject)
    if truth is None:
        a.not_judged.append(
            NotJudged(c.line, c.words, f"several elements match '{c.subject}' and none fits")
        )
        return
    o = offs[truth]
    span = ", ".join(
        f"{x} in [{o[:, j].min():.3g}, {o[:, j].max():.3g}]" for j, x in enumerate(c.axes)
    )
    a.find(
        FindingKind.STARTING_STATE,
        Where(c.line, c.section),
        c.words,
        f"over {s.n} seeded resets the goal minus the position of {_label(*truth)} has {span}, "
        f"outside the claimed [{lo:g}, {hi:g}]",
    )


def _table_top(s: StateSample, x: float, y: float, z: float) -> float | None:
    under = [t for t, cx, cy, hx, hy in s.tops if abs(x - cx) <= hx and abs(y - cy) <= hy]
    under = [t for t in under if t <= z + 1e-6]
    return max(under) if under else None


def _midair(a: Checked, report: EnvReport, doc: ds.Doc, c: PlaceClaim, s: StateSample) -> None:
    def skip(why: str) -> None:
        a.not_judged.append(NotJudged(c.line, c.words, why))

    if s.goal is None or s.achieved is None or s.achieved.shape[1] < 3:
        return skip("the env has no desired/achieved goal measured")
    ox, oy, oz = s.achieved[0, :3]
    top = _table_top(s, ox, oy, oz)
    if top is None:
        return skip("no table geom under the object was found in the model")
    a.checked += 1
    rest = s.achieved[:, 2]
    goal_z = s.goal[:, 2]
    if (np.abs(goal_z - rest) > 1e-3).any():
        return
    a.find(
        FindingKind.STARTING_STATE,
        Where(c.line, c.section),
        c.words,
        f"over {s.n} seeded resets the goal's z is always {goal_z.max():.4g}, the object's "
        f"resting height ({goal_z.max() - top:.4g} m above the table top at z = {top:.4g}): "
        "never in mid-air",
    )


def _zero(a: Checked, report: EnvReport, doc: ds.Doc, c: PlaceClaim, s: StateSample) -> None:
    joints = {j.label: j for j in report.model.joints if j.type in ("hinge", "slide")}
    if c.actuated:
        names = [
            x.target
            for x in report.model.actuators
            if x.target_type == "joint" and x.target in joints
        ]
        of = "the joints the actuators drive"
    else:
        names = list(joints)
        of = "the hinge and slide joints"
    names = list(dict.fromkeys(names))
    if not names:
        a.not_judged.append(NotJudged(c.line, c.words, f"the model has none of {of}"))
        return
    a.checked += 1
    q = {n: s.qpos[:, joints[n].qpos_adr] for n in names}
    off = [n for n in names if np.abs(q[n]).max() > 1e-6]
    if not off:
        return
    shown = ", ".join(f"{n} = {q[n][0]:.4g}" for n in off[:6])
    more = f" and {len(off) - 6} more" if len(off) > 6 else ""
    a.find(
        FindingKind.STARTING_STATE,
        Where(c.line, c.section),
        c.words,
        f"after reset {len(off)} of {len(names)} of {of} are not zero: {shown}{more} "
        f"(reset seed 0, of {s.n})",
    )
