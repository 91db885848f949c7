"""`compare`: two reports held against each other, section by section, into one `Comparison`;
`diff`: describe two targets and compare them."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mjinspect.diff.kwargs import KwargDiff, compare_kwargs, kwarg_changes
from mjinspect.diff.model import CountPair, action_changes, count_pairs, model_changes
from mjinspect.diff.observation import (
    ObsBlock,
    ObsPair,
    align_rows,
    observation_changes,
    summarize_pairs,
)
from mjinspect.diff.reward import (
    TermDiff,
    compare_terms,
    reward_changes,
    reward_constant,
    termination_changes,
)
from mjinspect.diff.status import Status
from mjinspect.diff.values import Change
from mjinspect.introspect.report import EnvReport, Target


@dataclass(frozen=True)
class Comparison:
    """Everything that differs (and what does not) between two reports ``a`` and ``b``."""

    a: Target
    b: Target
    obs_size_a: int | None  # None: no observation section (a model file)
    obs_size_b: int | None
    action_size_a: int | None
    action_size_b: int | None
    counts: tuple[CountPair, ...]  # the model counts of both sides
    pairs: tuple[ObsPair, ...]  # every observation index of either side, aligned
    blocks: tuple[ObsBlock, ...]  # ``pairs`` in runs
    terms: tuple[TermDiff, ...]
    constant_a: float | None  # reward constant not reported in info (HumanoidStandup: 1)
    constant_b: float | None
    kwargs: tuple[KwargDiff, ...]  # the kwargs passed to `compare`, by repr
    # ``pairs`` less those at one index read the same way; moved: the same way, another index
    observation: tuple[ObsPair, ...]
    # model, option, body, joint, tendon, action, reward, kwarg and termination values that differ
    changes: tuple[Change, ...]

    @property
    def a_id(self) -> str:
        return self.a.id

    @property
    def b_id(self) -> str:
        return self.b.id

    @property
    def identical(self) -> bool:
        """Nothing differs: no observation entry, no value, and both or neither observe."""
        same_kind = (self.obs_size_a is None) == (self.obs_size_b is None)
        return not self.observation and not self.changes and same_kind

    def status_count(self, status: Status | str) -> int:
        """Number of observation pairs with ``status`` (a `Status` or its value; others raise)."""
        wanted = Status(status)
        return sum(p.status is wanted for p in self.pairs)


def compare(
    a: EnvReport,
    b: EnvReport,
    *,
    kwargs_a: Mapping[str, Any] | None = None,
    kwargs_b: Mapping[str, Any] | None = None,
) -> Comparison:
    """Compare two reports (``a`` is usually the older or default one).

    Observation rows are aligned by what they read (`mjinspect.diff.observation`); bodies,
    joints, actuators and tendons are matched by label, actions by index (what each drives,
    from the action layouts); reward terms by info key
    (`mjinspect.diff.reward`).

    Args:
        a: the first report.
        b: the second report.
        kwargs_a: ``a``'s constructor kwargs and values in use, if known (`Comparison.kwargs`).
        kwargs_b: the same for ``b``.

    Returns:
        A ``Comparison``; observation pairs are empty when either report has no observation
        section, terms are empty when neither has a reward section.
    """
    pairs: tuple[ObsPair, ...] = ()
    if a.observation is not None and b.observation is not None:
        pairs = align_rows(a.observation.rows, b.observation.rows)
    terms = compare_terms(a, b)
    constant_a, constant_b = reward_constant(a), reward_constant(b)
    changes = (
        *model_changes(a, b),
        *action_changes(a, b),
        *reward_changes(terms, constant_a, constant_b),
        *kwarg_changes(a.constructor, b.constructor),
        *termination_changes(a, b),
    )
    return Comparison(
        a=a.target,
        b=b.target,
        obs_size_a=a.observation.size if a.observation is not None else None,
        obs_size_b=b.observation.size if b.observation is not None else None,
        action_size_a=a.action.size if a.action is not None else None,
        action_size_b=b.action.size if b.action is not None else None,
        counts=count_pairs(a, b),
        pairs=pairs,
        blocks=summarize_pairs(pairs),
        terms=terms,
        constant_a=constant_a,
        constant_b=constant_b,
        kwargs=compare_kwargs(kwargs_a or {}, kwargs_b or {}),
        observation=observation_changes(pairs),
        changes=changes,
    )


def diff(
    target_a: str,
    target_b: str,
    *,
    kwargs_a: dict[str, Any] | None = None,
    kwargs_b: dict[str, Any] | None = None,
    steps: int = 300,
    seed: int = 0,
    cache: bool = False,
) -> Comparison:
    """Describe both targets (layouts, reward terms; short rollouts: `mjinspect.describe`, from
    its cache when ``cache``) and compare them, with their constructor kwargs in use.

    Raises:
        UserError: either target or kwarg set is bad.
    """
    from mjinspect.api import describe

    sections = ("model", "observation", "action", "reward")
    a = describe(target_a, kwargs=kwargs_a, steps=steps, seed=seed, sections=sections, cache=cache)
    b = describe(target_b, kwargs=kwargs_b, steps=steps, seed=seed, sections=sections, cache=cache)
    return compare(a, b, kwargs_a=a.constructor, kwargs_b=b.constructor)
