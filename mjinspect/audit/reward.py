"""Reading the claims of a docstring's reward section (``## Rewards``, ``### Rewards``, ``Reward``).

The phrasing was surveyed over every installed family's reward sections: Gymnasium's v5
("The total reward is: ***reward*** *=* *healthy_reward + forward_reward - ctrl_cost*", bullets
``- *ctrl_cost*: A negative reward … where $w_{control}$ is `ctrl_cost_weight` (default is
$0.1$)``, "frame_skip … (default is $5$) … `frametime` which is $0.01$ … $dt = 5 \\times 0.01 =
0.05$"), Gymnasium-Robotics' goal-conditioned families (Fetch, Shadow Hand, Maze: ``- *sparse*:
… `-1` if the block hasn't reached … and `0` if … (… lower than 0.05 m)``, ``- *dense*: … the
negative Euclidean distance …``), Kitchen ("equal to the number of task completed … within a
norm threshold of `0.3`") and Adroit (dense bullets with scales, "In this variant, the
environment returns a reward of 10 for environment success and -0.1 otherwise").

Every claim keeps its docstring line and the reward variant (``sparse``/``dense``) its paragraph
or bullet speaks of, and a formula the condition it is said under (`` `use_contact_forces=False`
on `v4` ``). Nothing here judges: `mjinspect.audit.check.reward` does.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from mjinspect.audit import docstring as ds

VARIANTS = ("sparse", "dense")

_BULLET = re.compile(r"^(?P<indent>\s*)[-*]\s*(?:\*(?P<star>[^*]+?)\*|`\s*(?P<tick>\w+)\s*`)\s*:")
_NUMBER = r"-?\d+(?:\.\d+)?"
_TEX = re.compile(rf"^(?:(?P<a>{_NUMBER})\s*\\times\s*)?10\^\{{?(?P<e>-?\d+)\}}?$")
_WEIGHT = re.compile(r"`(?P<kw>[A-Za-z_]\w*)`\.?\s*\(default is (?P<v>[^)]*)\)")
_NEGATIVE = re.compile(
    r"\ba negative reward\b|\bnegative cost\b|\bthe negative squared\b|It is \$-w_", re.I
)
_STATED = re.compile(rf"`\s*{_NUMBER}\s*`")
_FIXED = re.compile(r"\bfixed (?:value|reward)\b", re.I)
_FRAME_SKIP = re.compile(r"`frame_skip` parameter \(default is \$?(?P<v>\d+)\$?\)")
_FRAMETIME = re.compile(rf"`frametime`,? which is \$?(?P<v>{_NUMBER})\$?")
_DT = re.compile(rf"\$dt\s*=\s*(?P<n>\d+)\s*\\times\s*(?P<t>{_NUMBER})\s*=\s*(?P<dt>{_NUMBER})\$")
_FORMULA = re.compile(r"\*\*\*reward\*\*\*\s*\*=\*\s*\*(?P<expr>[^*]+)\*")
_CONDITION_KW = re.compile(r"`(?P<kw>[A-Za-z_]\w*)\s*=\s*(?P<v>[^`]+)`")
_CONDITION_V = re.compile(r"\bon `?(?P<v>v\d+)`?")
_VALUE_IF = re.compile(rf"`(?P<v>{_NUMBER})`\s+if\s+(?P<cond>[^,;()]*)")
_NEGATED = re.compile(r"\b(?:hasn't|haven't|has not|have not|isn't|aren't|not)\b", re.I)
_BELOW = re.compile(rf"\b(?:lower|less) than `?(?P<t>{_NUMBER})`?")
_NORM_THRESHOLD = re.compile(rf"\bthreshold of `?(?P<t>{_NUMBER})`?")
_EXP = re.compile(r"\bexponential negative\b", re.I)
_NEG_DISTANCE = re.compile(r"\bnegative (?:Euclidean|2-norm) distance\b", re.I)
_SUM = re.compile(r"\bnegative summation\b|\bmultiplied by a factor\b", re.I)
_COUNT = re.compile(r"\bequal to the number of tasks? completed\b", re.I)
_SUCCESS = re.compile(
    rf"reward of (?P<win>{_NUMBER}) for (?:environment )?success and (?P<lose>{_NUMBER}) otherwise"
)
_PER_STEP = re.compile(rf"a reward of \+?(?P<v>{_NUMBER}) is given for each timestep")


def number(text: str) -> float | None:
    """A documented number: ``1``, ``$0.5$``, ``$5\\times10^{-4}$``, ``$10^{-3}$``; None if
    the text is not one."""
    t = text.replace("$", "").replace("`", "").replace(" ", "").strip()
    if m := _TEX.match(t):
        return float(m.group("a") or 1) * 10.0 ** int(m.group("e"))
    try:
        return float(t)
    except ValueError:
        return None


@dataclass(frozen=True)
class Item:
    """A bullet of the reward section with its continuation lines, or a prose paragraph."""

    line: int
    section: str
    label: str | None  # the bullet's ``*name*`` or `` `name` ``; None for a paragraph
    text: str
    variant: str | None  # sparse or dense: the reward variant it speaks of; None: every one
    starts: tuple[tuple[int, int], ...] = ()  # (offset in text, docstring line) of each line
    indent: int = 0  # a bullet's indentation: deeper than its list's first, it is nested

    def line_at(self, offset: int) -> int:
        """The docstring line of the character at ``offset`` of ``text``."""
        return max((n for at, n in self.starts if at <= offset), default=self.line)


@dataclass(frozen=True)
class Weight:
    """``where $w$ is `kwarg` (default is 0.5)``: the argument weighting a term, its default."""

    kwarg: str
    default: float | None
    words: str
    line: int = 0  # the docstring line it is said on


@dataclass(frozen=True)
class TermClaim:
    """A term's bullet: its name, the weight it names, whether it is said to be negative (a
    penalty) or a fixed value."""

    line: int
    section: str
    name: str
    weight: Weight | None
    negative: str | None  # the words saying it is a negative reward
    fixed: bool  # "a reward of fixed value `healthy_reward`"
    variant: str | None
    text: str
    stated: tuple[str, ...] = ()  # its other stated numbers: "scaled by a factor of `0.1`"
    negative_line: int = 0  # the line saying it is negative
    nested: bool = False  # a bullet under another ("If this condition is met …: - …")
    starts: tuple[tuple[int, int], ...] = ()  # (offset in text, docstring line) of each line

    def line_at(self, offset: int) -> int:
        """The docstring line of the character at ``offset`` of ``text``."""
        return max((n for at, n in self.starts if at <= offset), default=self.line)


@dataclass(frozen=True)
class FormulaClaim:
    """``reward = a + b - c (+ 1)``: its terms with their signs, a constant, and the condition
    it is said under (arguments and a version)."""

    line: int
    section: str
    terms: tuple[tuple[int, str], ...]  # (+1 or -1, the docs' name)
    constant: float
    words: str
    condition: dict[str, str]  # argument → its value as written
    version: str | None  # "on `v4`"


@dataclass(frozen=True)
class TimingClaim:
    """``frame_skip (default is 5)``, ``frametime which is 0.01``, ``dt = 5 × 0.01 = 0.05``."""

    line: int
    section: str
    frame_skip: int | None
    timestep: float | None
    dt: tuple[int, float, float] | None
    words: str
    # the line each part stands on (frame_skip, frametime, dt; None where not said): a sentence
    # can run over two lines, and a finding is filed where its wrong number is written
    lines: tuple[int | None, int | None, int | None] = (None, None, None)


@dataclass(frozen=True)
class GoalClaim:
    """What a goal-conditioned reward is said to be: sparse values and threshold(s), a dense
    form, or a count of the goals (tasks) reached."""

    line: int
    section: str
    variant: str | None
    words: str
    reached: float | None = None
    not_reached: float | None = None
    thresholds: tuple[float, ...] = ()
    form: str | None = None  # negative_distance, exp_negative_distance, composite
    count: bool = False  # "equal to the number of tasks completed"


@dataclass(frozen=True)
class ValueClaim:
    """Values of the whole reward: "10 for environment success and -0.1 otherwise", "a reward
    of +1 is given for each timestep …"."""

    line: int
    section: str
    variant: str | None
    words: str
    success: float | None = None
    otherwise: float | None = None
    per_step: float | None = None


