"""Reward terms, their weights, the sums-to-reward check, and termination/reset facts of an env.

Everything here is measured on the live env (any Gymnasium env holding MuJoCo physics:
`mjinspect.introspect.physics.find_physics`), never looked up in a per-env table. The report's
``kind`` says which of four explanations the reward has: ``terms`` (info terms that sum to it),
``goal`` (a goal-conditioned ``compute_reward``), ``info`` (info values, some weighted sum of which
equals it) or ``none`` (info reports nothing it is made of); ``summary`` says it in one sentence.

One module per part of the report, each saying in its docstring how its part is measured:

- `mjinspect.introspect.reward.terms`: the info keys that sum to the reward (the sum check) and
  the weight kwargs tied to them by experiment;
- `mjinspect.introspect.reward.goal`: a goal-conditioned ``compute_reward``, probed at chosen
  distances from the goal;
- `mjinspect.introspect.reward.info_fit`: the weighted sums of the info values that equal the
  reward;
- `mjinspect.introspect.reward.termination`: termination and reset facts;
- `mjinspect.introspect.reward.summary`: the kind, the one-sentence summary, and a family's
  declared per-step range;
- `mjinspect.introspect.reward.assemble`: `reward_report` and `reward_report_and_stats`, which run
  the rollout and assemble the parts into a `RewardReport`;
- `mjinspect.introspect.reward.tolerance` (the one tolerance of every fit, and how fitted numbers
  are tidied) and `mjinspect.introspect.reward.failures` (env code that raises).
"""

from __future__ import annotations

from mjinspect.introspect.reward.assemble import reward_report, reward_report_and_stats
from mjinspect.introspect.reward.terms import is_reward_like, is_weight_kwarg

__all__ = [
    "reward_report",
    "reward_report_and_stats",
    "is_reward_like",
    "is_weight_kwarg",
]
