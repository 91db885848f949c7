"""The JSON Schemas of mjinspect's JSON, generated from the dataclasses that hold it: describe
and diff reports (``mjinspect.introspect.report``, ``mjinspect.render.diff``), bench run records
(``mjinspect.bench.record``) and audits of an env's documentation (``mjinspect.audit``).

The shipped file ``mjinspect/schema/describe.schema.json`` is this module's output
(``python -m mjinspect.schema describe > mjinspect/schema/describe.schema.json``, the same for
``diff``, ``run`` and ``audit``); a test keeps them equal, so the schemas cannot drift from the code.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import types
import typing
from importlib import resources
from typing import Any

from mjinspect.introspect import report

# Descriptions of the fields a reader most needs explained; the rest are described by their class.
FIELD_DOCS: dict[str, str] = {
    "ObsRow.field": "MjData field the index is read from (qpos, qvel, cfrc_ext, …); null if unattributed",
    "ObsRow.element": "flat, row-major index into that MjData array (cfrc_ext body b, component c: 6b+c)",
    "ObsRow.component": "component in MuJoCo's order: x…qz for free-joint qpos, torque_x…force_z, …",
    "ObsRow.transform": "how the index is made (Transform): from its MjData element identity, sin, cos, log1p, arcsinh, clip, scale, offset, affine, difference, indicator; from several linear, derived; from none attribute, previous, constant; or unattributed",
    "Derivation.kind": "the quantity MuJoCo derives (DerivationKind): velocity (Jacobian times qvel), euler, quaternion (of the rotation), relative (position in the ref entity's frame), distance (to the ref entity)",
    "ObsRow.unit": "unit of the observation entry, from the unit of what it reads and its transform (m, rad, m/s, rad/s, N, N·m, kg, unitless; m/step for a velocity times the env's step; 'unitless (÷ 0.1 m)' for a quantity times a constant; '-' unknown)",
    "ObsRow.minus": "the subtracted element of a difference: the value is scale × (field[element] − minus), scale positive",
    "ObsRow.dead": "constant by construction, proved by the rule in dead_rule (not merely still "
    "in a rollout: that is idle)",
    "ObsRow.dead_rule": "the rule that proved dead (DeadRule): constant (nothing in MjData or the "
    "env's attributes moves it, and it stayed constant over the rollout), world_body (cfrc_ext, "
    "cvel or cinert of the world body), untouchable_body (cfrc_ext of bodies no contact, "
    "connect/weld equality or xfrc_applied can reach), unactuated_dof (qfrc_actuator of dofs no "
    "actuator reaches); null when not dead",
    "ObsRow.idle": "not dead, but constant over every reset() and step() observation of the "
    "seeded random rollout (ObservationReport.idle_steps); no proof that it cannot move",
    "ObservationReport.dead": "indices proved constant by construction (ObsRow.dead_rule)",
    "ObservationReport.idle": "indices not proved dead that stayed constant over the rollout",
    "ObservationReport.idle_steps": "steps of the seeded random rollout that decided idle; null: "
    "no rollout, nothing is idle",
    "ObservationReport.idle_resets": "reset() observations of that rollout, the first included",
    "ObsRow.clip": "[lo, hi] of a clip transform",
    "ObsRow.step_clip": "[lo, hi] step() clips the observer's value of this index to before "
    "returning it (null: step() returns it as the observer does; the report's notes say whether "
    "reset() clips too)",
    "ObsRow.step_noise": "the largest deviation step() adds to the observer's value of this index "
    "(noise added in step() only; null: none)",
    "Joint.qpos_adr": "first index of the joint in MjData.qpos",
    "Joint.dof_adr": "first index of the joint in MjData.qvel (and every nv-sized array)",
    "Joint.range": "joint range in rad (hinge, ball) or m (slide); null if unlimited",
    "Actuator.index": "actuator id (before mujoco 4 also its control index, MjData.ctrl[index])",
    "Actuator.ctrl_adr": "its first control, MjData.ctrl[ctrl_adr] (the action index of a "
    "MujocoEnv, which writes action i to ctrl[i])",
    "Actuator.ctrl_num": "how many controls it takes (mujoco 4: 3 or 4 for an orientation servo)",
    "Actuator.generalized_force_range": "gear × gain × ctrlrange clipped to forcerange; null if it "
    "depends on the state",
    "ActionRow.mapping": "ctrl (written to ctrl[index] unchanged), affine, delta, state, mixed, "
    "none (moves nothing), nonlinear (see unexplained) or unprobed (see ActionReport.note)",
    "ActionRow.gear": "the full gear of the actuator behind the index (6 numbers; a joint's or "
    "tendon's is its first); null when the index moves no single actuator's control",
    "ActionEffect.field": "MjData field the action index writes before the physics steps",
    "ActionEffect.element": "flat, row-major index into that MjData array",
    "ActionEffect.scale": "d entry / d action: entry = clip(base + offset + scale·a, clip)",
    "ActionEffect.base": "the current MjData value the entry starts from (a delta); null: none",
    "ActionEffect.clip": "[lo, hi] the new value is clipped to (inf: no bound seen)",
    "ActionReport.identity": "every index i is written to MjData.ctrl[i] unchanged (verified)",
    "ActionReport.note": "what could not be probed, and why; null when everything was",
    "ActionReport.order_differs": "the indices that each drive one joint's actuator alone are "
    "not in the joints' qpos order (from these rows: a mocap or multi-actuator index names none)",
    "SumCheck.constant": "a constant part of the reward that info does not report",
    "Options.dt": "timestep × frame_skip: the env's step duration in s",
    "Options.max_episode_steps": "the episode limit episodes run into: the smallest confirmed of "
    "episode_limits (else the smallest no rollout episode outlasted); null when none",
    "Options.episode_limits": "every episode step limit read from a layer of the env (TimeLimit, "
    "the env's own counter, a wrapped dm_control Environment), confirmed by intervention",
    "EnvReport.observation": "null for a model file; present for an env",
}


def _type_schema(hint: Any, defs: dict[str, Any]) -> dict[str, Any]:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        return {"anyOf": [_type_schema(a, defs) for a in args]}
    if hint is type(None):
        return {"type": "null"}
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return {"enum": [m.value for m in hint]}
    if hint is bool:
        return {"type": "boolean"}
    if hint is int:
        return {"type": "integer"}
    if hint is float:
        # inf/-inf are written as strings (JSON has no infinity), nan as null
        return {"anyOf": [{"type": "number"}, {"enum": ["inf", "-inf"]}, {"type": "null"}]}
    if hint is str:
        return {"type": "string"}
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": _type_schema(args[0], defs)}
        return {
            "type": "array",
            "prefixItems": [_type_schema(a, defs) for a in args],
            "minItems": len(args),
            "maxItems": len(args),
        }
    if origin is list:
        return {"type": "array", "items": _type_schema(args[0], defs) if args else {}}
    if origin is dict or hint is dict:
        return {"type": "object"}
    if hint is Any:
        return {}
    if hint is object:
        return {}
    if dataclasses.is_dataclass(hint):
        _define(hint, defs)
        return {"$ref": f"#/$defs/{hint.__name__}"}
    raise TypeError(f"no JSON schema for {hint!r}")


def _class_doc(cls: type) -> str:
    doc = " ".join((cls.__doc__ or "").split())
    # dataclasses without a docstring get their signature as __doc__: not a description
    return cls.__name__ if not doc or doc.startswith(f"{cls.__name__}(") else doc


def _define(cls: type, defs: dict[str, Any]) -> None:
    if cls.__name__ in defs:
        return
    defs[cls.__name__] = {}  # placeholder against recursion
    hints = typing.get_type_hints(cls)
    props = {}
    for f in dataclasses.fields(cls):
        prop = _type_schema(hints[f.name], defs)
        # a field documents itself in its metadata (run records), or here
        doc = FIELD_DOCS.get(f"{cls.__name__}.{f.name}") or f.metadata.get("doc")
        if doc:
            prop = {**prop, "description": doc}
        props[f.name] = prop
    defs[cls.__name__] = {
        "type": "object",
        "description": _class_doc(cls),
        "properties": props,
        # a field added after the first files were written is absent from them ("later")
        "required": [f.name for f in dataclasses.fields(cls) if not f.metadata.get("later")],
        "additionalProperties": False,
    }


def _schema(root_cls: type, name: str, title: str) -> dict[str, Any]:
    defs: dict[str, Any] = {}
    _define(root_cls, defs)
    root = defs.pop(root_cls.__name__)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"https://mjinspect.invalid/schema/{name}.schema.json",
        "title": title,
        **root,
        "$defs": dict(sorted(defs.items())),
    }


def describe_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of one describe report."""
    return _schema(report.EnvReport, "describe", "mjinspect describe report")


def diff_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of ``mjinspect diff --format json``."""
    from mjinspect.render.diff import DiffReport

    return _schema(DiffReport, "diff", "mjinspect diff report")


def run_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of one ``mjinspect bench`` run record."""
    from mjinspect.bench.record import RunRecord

    return _schema(RunRecord, "run", "mjinspect bench run record")


def audit_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of ``mjinspect audit --format json``."""
    from mjinspect.audit.result import AuditReport

    return _schema(AuditReport, "audit", "mjinspect audit report")


SCHEMAS = {
    "describe": describe_schema,
    "diff": diff_schema,
    "run": run_schema,
    "audit": audit_schema,
}


def schema_text(name: str = "describe") -> str:
    return json.dumps(SCHEMAS[name](), indent=2, ensure_ascii=False) + "\n"


def shipped_schema(name: str = "describe") -> dict[str, Any]:
    """A schema file shipped in the package (``describe``, ``diff``, ``run`` or ``audit``)."""
    path = resources.files("mjinspect").joinpath(f"schema/{name}.schema.json")
    return json.loads(path.read_text("utf-8"))


if __name__ == "__main__":
    import sys

    print(schema_text(sys.argv[1] if len(sys.argv) > 1 else "describe"), end="")