@dataclass(frozen=True)
class RewardClaims:
    terms: tuple[TermClaim, ...]
    formulas: tuple[FormulaClaim, ...]
    timings: tuple[TimingClaim, ...]
    goals: tuple[GoalClaim, ...]
    values: tuple[ValueClaim, ...]


def is_reward_section(ln: ds.Line) -> bool:
    return any(s.strip().lower() in ("reward", "rewards") for s in (ln.top, ln.section))


def _named_variant(text: str) -> str | None:
    said = {v for v in VARIANTS if re.search(rf"`{v}`|\*{v}\*", text)}
    return said.pop() if len(said) == 1 else None


def items(doc: ds.Doc) -> list[Item]:
    """The reward section's bullets (each with its continuation lines) and paragraphs. A
    paragraph's first line naming one variant (``In the `dense` reward setting``) gives it and
    its bullets that variant; a bullet labelled ``*sparse*`` is of that variant."""
    out: list[Item] = []
    para_variant: str | None = None
    current: list[ds.Line] = []
    label: str | None = None
    indent = 0

    def close() -> None:
        if current:
            parts = [ln.text.strip() for ln in current]
            text = " ".join(parts)
            variant = label if label in VARIANTS else para_variant
            starts, at = [], 0
            for ln, part in zip(current, parts, strict=True):
                starts.append((at, ln.number))
                at += len(part) + 1
            out.append(
                Item(
                    current[0].number,
                    current[0].section,
                    label,
                    text,
                    variant,
                    tuple(starts),
                    indent if label is not None else 0,
                )
            )

    for ln in doc.prose:
        if not is_reward_section(ln) or ds.is_heading(ln.text):
            continue
        text = ln.text.strip()
        if not text:
            close()
            current, label, para_variant = [], None, None
            continue
        m = _BULLET.match(ln.text)
        if m:
            close()
            current, label = [ln], (m.group("star") or m.group("tick")).strip()
            indent = len(m.group("indent"))
            continue
        if label is None and not current:
            para_variant = _named_variant(text)
        elif label is not None and re.match(r"^(?:But|The|In this)\b", text):
            close()  # a sentence after the bullets, in the same paragraph
            current, label = [], None
        current.append(ln)
    close()
    return out


