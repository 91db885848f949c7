"""Action index → actuator → target joint/tendon/site, with gear, ctrlrange and force range.

Read from the env's action space and the model's actuators (Gymnasium's MujocoEnv writes
``action[i]`` to ``data.ctrl[i]``, so action index i is actuator i); the bounds are checked
against ``ctrlrange``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from mjinspect.report import ActionReport, ActionRow, ModelReport


def action_report(env: gym.Env, model: ModelReport) -> ActionReport:
    """The action layout of ``env`` from its action space and the model's actuators.

    Raises:
        ValueError: the action space does not match the actuators one to one.
    """
    space = env.action_space
    low = np.asarray(space.low, dtype=np.float64).ravel()
    high = np.asarray(space.high, dtype=np.float64).ravel()
    if low.size != len(model.actuators):
        raise ValueError(
            f"action space has {low.size} entries but the model has {len(model.actuators)} "
            "actuators; this env does not write actions to data.ctrl one to one"
        )
    rows = []
    for a in model.actuators:
        rows.append(
            ActionRow(
                index=a.index,
                actuator=a.label,
                actuator_named=a.named,
                target_type=a.target_type,
                target=a.target,
                qpos_adr=a.target_qpos_adr,
                dof_adr=a.target_dof_adr,
                gear=a.gear[0],
                low=float(low[a.index]),
                high=float(high[a.index]),
                ctrlrange=a.ctrlrange,
                generalized_force_range=a.generalized_force_range,
                force_unit=a.force_unit,
            )
        )
    return ActionReport(
        size=int(low.size),
        rows=tuple(rows),
        order_differs=model.action_order_differs,
        order_note=model.action_order_note,
    )
