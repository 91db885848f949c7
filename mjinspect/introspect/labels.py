"""Stable labels for model elements, named or not.

MuJoCo lets bodies, joints, geoms, actuators … go unnamed (Ant's lower legs are). mjinspect never
invents a name: an unnamed element gets a label that says what it is and where it sits, for example
``body 4 (child of front_left_leg)``, and every record carries ``named=False`` beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

_OBJ = mujoco.mjtObj


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(model, obj, i) or ""


@dataclass(frozen=True)
class Labels:
    """Label look-ups for one compiled model.

    Each method returns ``(label, named)``; ``label`` is the element's own name when it has one.
    """

    model: mujoco.MjModel

    def _short_body(self, i: int) -> str:
        """A body's name, or ``body N`` — what other labels refer to (kept short in deep trees)."""
        name = _name(self.model, _OBJ.mjOBJ_BODY, i)
        return name or ("world" if i == 0 else f"body {i}")

    def body(self, i: int) -> tuple[str, bool]:
        name = _name(self.model, _OBJ.mjOBJ_BODY, i)
        if name:
            return name, True
        if i == 0:
            return "world", False
        parent = int(self.model.body_parentid[i])
        return f"body {i} (child of {self._short_body(parent)})", False

    def _in_body(self, kind: str, obj: mujoco.mjtObj, i: int, body_id: int) -> tuple[str, bool]:
        name = _name(self.model, obj, i)
        if name:
            return name, True
        return f"{kind} {i} (in {self._short_body(body_id)})", False

    def joint(self, i: int) -> tuple[str, bool]:
        return self._in_body("joint", _OBJ.mjOBJ_JOINT, i, int(self.model.jnt_bodyid[i]))

    def geom(self, i: int) -> tuple[str, bool]:
        return self._in_body("geom", _OBJ.mjOBJ_GEOM, i, int(self.model.geom_bodyid[i]))

    def site(self, i: int) -> tuple[str, bool]:
        return self._in_body("site", _OBJ.mjOBJ_SITE, i, int(self.model.site_bodyid[i]))

    def camera(self, i: int) -> tuple[str, bool]:
        return self._in_body("camera", _OBJ.mjOBJ_CAMERA, i, int(self.model.cam_bodyid[i]))

    def light(self, i: int) -> tuple[str, bool]:
        return self._in_body("light", _OBJ.mjOBJ_LIGHT, i, int(self.model.light_bodyid[i]))

    def tendon(self, i: int) -> tuple[str, bool]:
        name = _name(self.model, _OBJ.mjOBJ_TENDON, i)
        return (name, True) if name else (f"tendon {i}", False)

    def actuator(self, i: int) -> tuple[str, bool]:
        name = _name(self.model, _OBJ.mjOBJ_ACTUATOR, i)
        if name:
            return name, True
        trn_id, ref_id = (int(v) for v in self.model.actuator_trnid[i])
        target = self.object(_trn_obj(int(self.model.actuator_trntype[i]), ref_id), trn_id)[0]
        return f"actuator {i} (on {target})", False

    def sensor(self, i: int) -> tuple[str, bool]:
        name = _name(self.model, _OBJ.mjOBJ_SENSOR, i)
        return (name, True) if name else (f"sensor {i}", False)

    def equality(self, i: int) -> tuple[str, bool]:
        name = _name(self.model, _OBJ.mjOBJ_EQUALITY, i)
        return (name, True) if name else (f"equality {i}", False)

    def mesh(self, i: int) -> tuple[str, bool]:
        name = _name(self.model, _OBJ.mjOBJ_MESH, i)
        return (name, True) if name else (f"mesh {i}", False)

    def material(self, i: int) -> tuple[str, bool]:
        name = _name(self.model, _OBJ.mjOBJ_MATERIAL, i)
        return (name, True) if name else (f"material {i}", False)

    def object(self, obj: mujoco.mjtObj | None, i: int) -> tuple[str, bool]:
        """Label of any object by MuJoCo type; ``("-", False)`` for none (id < 0)."""
        if obj is None or i < 0:
            return "-", False
        method = _BY_OBJ.get(obj)
        if method is not None:
            return getattr(self, method)(i)
        name = _name(self.model, obj, i)
        kind = obj.name.removeprefix("mjOBJ_").lower()
        return (name, True) if name else (f"{kind} {i}", False)


_BY_OBJ: dict[mujoco.mjtObj, str] = {
    _OBJ.mjOBJ_BODY: "body",
    _OBJ.mjOBJ_XBODY: "body",
    _OBJ.mjOBJ_JOINT: "joint",
    _OBJ.mjOBJ_GEOM: "geom",
    _OBJ.mjOBJ_SITE: "site",
    _OBJ.mjOBJ_CAMERA: "camera",
    _OBJ.mjOBJ_LIGHT: "light",
    _OBJ.mjOBJ_TENDON: "tendon",
    _OBJ.mjOBJ_ACTUATOR: "actuator",
    _OBJ.mjOBJ_SENSOR: "sensor",
    _OBJ.mjOBJ_EQUALITY: "equality",
    _OBJ.mjOBJ_MESH: "mesh",
    _OBJ.mjOBJ_MATERIAL: "material",
}


_TRN = mujoco.mjtTrn
_TRN_OBJ: dict[int, mujoco.mjtObj] = {
    int(_TRN.mjTRN_JOINT): _OBJ.mjOBJ_JOINT,
    int(_TRN.mjTRN_JOINTINPARENT): _OBJ.mjOBJ_JOINT,
    int(_TRN.mjTRN_SLIDERCRANK): _OBJ.mjOBJ_SITE,
    int(_TRN.mjTRN_TENDON): _OBJ.mjOBJ_TENDON,
    int(_TRN.mjTRN_SITE): _OBJ.mjOBJ_SITE,
    int(_TRN.mjTRN_BODY): _OBJ.mjOBJ_BODY,
}
# mujoco 4's orientation servo (absent before): on a ball joint, or on a site with a refsite.
_TRN_SO3 = getattr(_TRN, "mjTRN_SO3", None)


def _trn_obj(trntype: int, ref_id: int = -1) -> mujoco.mjtObj | None:
    """The object type an actuator transmission of ``trntype`` points at.

    Args:
        trntype: ``actuator_trntype`` of the actuator.
        ref_id: its ``actuator_trnid[1]`` (the refsite, -1 for none): an SO3 transmission with a
            refsite drives a site, one without drives a ball joint.
    """
    if _TRN_SO3 is not None and trntype == int(_TRN_SO3):
        return _OBJ.mjOBJ_SITE if ref_id >= 0 else _OBJ.mjOBJ_JOINT
    return _TRN_OBJ.get(trntype)


trn_obj = _trn_obj
