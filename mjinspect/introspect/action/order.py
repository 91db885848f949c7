"""Whether the action order is the joints' order, read from the action layout itself.

The warning is about actions, so it is derived from what each action index was found to drive
(`mjinspect.introspect.report.ActionRow`), never from the model's actuator (``ctrl``) order: an
index counts only when it moves exactly one ``MjData`` entry, a control of one actuator whose
transmission is a joint (``ActionRow.qpos_adr``), however it is scaled or offset. An index that
moves a mocap body, several actuators at once (Fetch's gripper), an applied force, or nothing,
names no joint and takes no part; so an env whose actions drive no joint one by one has no
order warning, whatever the order of its actuators.
"""

from __future__ import annotations

from collections.abc import Sequence

from mjinspect.introspect.report import ActionRow

__all__ = ["action_order", "driven_joints"]


def driven_joints(rows: Sequence[ActionRow]) -> tuple[tuple[int, str, int], ...]:
    """``(action index, joint, qpos address)`` of every index that drives one joint's actuator
    alone (see the module docstring), in action order."""
    out = []
    for row in rows:
        effects = row.effects
        if len(effects) != 1 or effects[0].field != "ctrl" or row.unexplained:
            continue
        if row.actuator is None or row.target_type != "joint" or row.qpos_adr is None:
            continue
        out.append((row.index, row.target or "-", int(row.qpos_adr)))
    return tuple(out)


def action_order(rows: Sequence[ActionRow]) -> tuple[bool, str | None]:
    """Whether the joints the actions drive one by one are out of their qpos order.

    Returns:
        ``(differs, note)``; the note lists action index → joint (qpos address) of every index
        that drives one joint, when their qpos addresses do not increase with the index.
    """
    driven = driven_joints(rows)
    adrs = [adr for _, _, adr in driven]
    if adrs == sorted(adrs):
        return False, None
    order = ", ".join(f"action {i} → {name} (qpos {adr})" for i, name, adr in driven)
    return True, f"action order differs from the joints' qpos order: {order}"
