"""Which body each row of a task page's tables belongs to, so that the page's 3D view can light up
a row's body and list a body's rows (``site_assets/mjinspect-viewer.js``).

Read from the describe report alone, by the labels it gives every element (a GLB of the model
names its nodes and materials by the same labels, `mjinspect.render.glb`): an observation row's
entity is a body, or an element on one (a joint → the body it moves, a site or geom → the body
holding it, an actuator → its target's body, a sensor → its object's body); an action row's
actuator → its target's body, or the body a mocap action writes. A tendon belongs to no one body,
nor does an env attribute or the previous step: those rows carry none.
"""

from __future__ import annotations

from dataclasses import dataclass

from mjinspect.introspect.report import ActionRow, EnvReport, ModelReport, ObsRow


@dataclass(frozen=True)
class RowBodies:
    """The body label of each row of a task page's tables (None: no one body), in table order."""

    observation: tuple[str | None, ...]
    action: tuple[str | None, ...]
    joints: tuple[str | None, ...]
    actuators: tuple[str | None, ...]


@dataclass(frozen=True)
class _Bodies:
    """Look-ups from an element's label to its body's label."""

    by_kind: dict[str, dict[str, str]]  # element kind → label → body label

    @classmethod
    def of(cls, model: ModelReport) -> _Bodies:
        bodies = {b.label: b.label for b in model.bodies}
        by_kind = {
            "body": bodies,
            "xbody": bodies,
            "joint": {j.label: j.body_label for j in model.joints},
            "site": {s.label: b.label for b in model.bodies for s in b.sites},
            "geom": {g.label: b.label for b in model.bodies for g in b.geoms},
        }
        by_kind["actuator"] = {
            a.label: body
            for a in model.actuators
            if (body := by_kind.get(a.target_type, {}).get(a.target)) is not None
        }
        by_kind["sensor"] = {
            s.label: body
            for s in model.sensors
            if (body := by_kind.get(s.object_type, {}).get(s.object)) is not None
        }
        return cls(by_kind)

    def body(self, kind: str | None, label: str | None) -> str | None:
        if kind is None or label is None:
            return None
        return self.by_kind.get(kind, {}).get(label)


def _obs_body(bodies: _Bodies, row: ObsRow) -> str | None:
    found = bodies.body(row.entity_type, row.entity)
    if found is None and row.derivation is not None:
        found = bodies.body(row.derivation.obj_type, row.derivation.label)
    return found


def _action_body(bodies: _Bodies, row: ActionRow) -> str | None:
    if row.actuator is not None:
        found = bodies.body("actuator", row.actuator)
        if found is not None:
            return found
    for effect in row.effects:
        found = bodies.body(effect.entity_type, effect.entity)
        if found is not None:
            return found
    return None


def row_bodies(report: EnvReport) -> RowBodies:
    """The body of every observation, action, joint and actuator row of ``report``'s page."""
    bodies = _Bodies.of(report.model)
    observation = report.observation.rows if report.observation is not None else ()
    action = report.action.rows if report.action is not None else ()
    return RowBodies(
        observation=tuple(_obs_body(bodies, r) for r in observation),
        action=tuple(_action_body(bodies, r) for r in action),
        joints=tuple(j.body_label for j in report.model.joints),
        actuators=tuple(bodies.body("actuator", a.label) for a in report.model.actuators),
    )
