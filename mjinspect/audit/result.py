"""The audit's plain data: what an env's documentation claims that its live env contradicts.

`AuditReport` holds the findings (`Finding`: the kind, the doc's words, the truth, the line of
the docstring), the documentation rows the parser could not read (`Unparsed`, with their text),
the claims that could not be judged because the truth is unknown (`NotJudged`), and a summary of
each table read (`TableSummary`). ``mjinspect.introspect.report.to_jsonable`` gives its JSON, whose
schema is ``mjinspect/schema/audit.schema.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class FindingKind(StrEnum):
    """The kinds of disagreement between an env's documentation and the env."""

    OBSERVATION_SIZE = "observation_size"  # the documented Box size is not the observation's
    PART_SIZE = "part_size"  # "qpos (13 elements)": another count of indices from that field
    MISSING_ROWS = "missing_rows"  # indices no table row describes
    EXTRA_ROWS = "extra_rows"  # table rows numbered past the observation's end
    NAME = "name"  # a name no element of the model has
    ENTITY = "entity"  # a name of another element than the one at that index
    QUANTITY = "quantity"  # position documented where the index is a velocity, or back
    UNIT = "unit"
    TRANSFORM = "transform"  # a clip, sin, cos, scaling by dt or division the docs do not say
    COMPONENT_ORDER = "component_order"  # force-first where MuJoCo's is torque-first; x, y, z, w
    COMPONENT = "component"  # an axis (x, y, z) said of an index that is another axis's
    JOINT_TYPE = "joint_type"  # hinge documented where the joint is a slide …
    ACTION_SIZE = "action_size"
    ACTION_RANGE = "action_range"  # Control Min/Max that are not the action space's bounds
    ACTION_UNIT = "action_unit"  # a "torque (N m)" that is gear × action; a servo's other unit
    ACTION_TARGET_RANGE = "action_target_range"  # "Angle Min/Max" the bounds do not command
    INFO_MISSING = "info_missing"  # an info key promised that info does not have
    INFO_UNDOCUMENTED = "info_undocumented"  # info keys the documentation never names
    ARGUMENT_DEFAULT = "argument_default"  # another default than the constructor's
    ARGUMENT_UNKNOWN = "argument_unknown"  # a documented argument the constructor does not take
    ARGUMENT_UNDOCUMENTED = "argument_undocumented"  # constructor arguments not in the table
    EPISODE_STEPS = "episode_steps"  # a step limit stated in prose that episodes do not run into
    TERMINATION = "termination"  # "never terminates" where rollout episodes terminated
    GOAL_THRESHOLD = "goal_threshold"  # a goal distance stated that is not the measured one
    RESET_RANGE = "reset_range"  # a reset distribution the env's seeded resets contradict
    REWARD_FORMULA = "reward_formula"  # a total naming terms the reward does not sum, or back
    REWARD_SIGN = "reward_sign"  # a term said to be negative whose summed values are positive
    REWARD_WEIGHT = "reward_weight"  # a term's weight argument, or its default, not the env's
    REWARD_VALUE = "reward_value"  # a fixed or per-step reward value the rollout contradicts
    TIMESTEP = "timestep"  # a frame_skip, frametime (timestep) or dt that is not the model's
    REWARD_FORM = "reward_form"  # "the norm of the joint velocities" where step() sums squares
    GOAL_REWARD = "goal_reward"  # sparse values, threshold or dense form compute_reward lacks
    ENV_ID = "env_id"  # an id the docs name that is not registered, or not the variant they say
    GOAL_VALUE = "goal_value"  # a task's documented goal value that is not the env's desired goal
    STARTING_STATE = "starting_state"  # an element's or goal's stated reset place no reset gives


class AuditStatus(StrEnum):
    """Whether there was documentation to audit (`AuditReport.status`)."""

    AUDITED = "audited"  # the docstring has tables or claims, and they were compared
    NO_DOCSTRING = "no_docstring"  # neither the env's class nor a newer version has one
    NO_CLAIMS = "no_claims"  # a docstring without any table or claim the audit reads


@dataclass(frozen=True)
class FindingPart:
    """The rows of a finding that share one truth, and the docstring line of their first row."""

    truth: str
    indices: tuple[int, ...]
    line: int


@dataclass(frozen=True)
class Finding:
    """One wrong claim of the documentation: the words it says, and what the env has instead.

    ``indices`` are the observation (or action) indices of every row that makes the claim,
    within ``key`` for a ``Dict`` observation: the same words said wrongly in many rows (a unit
    over every gear group, a name in its position and velocity rows) are one finding. ``docs``
    quotes the documentation, ``truth`` says what the live env has, ``line`` is the 1-based line
    of the docstring (``section`` its heading) of its first row. When the rows' truths differ,
    ``parts`` gives each truth with its rows (``truth`` then joins them).
    """

    kind: FindingKind
    section: str
    line: int
    docs: str
    truth: str
    indices: tuple[int, ...] = ()
    key: str | None = None
    space: str | None = None  # observation, action, info, arguments, reward
    parts: tuple[FindingPart, ...] = ()  # per truth, when the rows' truths differ
    lines: tuple[int, ...] = ()  # the docstring lines of its runs of rows, when more than one


@dataclass(frozen=True)
class Unparsed:
    """A documentation row or cell the parser could not read: shown, never guessed."""

    line: int
    section: str
    text: str
    why: str


@dataclass(frozen=True)
class NotJudged:
    """A claim read from the documentation whose truth the report does not know."""

    line: int
    docs: str
    why: str


@dataclass(frozen=True)
class TableSummary:
    """A table of the docstring: what it was read as and how much of it was read."""

    line: int
    section: str
    kind: str  # observation, action, arguments, other
    header: tuple[str, ...]
    rows: int
    parsed: int  # rows whose index (or name) was read
    key: str | None = None  # the Dict observation key it describes


@dataclass(frozen=True)
class AuditReport:
    """The audit of one env's documentation against its report."""

    target: str
    kwargs: dict[str, Any]
    status: AuditStatus
    documented_by: str | None  # module.Class whose docstring was read
    note: str | None  # e.g. why another version's docstring was read; why there is none
    docstring_sha256: str | None
    findings: tuple[Finding, ...] = ()
    unparsed: tuple[Unparsed, ...] = ()
    not_judged: tuple[NotJudged, ...] = ()
    tables: tuple[TableSummary, ...] = ()
    claims_checked: int = 0  # claims compared with the report (table cells, sizes, keys …)
    counts: dict[str, int] = field(default_factory=dict)  # findings per kind

    @property
    def agrees(self) -> bool:
        return self.status is AuditStatus.AUDITED and not self.findings