def _formula(item: Item, line: int, expr: str, before: str) -> FormulaClaim | None:
    terms: list[tuple[int, str]] = []
    constant = 0.0
    for sign, chunk in re.findall(r"([+\-−]?)\s*([^+\-−]+)", expr.strip().rstrip(".")):
        s = -1 if sign in ("-", "−") else 1
        word = chunk.strip().split()[0] if chunk.strip() else ""
        value = number(word)
        if value is not None:
            constant += s * value
        elif re.fullmatch(r"[A-Za-z_]\w*", word):
            terms.append((s, word))
        else:
            return None
    condition = {m.group("kw"): m.group("v").strip() for m in _CONDITION_KW.finditer(before)}
    version = m.group("v") if (m := _CONDITION_V.search(before)) else None
    words = "reward = " + " ".join(expr.split()).rstrip(".")
    return FormulaClaim(
        line, item.section, tuple(terms), constant, words, condition, version if condition else None
    )


def _goal(item: Item) -> GoalClaim | None:
    text = item.text
    if item.label in VARIANTS:
        if item.label == "sparse":
            reached = not_reached = None
            for m in _VALUE_IF.finditer(text):
                value = float(m.group("v"))
                if _NEGATED.search(m.group("cond")):
                    not_reached = value
                else:
                    reached = value
            thresholds = tuple(float(m.group("t")) for m in _BELOW.finditer(text))
            if reached is None and not_reached is None and not thresholds:
                return None
            return GoalClaim(
                item.line, item.section, "sparse", text, reached, not_reached, thresholds
            )
        form = (
            "composite"
            if _SUM.search(text)
            else "exp_negative_distance"
            if _EXP.search(text)
            else "negative_distance"
            if _NEG_DISTANCE.search(text)
            else None
        )
        return GoalClaim(item.line, item.section, "dense", text, form=form) if form else None
    if _COUNT.search(text) or _NORM_THRESHOLD.search(text):
        thresholds = tuple(float(m.group("t")) for m in _NORM_THRESHOLD.finditer(text))
        return GoalClaim(
            item.line,
            item.section,
            item.variant,
            text,
            thresholds=thresholds,
            count=bool(_COUNT.search(text)),
        )
    return None


