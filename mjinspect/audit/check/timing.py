"""The control timing a docstring states in prose outside its reward section (whose
``frame_skip``/``frametime``/``dt`` `mjinspect.audit.check.reward` judges) against the model:

- a control frequency, "The control frequency of the ball is of `f = 10 Hz`", against
  1 / (timestep × the MuJoCo steps one ``env.step`` makes, ``report.target.substeps``);
- a simulation timestep, "with a time step of `dt = 0.002 s`", "Each simulation timestep is of
  `dt=0.01`", against the model's ``opt.timestep``;
- the steps an action is repeated for, "applying the same action in 20 subsequent simulator
  step", "repeats the same action for 5 simulation steps", against ``substeps``.

The phrasings are those of Gymnasium-Robotics' Maze, Fetch and Shadow Hand docstrings. Under
kwargs that set ``frame_skip`` the claims (said of the defaults) are not judged.
"""

from __future__ import annotations

import math
import re

from mjinspect.audit import docstring as ds
from mjinspect.audit.check.common import Checked, Where, num_text
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.report import EnvReport

_NUMBER = r"\d+(?:\.\d+)?"
_FREQUENCY = re.compile(rf"\bfrequency\b[^.]*?`?(?:f\s*=\s*)?(?P<v>{_NUMBER})\s*Hz\b", re.I)
_TIMESTEP = re.compile(
    rf"\b(?:time ?step|simulation timestep)\b(?: of| is of| is)?\s*`?dt\s*=\s*(?P<v>{_NUMBER})",
    re.I,
)
_REPEATS = re.compile(
    r"\bsame action (?:in|for) (?P<v>\d+) (?:subsequent )?simulat\w* steps?\b", re.I
)


def check_timing(a: Checked, report: EnvReport, doc: ds.Doc) -> None:
    """Each timing claim of the prose (see the module docstring) against the report."""
    opts = report.model.options
    substeps = report.target.substeps or opts.frame_skip
    for ln in doc.prose:
        if "reward" in f"{ln.top} {ln.section}".lower():
            continue
        where = Where(ln.number, ln.section or ln.top)
        for kind, rx in (("frequency", _FREQUENCY), ("timestep", _TIMESTEP), ("steps", _REPEATS)):
            for m in rx.finditer(ln.text):
                _judge(a, report, where, kind, m, _sentence(ln.text, m), substeps)


def _sentence(text: str, m: re.Match[str]) -> str:
    """The sentence of ``text`` the match ``m`` stands in (the claim's words)."""
    start = max(text.rfind(". ", 0, m.start()) + 2, 0) if ". " in text[: m.start()] else 0
    end = text.find(". ", m.end())
    return text[start : end + 1 if end >= 0 else len(text)].strip()


def _judge(
    a: Checked,
    report: EnvReport,
    where: Where,
    kind: str,
    m: re.Match[str],
    words: str,
    substeps: int | None,
) -> None:
    said = float(m.group("v"))
    step = report.model.options.timestep
    if kind != "timestep" and "frame_skip" in report.target.kwargs:
        a.not_judged.append(NotJudged(where.line, words, "the env was made with frame_skip given"))
        return
    if kind != "timestep" and not substeps:
        a.not_judged.append(
            NotJudged(where.line, words, "the MuJoCo steps per env step were not measured")
        )
        return
    a.checked += 1
    if kind == "frequency":
        dt = step * (substeps or 1)
        truth = 1 / dt
        if math.isclose(said, truth, rel_tol=1e-6):
            return
        text = f"one env step is {substeps} × timestep {num_text(step)} s = {dt:g} s: {truth:g} Hz"
    elif kind == "timestep":
        if math.isclose(said, step, rel_tol=1e-9):
            return
        text = f"the model's timestep is {num_text(step)} s"
    else:
        if said == substeps:
            return
        text = f"one env step makes {substeps} MuJoCo steps"
    a.find(FindingKind.TIMESTEP, where, words, text)
