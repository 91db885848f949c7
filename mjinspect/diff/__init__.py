"""The one comparison engine: what changed between two reports, by meaning rather than by text.

Two env ids (Ant-v4 vs Ant-v5), one id under two kwarg sets, or an env against an MJCF file are
described, then compared (`compare`, `diff`): observation indices matched by what they read,
whatever their kind (an MjData element, a derivation, an env attribute, a constant, the previous
step's value of an index), so an index that moved is reported old → new rather than as a
removal and an addition, and identical observation code gives no observation change
(`mjinspect.diff.observation`); what each action index drives, from the action layouts, and
model parameters (body masses, joint ranges, damping, armature, stiffness, actuator gear and
ctrlrange, timestep, frame_skip …; bodies, joints, actuators and tendons matched by label:
`mjinspect.diff.model`);
reward terms and their weights, and termination settings (`mjinspect.diff.reward`); constructor
defaults (`mjinspect.diff.kwargs`). Identical targets give an empty diff.

It returns data — a `Comparison` of dataclasses, one `Status` vocabulary (same, changed, moved,
renamed, removed, added) — and formats nothing: `mjinspect.render.diff` makes the ``mjinspect
diff`` views and its JSON document of it, and the site's version pages (v4 vs v5) render the
same `Comparison` through their template. `compare` never touches mujoco.
"""

from mjinspect.diff.compare import Comparison, compare, diff
from mjinspect.diff.kwargs import KwargDiff, compare_kwargs
from mjinspect.diff.model import CountPair
from mjinspect.diff.observation import (
    ObsBlock,
    ObsPair,
    align_rows,
    observation_changes,
    row_key,
    summarize_pairs,
)
from mjinspect.diff.reward import TermDiff, compare_terms
from mjinspect.diff.status import Status
from mjinspect.diff.values import Change

__all__ = [
    "Change",
    "Comparison",
    "CountPair",
    "KwargDiff",
    "ObsBlock",
    "ObsPair",
    "Status",
    "TermDiff",
    "align_rows",
    "compare",
    "compare_kwargs",
    "compare_terms",
    "diff",
    "observation_changes",
    "row_key",
    "summarize_pairs",
]
