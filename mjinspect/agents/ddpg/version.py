"""The DDPG agent's version, and what changed at each version after the first.

A run record names the version that trained it (``agent_version``), and a checkpoint resumes only
a run that the same version began (`mjinspect.agents.ddpg.checkpoint.fingerprint`).
"""

from __future__ import annotations

from mjinspect.agents.common import AgentVersion

# Recorded in every run record (see `mjinspect.agents.common.AgentVersion`).
AGENT_VERSION = 3
AGENT_HISTORY = (
    AgentVersion(
        2,
        same_results=True,
        change="a faster training step: Adam in cache-sized blocks with the target network's "
        "soft update inside them, and the critic's single output back-propagated by a broadcast "
        "multiply instead of a one-column sgemm; every element goes through the same operations "
        "in the same order as before",
    ),
    AgentVersion(
        3,
        same_results=False,
        change="a faster training step: Adam in ten element-wise passes instead of thirteen (the "
        "moments kept without their (1-β) factors, the step's constants gathered into two "
        "scalars) and in larger blocks, and the actor's dQ/da taken through the critic's action "
        "columns only; the same update up to float32 rounding, which changes what a seed learns",
    ),
)