def read_reward(doc: ds.Doc) -> RewardClaims:
    """Every claim of the reward section of ``doc`` (see the module docstring)."""
    terms: list[TermClaim] = []
    formulas: list[FormulaClaim] = []
    timings: list[TimingClaim] = []
    goals: list[GoalClaim] = []
    values: list[ValueClaim] = []
    listed = items(doc)
    for item in listed:
        text = item.text
        outer = min(  # the indentation of its list's outermost bullets
            (
                it.indent
                for it in listed
                if it.label is not None and (it.section, it.variant) == (item.section, item.variant)
            ),
            default=item.indent,
        )
        for m in _FORMULA.finditer(text):
            claim = _formula(item, item.line_at(m.start()), m.group("expr"), text[: m.start()])
            if claim is not None:
                formulas.append(claim)
        if item.label is not None and item.label not in VARIANTS:
            w = next(
                (m for m in _WEIGHT.finditer(text) if m.group("kw") != "frame_skip"),
                None,
            )
            weight = (
                Weight(w["kw"], number(w["v"]), w.group(0), item.line_at(w.start())) if w else None
            )
            neg = _NEGATIVE.search(text)
            terms.append(
                TermClaim(
                    item.line,
                    item.section,
                    item.label,
                    weight,
                    neg.group(0) if neg else None,
                    bool(_FIXED.search(text)),
                    item.variant,
                    text,
                    tuple(
                        sentence.lstrip(": ")
                        for sentence in re.split(r"(?<=\.)\s+", text.split(":", 1)[-1])
                        if _STATED.search(sentence) and not (weight and weight.words in sentence)
                    ),
                    item.line_at(neg.start()) if neg else item.line,
                    item.indent > outer,
                    item.starts,
                )
            )
        fs, ft, dt = _FRAME_SKIP.search(text), _FRAMETIME.search(text), _DT.search(text)
        if fs or ft or dt:
            first = min(m.start() for m in (fs, ft, dt) if m)
            timings.append(
                TimingClaim(
                    item.line_at(first),
                    item.section,
                    int(fs.group("v")) if fs else None,
                    float(ft.group("v")) if ft else None,
                    (int(dt.group("n")), float(dt.group("t")), float(dt.group("dt")))
                    if dt
                    else None,
                    " … ".join(m.group(0) for m in (fs, ft, dt) if m),
                    (
                        item.line_at(fs.start()) if fs else None,
                        item.line_at(ft.start()) if ft else None,
                        item.line_at(dt.start()) if dt else None,
                    ),
                )
            )
        if goal := _goal(item):
            goals.append(goal)
        if m := _SUCCESS.search(text):
            values.append(
                ValueClaim(
                    item.line_at(m.start()),
                    item.section,
                    item.variant,
                    m.group(0),
                    success=float(m.group("win")),
                    otherwise=float(m.group("lose")),
                )
            )
        if m := _PER_STEP.search(text):
            values.append(
                ValueClaim(
                    item.line_at(m.start()),
                    item.section,
                    item.variant,
                    m.group(0),
                    per_step=float(m["v"]),
                )
            )
    return RewardClaims(tuple(terms), tuple(formulas), tuple(timings), tuple(goals), tuple(values))
