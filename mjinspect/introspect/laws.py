"""What an actuator's control means: its force law, read from the live model.

MuJoCo's actuator force is ``gain·ctrl + bias`` with ``gain = gainprm[0]`` (a fixed gain) and
``bias = biasprm[0] + biasprm[1]·length + biasprm[2]·velocity`` (an affine bias): a position
servo has ``biasprm[1] = −kp``, a velocity servo ``biasprm[2] = −kv``, a motor no bias. The
report's `Actuator` keeps ``gainprm[0]`` and the bias *type* only, and envs change the parameters
after loading the XML (Adroit's ``__init__`` writes ``actuator_gainprm``/``actuator_biasprm``),
so the law is read here from the model of the env as built (`live_laws`).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco

from mjinspect.introspect.model import actuator_controls, actuator_count, enum_name


@dataclass(frozen=True)
class ActuatorLaw:
    """The force law of one actuator, by the ``MjData.ctrl`` index of its first control."""

    ctrl_adr: int
    dyntype: str  # none, integrator, filter …
    gaintype: str  # fixed, affine, muscle …
    biastype: str  # none, affine, muscle …
    gainprm: tuple[float, float, float]
    biasprm: tuple[float, float, float]
    # MuJoCo clamps ctrl to ctrlrange before it acts (ctrllimited, clampctrl not disabled)
    clamped: bool


def actuator_laws(model: mujoco.MjModel) -> dict[int, ActuatorLaw]:
    """Every actuator's law, keyed by its first control index (the action index of an env that
    writes the action to ``ctrl``)."""
    disabled = int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL)
    out: dict[int, ActuatorLaw] = {}
    for a in range(actuator_count(model)):
        c0 = actuator_controls(model, a).start
        out[c0] = ActuatorLaw(
            ctrl_adr=c0,
            dyntype=enum_name(mujoco.mjtDyn, model.actuator_dyntype[a], "mjDYN_"),
            gaintype=enum_name(mujoco.mjtGain, model.actuator_gaintype[a], "mjGAIN_"),
            biastype=enum_name(mujoco.mjtBias, model.actuator_biastype[a], "mjBIAS_"),
            gainprm=tuple(float(v) for v in model.actuator_gainprm[a, :3]),  # type: ignore[arg-type]
            biasprm=tuple(float(v) for v in model.actuator_biasprm[a, :3]),  # type: ignore[arg-type]
            clamped=bool(model.actuator_ctrllimited[c0]) and not disabled,
        )
    return out


def live_laws(env_id: str, kwargs: Mapping[str, Any] | None = None) -> dict[int, ActuatorLaw] | str:
    """The actuator laws of ``env_id`` as ``gymnasium.make`` builds it (closed at once), or a
    sentence saying why they could not be read."""
    import gymnasium

    from mjinspect.introspect.physics import find_physics
    from mjinspect.introspect.targets import import_claiming_package

    env = None
    try:
        import_claiming_package(env_id)  # gymnasium_robotics for an Adroit id, as describe does
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gymnasium.make(env_id, **dict(kwargs or {}))
            physics = find_physics(env.unwrapped)
            if physics is None:
                return f"{env_id} holds no MuJoCo model the laws can be read from"
            return actuator_laws(physics.model)
    except Exception as exc:  # noqa: BLE001 - any failure leaves the laws unknown
        return f"building {env_id} to read its actuators raised {type(exc).__name__}: {exc}"
    finally:
        if env is not None:
            with contextlib.suppress(Exception):  # closing is best effort
                env.close()
