"""Model parameters of two reports: counts, options, bodies, joints and tendons (matched by
label), and the actuator behind each action index."""

from __future__ import annotations

from dataclasses import dataclass

from mjinspect.diff.values import Change, by_label, same, value_changes
from mjinspect.introspect.report import EnvReport

COUNTS = ("nbody", "njnt", "nq", "nv", "nu", "ngeom", "nsite", "ntendon", "nsensor")
"""The model counts a version page sets side by side."""

OPTIONS = (
    "timestep",
    "frame_skip",
    "dt",
    "max_episode_steps",
    "integrator",
    "solver",
    "iterations",
    "cone",
    "gravity",
    "wind",
    "density",
    "viscosity",
)
"""The options (and env step settings) compared."""

_JOINT = (
    "type",
    "qpos_adr",
    "dof_adr",
    "limited",
    "range",
    "damping",
    "armature",
    "stiffness",
    "frictionloss",
)
_ACTUATOR = (
    "target",
    "gear",
    "ctrlrange",
    "forcerange",
    "generalized_force_range",
    "gaintype",
    "biastype",
)


@dataclass(frozen=True)
class CountPair:
    """One model count (``nbody``, ``nq`` …) on both sides."""

    name: str
    a: int
    b: int


def count_pairs(a: EnvReport, b: EnvReport) -> tuple[CountPair, ...]:
    """The `COUNTS` of both models."""
    return tuple(
        CountPair(name, getattr(a.model.counts, name), getattr(b.model.counts, name))
        for name in COUNTS
    )


def model_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Counts, options, bodies, joints, actuators and tendons that differ."""
    ma, mb = a.model, b.model
    out = value_changes("model", "counts", vars(ma.counts), vars(mb.counts))
    out += value_changes(
        "option",
        "options",
        {k: getattr(ma.options, k) for k in OPTIONS},
        {k: getattr(mb.options, k) for k in OPTIONS},
    )
    out += by_label("body", ma.bodies, mb.bodies, ("mass", "inertia", "pos", "parent"))
    out += by_label("joint", ma.joints, mb.joints, _JOINT)
    out += by_label("tendon", ma.tendons, mb.tendons, ("kind", "range", "stiffness", "damping"))
    return out


def action_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Action index by index: the actuator's target, gear, ctrlrange and force range."""
    acts_a, acts_b = a.model.actuators, b.model.actuators
    out = []
    for i in range(max(len(acts_a), len(acts_b))):
        x = acts_a[i] if i < len(acts_a) else None
        y = acts_b[i] if i < len(acts_b) else None
        item = f"action {i}"
        if x is None or y is None:
            target_a = None if x is None else x.target
            target_b = None if y is None else y.target
            out.append(Change("action", item, "target", target_a, target_b))
            continue
        for attr in _ACTUATOR:
            va, vb = getattr(x, attr), getattr(y, attr)
            if not same(va, vb):
                out.append(Change("action", item, attr, va, vb))
    if a.model.action_order_differs != b.model.action_order_differs:
        out.append(
            Change(
                "action",
                "order",
                "differs from qpos order",
                a.model.action_order_differs,
                b.model.action_order_differs,
            )
        )
    return out
