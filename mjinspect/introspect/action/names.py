"""Naming what probing the actions found: the entity, component and unit of a written entry or
a base value (`Names`), and an entry's label (`label`).
"""

from __future__ import annotations

import mujoco

from mjinspect.introspect.action.found import Entry
from mjinspect.introspect.action.prober import Prober
from mjinspect.introspect.model import control_actuators
from mjinspect.introspect.numbers import float32_decimal
from mjinspect.introspect.observation.fields import Semantics
from mjinspect.introspect.report import ActionBase, ActionEffect, Actuator, ModelReport

__all__ = ["Names", "label"]


def label(prober: Prober, k: int) -> str:
    """Written entry ``k`` as ``field[element]``, e.g. ``ctrl[2]``."""
    field, element = prober.written.locate(k)
    return f"{field.name}[{element}]"


def _control_unit(model: mujoco.MjModel, a: int) -> str:
    """The unit of an actuator's control where the control is a setpoint: a position servo's
    (kp·(ctrl − q)) is the joint's position, a velocity servo's its velocity; else ``-``."""
    gain, bias = model.actuator_gainprm[a], model.actuator_biasprm[a]
    fixed = int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
    affine = int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
    trn = int(model.actuator_trntype[a])
    joint = trn in (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
    if not (fixed and affine and joint and bias[0] == 0 and gain[0] != 0):
        return "-"
    kind = int(model.jnt_type[int(model.actuator_trnid[a, 0])])
    units = {int(mujoco.mjtJoint.mjJNT_HINGE): ("rad", "rad/s")}
    units[int(mujoco.mjtJoint.mjJNT_SLIDE)] = ("m", "m/s")
    if kind not in units:
        return "-"
    if bias[1] == -gain[0] and bias[2] <= 0:
        return units[kind][0]
    if bias[1] == 0 and bias[2] == -gain[0]:
        return units[kind][1]
    return "-"


class Names:
    """Entities, components and units of written entries and base values."""

    def __init__(self, prober: Prober, model: ModelReport) -> None:
        self.prober = prober
        self.semantics = Semantics(prober.model)
        self.actuators = model.actuators
        self.owner = control_actuators(prober.model)

    def actuator_of(self, control: int) -> tuple[Actuator, str | None]:
        a = self.actuators[self.owner[control]]
        component = a.ctrl_inputs[control - a.ctrl_adr] if a.ctrl_inputs else None
        return a, component

    def written(self, k: int) -> tuple[str, int, str | None, str | None, str | None, str]:
        field, element = self.prober.written.locate(k)
        if field.name == "ctrl":
            a, component = self.actuator_of(element)
            unit = _control_unit(self.prober.model, a.index)
            return field.name, element, a.label, "actuator", component, unit
        m = self.semantics.of(field, element)
        return field.name, element, m.entity, m.entity_type, m.component, m.unit

    def base(self, entry: Entry) -> ActionBase | None:
        if entry.base is None:
            return None
        if entry.base_k is None:
            field, element, entity, kind, component, _ = self.written(entry.k)
            return ActionBase(field, element, entity, kind, component)
        field, element = self.prober.bases.locate(entry.base_k)
        m = self.semantics.of(field, element)
        return ActionBase(field.name, element, m.entity, m.entity_type, m.component)

    def effect(self, entry: Entry, index: int | None) -> ActionEffect:
        field, element, entity, kind, component, unit = self.written(entry.k)
        a = self.actuator_of(element)[0] if field == "ctrl" else None
        return ActionEffect(
            field=field,
            element=element,
            entity=entity,
            entity_type=kind,
            component=component,
            unit=unit,
            scale=0.0 if index is None else entry.scales[index],
            offset=float32_decimal(entry.constant),
            base=self.base(entry),
            offset_varies=entry.varies,
            clip=entry.clip,
            shared_with=tuple(i for i in sorted(entry.scales) if i != index),
            target_type=None if a is None else a.target_type,
            target=None if a is None else a.target,
            gear=None if a is None else a.gear,
        )
