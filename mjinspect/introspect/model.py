"""``mujoco.MjModel`` → plain dataclasses: body tree, joints, actuators, tendons, sensors, options.

Everything here is read from the compiled model; nothing is typed in per model. Unnamed elements get
the labels of ``mjinspect.introspect.labels`` and ``named=False``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from mjinspect.introspect.labels import Labels, trn_obj
from mjinspect.introspect.limits import effective_steps
from mjinspect.introspect.report import (
    Actuator,
    Body,
    ContactRule,
    EpisodeLimit,
    Equality,
    Geom,
    Joint,
    ModelCounts,
    ModelReport,
    Options,
    Sensor,
    Site,
    Tendon,
    TendonElement,
)


def enum_name(enum: type, value: int, prefix: str) -> str:
    """MuJoCo enum value → its lower-case name without prefix (``mjJNT_HINGE`` → ``hinge``)."""
    try:
        return enum(int(value)).name.removeprefix(prefix).lower()
    except ValueError:
        return f"unknown({int(value)})"


def _t(values: Sequence[float] | np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


JOINT_QPOS_WIDTH = {"free": 7, "ball": 4, "slide": 1, "hinge": 1}
JOINT_DOF_WIDTH = {"free": 6, "ball": 3, "slide": 1, "hinge": 1}
_QPOS_UNIT = {"free": "m / unitless (quaternion)", "ball": "unitless (quaternion)", "slide": "m"}


def joint_qpos_unit(jtype: str) -> str:
    return _QPOS_UNIT.get(jtype, "rad")


def _joints(model: mujoco.MjModel, labels: Labels) -> tuple[Joint, ...]:
    out = []
    for j in range(model.njnt):
        jtype = enum_name(mujoco.mjtJoint, model.jnt_type[j], "mjJNT_")
        body = int(model.jnt_bodyid[j])
        dof = int(model.jnt_dofadr[j])
        width = JOINT_DOF_WIDTH[jtype]
        limited = bool(model.jnt_limited[j])
        rng = _t(model.jnt_range[j]) if limited else None
        rng_deg = (
            tuple(math.degrees(v) for v in rng) if rng is not None and jtype != "slide" else None
        )
        label, named = labels.joint(j)
        out.append(
            Joint(
                id=j,
                label=label,
                named=named,
                type=jtype,
                body=body,
                body_label=labels.body(body)[0],
                qpos_adr=int(model.jnt_qposadr[j]),
                qpos_width=JOINT_QPOS_WIDTH[jtype],
                dof_adr=dof,
                dof_width=width,
                limited=limited,
                range=rng,  # type: ignore[arg-type]
                range_deg=rng_deg,  # type: ignore[arg-type]
                damping=_t(model.dof_damping[dof : dof + width]),
                armature=_t(model.dof_armature[dof : dof + width]),
                frictionloss=_t(model.dof_frictionloss[dof : dof + width]),
                stiffness=float(model.jnt_stiffness[j]),
                unit=joint_qpos_unit(jtype),
            )
        )
    return tuple(out)


def _bodies(model: mujoco.MjModel, labels: Labels) -> tuple[Body, ...]:
    geoms_of: list[list[Geom]] = [[] for _ in range(model.nbody)]
    for g in range(model.ngeom):
        gtype = enum_name(mujoco.mjtGeom, model.geom_type[g], "mjGEOM_")
        mat = int(model.geom_matid[g])
        mesh = int(model.geom_dataid[g]) if gtype == "mesh" else -1
        label, named = labels.geom(g)
        geoms_of[int(model.geom_bodyid[g])].append(
            Geom(
                id=g,
                label=label,
                named=named,
                type=gtype,
                size=_t(model.geom_size[g]),
                pos=_t(model.geom_pos[g]),  # type: ignore[arg-type]
                rgba=_t(model.geom_rgba[g]),  # type: ignore[arg-type]
                material=labels.material(mat)[0] if mat >= 0 else None,
                mesh=labels.mesh(mesh)[0] if mesh >= 0 else None,
                contype=int(model.geom_contype[g]),
                conaffinity=int(model.geom_conaffinity[g]),
            )
        )
    sites_of: list[list[Site]] = [[] for _ in range(model.nbody)]
    for s in range(model.nsite):
        label, named = labels.site(s)
        sites_of[int(model.site_bodyid[s])].append(
            Site(id=s, label=label, named=named, pos=_t(model.site_pos[s]))  # type: ignore[arg-type]
        )
    joints_of: list[list[int]] = [[] for _ in range(model.nbody)]
    for j in range(model.njnt):
        joints_of[int(model.jnt_bodyid[j])].append(j)
    children: list[list[int]] = [[] for _ in range(model.nbody)]
    depth = [0] * model.nbody
    for b in range(1, model.nbody):
        parent = int(model.body_parentid[b])
        children[parent].append(b)
        depth[b] = depth[parent] + 1  # parents always come before children in MuJoCo's order
    out = []
    for b in range(model.nbody):
        label, named = labels.body(b)
        out.append(
            Body(
                id=b,
                label=label,
                named=named,
                parent=-1 if b == 0 else int(model.body_parentid[b]),
                depth=depth[b],
                mass=float(model.body_mass[b]),
                inertia=_t(model.body_inertia[b]),  # type: ignore[arg-type]
                pos=_t(model.body_pos[b]),  # type: ignore[arg-type]
                joints=tuple(joints_of[b]),
                geoms=tuple(geoms_of[b]),
                sites=tuple(sites_of[b]),
                children=tuple(children[b]),
            )
        )
    return tuple(out)


def _force_unit(model: mujoco.MjModel, target_type: str, target_id: int) -> str:
    if target_type == "joint":
        jtype = enum_name(mujoco.mjtJoint, model.jnt_type[target_id], "mjJNT_")
        return {"slide": "N", "hinge": "N·m", "ball": "N·m"}.get(jtype, "N, N·m")
    if target_type == "tendon":
        wraps = model.wrap_type[
            model.tendon_adr[target_id] : model.tendon_adr[target_id] + model.tendon_num[target_id]
        ]
        fixed = all(int(w) == int(mujoco.mjtWrap.mjWRAP_JOINT) for w in wraps)
        return "-" if fixed else "N"
    return "-"


def actuator_count(model: mujoco.MjModel) -> int:
    """How many actuators the model has: ``nactuator`` on mujoco 4, where ``nu`` counts controls
    (an orientation servo takes 3 or 4), ``nu`` before."""
    return int(getattr(model, "nactuator", model.nu))


def actuator_controls(model: mujoco.MjModel, a: int) -> range:
    """The ``MjData.ctrl`` indices of actuator ``a`` (one per actuator before mujoco 4)."""
    adr = getattr(model, "actuator_ctrladr", None)
    if adr is None:
        return range(a, a + 1)
    return range(int(adr[a]), int(adr[a]) + int(model.actuator_ctrlnum[a]))


def actuator_output(model: mujoco.MjModel, a: int) -> int:
    """The first force output of actuator ``a``: its row of ``actuator_gear`` (``nout`` rows on
    mujoco 4, one per actuator before)."""
    adr = getattr(model, "actuator_outadr", None)
    return a if adr is None else int(adr[a])


def control_actuators(model: mujoco.MjModel) -> tuple[int, ...]:
    """For each control ``ctrl[c]``, the actuator it belongs to."""
    owner = [0] * model.nu
    for a in range(actuator_count(model)):
        for c in actuator_controls(model, a):
            owner[c] = a
    return tuple(owner)


_XYZ = ("x", "y", "z")
# mujoco 4's mjtCtrlInput bits, in bit order, with the name of the control each one adds
_INPUT_BITS = (("POS", "pos"), ("VEL", "vel"), ("FF", "ff"), ("VOLTAGE", "voltage"))
_INPUT_BITS += (("PRESSURE", "pressure"),)


def control_inputs(model: mujoco.MjModel, a: int) -> tuple[str, ...]:
    """The names of actuator ``a``'s controls when it has several, in ``ctrl`` order; ``()`` for
    one control. An orientation servo's are its target's chart (``expmap_x`` … or ``qw`` …); a
    multi-input actuator's (pid) follow its ``actuator_ctrlspec`` bits (``pos``, ``vel``, ``ff``);
    ``c0``, ``c1`` … when neither says."""
    n = len(actuator_controls(model, a))
    if n <= 1:
        return ()
    spec = int(model.actuator_ctrlspec[a])
    so3 = getattr(mujoco.mjtGain, "mjGAIN_SO3", None)
    if so3 is not None and int(model.actuator_gaintype[a]) == int(so3):
        names = {3: tuple(f"expmap_{c}" for c in _XYZ), 4: ("qw", "qx", "qy", "qz")}
        return names.get(n, tuple(f"c{i}" for i in range(n)))
    bits = getattr(mujoco, "mjtCtrlInput", None)
    names = tuple(
        name
        for key, name in _INPUT_BITS
        if bits is not None and spec & int(getattr(bits, f"mjINPUT_{key}", 0))
    )
    return names if len(names) == n else tuple(f"c{i}" for i in range(n))


def _actuators(model: mujoco.MjModel, labels: Labels) -> tuple[Actuator, ...]:
    out = []
    for a in range(actuator_count(model)):
        controls = actuator_controls(model, a)
        # per-control arrays (ctrlrange) and per-output arrays (gear) are read at the first one
        c0, out0 = controls.start, actuator_output(model, a)
        trntype = enum_name(mujoco.mjtTrn, model.actuator_trntype[a], "mjTRN_")
        target_id, ref_id = (int(v) for v in model.actuator_trnid[a])
        obj = trn_obj(int(model.actuator_trntype[a]), ref_id)
        target_type = obj.name.removeprefix("mjOBJ_").lower() if obj is not None else "undefined"
        qpos_adr = dof_adr = None
        if target_type == "joint" and target_id >= 0:
            qpos_adr = int(model.jnt_qposadr[target_id])
            dof_adr = int(model.jnt_dofadr[target_id])
        gain = float(model.actuator_gainprm[a, 0])
        gaintype = enum_name(mujoco.mjtGain, model.actuator_gaintype[a], "mjGAIN_")
        biastype = enum_name(mujoco.mjtBias, model.actuator_biastype[a], "mjBIAS_")
        ctrllimited = bool(model.actuator_ctrllimited[c0])
        forcelimited = bool(model.actuator_forcelimited[a])
        ctrlrange = _t(model.actuator_ctrlrange[c0]) if ctrllimited else None
        forcerange = _t(model.actuator_forcerange[a]) if forcelimited else None
        gear = _t(model.actuator_gear[out0])
        gen = None
        # Only a fixed gain without bias maps a control range to a fixed force range.
        if (
            ctrlrange is not None
            and gaintype == "fixed"
            and biastype == "none"
            and target_type in ("joint", "tendon")
        ):
            force = np.array(ctrlrange) * gain
            if forcerange is not None:
                force = np.clip(force, *forcerange)
            g = np.sort(force * gear[0])
            gen = (float(g[0]), float(g[1]))
        label, named = labels.actuator(a)
        out.append(
            Actuator(
                index=a,
                label=label,
                named=named,
                ctrl_adr=c0,
                ctrl_num=len(controls),
                ctrl_inputs=control_inputs(model, a),
                trntype=trntype,
                target_type=target_type,
                target=labels.object(obj, target_id)[0],
                target_id=target_id,
                target_qpos_adr=qpos_adr,
                target_dof_adr=dof_adr,
                gear=gear,
                dyntype=enum_name(mujoco.mjtDyn, model.actuator_dyntype[a], "mjDYN_"),
                gaintype=gaintype,
                biastype=biastype,
                gain=gain,
                ctrllimited=ctrllimited,
                ctrlrange=ctrlrange,  # type: ignore[arg-type]
                forcelimited=forcelimited,
                forcerange=forcerange,  # type: ignore[arg-type]
                generalized_force_range=gen,
                force_unit=_force_unit(model, target_type, target_id),
            )
        )
    return tuple(out)


def action_order_check(actuators: Sequence[Actuator]) -> tuple[bool, str | None]:
    """Whether the ctrl order differs from the qpos order of the joints the actuators drive.

    This is the model's own fact, by control (``MjData.ctrl``): a model file's actions, but not
    an env's, whose actions need not be its controls (Fetch's first three move a mocap body);
    an env's action-order warning comes from its action layout
    (`mjinspect.introspect.action.order`).

    Returns:
        ``(differs, note)``; the note lists ctrl index → joint (qpos address) when it differs.
    """
    driven = [
        (a.ctrl_adr, a.target, a.target_qpos_adr)
        for a in actuators
        if a.target_qpos_adr is not None
    ]
    adrs = [adr for _, _, adr in driven]
    if adrs == sorted(adrs):
        return False, None
    order = ", ".join(f"ctrl {i} → {name} (qpos {adr})" for i, name, adr in driven)
    return True, f"ctrl order differs from the joints' qpos order: {order}"


def _tendons(model: mujoco.MjModel, labels: Labels) -> tuple[Tendon, ...]:
    out = []
    for t in range(model.ntendon):
        adr, num = int(model.tendon_adr[t]), int(model.tendon_num[t])
        path = []
        for w in range(adr, adr + num):
            wtype = enum_name(mujoco.mjtWrap, model.wrap_type[w], "mjWRAP_")
            objid = int(model.wrap_objid[w])
            prm = float(model.wrap_prm[w])
            if wtype == "joint":
                path.append(TendonElement("joint", labels.joint(objid)[0], prm))
            elif wtype == "pulley":
                path.append(TendonElement("pulley", "-", prm))
            elif wtype == "site":
                path.append(TendonElement("site", labels.site(objid)[0], None))
            else:  # sphere or cylinder: a wrapping geom
                path.append(TendonElement(f"geom ({wtype})", labels.geom(objid)[0], None))
        kind = "fixed" if path and all(e.type == "joint" for e in path) else "spatial"
        limited = bool(model.tendon_limited[t])
        label, named = labels.tendon(t)
        out.append(
            Tendon(
                id=t,
                label=label,
                named=named,
                kind=kind,
                limited=limited,
                range=_t(model.tendon_range[t]) if limited else None,  # type: ignore[arg-type]
                stiffness=float(np.ravel(model.tendon_stiffness[t])[0]),
                damping=float(np.ravel(model.tendon_damping[t])[0]),
                path=tuple(path),
            )
        )
    return tuple(out)


def _sensors(model: mujoco.MjModel, labels: Labels) -> tuple[Sensor, ...]:
    out = []
    for s in range(model.nsensor):
        objtype = int(model.sensor_objtype[s])
        try:
            obj = mujoco.mjtObj(objtype)
        except ValueError:
            obj = None
        if obj == mujoco.mjtObj.mjOBJ_UNKNOWN:  # clock, user sensors without an object
            obj = None
        label, named = labels.sensor(s)
        out.append(
            Sensor(
                id=s,
                label=label,
                named=named,
                type=enum_name(mujoco.mjtSensor, model.sensor_type[s], "mjSENS_"),
                object_type="none" if obj is None else enum_name(mujoco.mjtObj, objtype, "mjOBJ_"),
                object=labels.object(obj, int(model.sensor_objid[s]))[0],
                dim=int(model.sensor_dim[s]),
                adr=int(model.sensor_adr[s]),
                noise=float(model.sensor_noise[s]),
                cutoff=float(model.sensor_cutoff[s]),
            )
        )
    return tuple(out)


def _equalities(model: mujoco.MjModel, labels: Labels) -> tuple[Equality, ...]:
    out = []
    for e in range(model.neq):
        objtype = int(model.eq_objtype[e])
        try:
            obj = mujoco.mjtObj(objtype)
        except ValueError:
            obj = None
        label, named = labels.equality(e)
        out.append(
            Equality(
                id=e,
                label=label,
                named=named,
                type=enum_name(mujoco.mjtEq, model.eq_type[e], "mjEQ_"),
                object_type=enum_name(mujoco.mjtObj, objtype, "mjOBJ_"),
                obj1=labels.object(obj, int(model.eq_obj1id[e]))[0],
                obj2=labels.object(obj, int(model.eq_obj2id[e]))[0],
                active=bool(model.eq_active0[e]),
            )
        )
    return tuple(out)


def _contacts(model: mujoco.MjModel, labels: Labels) -> tuple[ContactRule, ...]:
    out = []
    for p in range(model.npair):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_PAIR, p) or f"pair {p}"
        g1, g2 = int(model.pair_geom1[p]), int(model.pair_geom2[p])
        out.append(ContactRule("pair", name, labels.geom(g1)[0], labels.geom(g2)[0]))
    for x in range(model.nexclude):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_EXCLUDE, x) or f"exclude {x}"
        sig = int(model.exclude_signature[x])
        b1, b2 = sig >> 16, sig & 0xFFFF
        out.append(ContactRule("exclude", name, labels.body(b1)[0], labels.body(b2)[0]))
    return tuple(out)


def _options(
    model: mujoco.MjModel,
    *,
    frame_skip: int | None,
    max_episode_steps: int | None,
    episode_limits: tuple[EpisodeLimit, ...],
) -> Options:
    opt = model.opt
    return Options(
        timestep=float(opt.timestep),
        integrator=enum_name(mujoco.mjtIntegrator, opt.integrator, "mjINT_"),
        gravity=_t(opt.gravity),  # type: ignore[arg-type]
        solver=enum_name(mujoco.mjtSolver, opt.solver, "mjSOL_"),
        iterations=int(opt.iterations),
        tolerance=float(opt.tolerance),
        cone=enum_name(mujoco.mjtCone, opt.cone, "mjCONE_"),
        jacobian=enum_name(mujoco.mjtJacobian, opt.jacobian, "mjJAC_"),
        wind=_t(opt.wind),  # type: ignore[arg-type]
        density=float(opt.density),
        viscosity=float(opt.viscosity),
        frame_skip=frame_skip,
        dt=None if frame_skip is None else float(opt.timestep) * frame_skip,
        max_episode_steps=max_episode_steps,
        episode_limits=episode_limits,
    )


def model_report(
    model: mujoco.MjModel,
    *,
    frame_skip: int | None = None,
    max_episode_steps: int | None = None,
    episode_limits: tuple[EpisodeLimit, ...] = (),
) -> ModelReport:
    """Describe a compiled model.

    Args:
        model: the compiled model.
        frame_skip: the env's frame skip, when the model belongs to an env.
        max_episode_steps: the env's time limit, when it has one and ``episode_limits`` are not
            given (they decide: `mjinspect.introspect.limits.effective_steps`).
        episode_limits: the limits the env's layers impose (`mjinspect.introspect.limits`).
    """
    labels = Labels(model)
    actuators = _actuators(model, labels)
    differs, note = action_order_check(actuators)
    return ModelReport(
        counts=ModelCounts(
            nbody=model.nbody,
            njnt=model.njnt,
            nq=model.nq,
            nv=model.nv,
            nu=model.nu,
            ngeom=model.ngeom,
            nsite=model.nsite,
            ntendon=model.ntendon,
            nsensor=model.nsensor,
            nsensordata=model.nsensordata,
            neq=model.neq,
            nkey=model.nkey,
            nmesh=model.nmesh,
        ),
        bodies=_bodies(model, labels),
        joints=_joints(model, labels),
        actuators=actuators,
        action_order_differs=differs,
        action_order_note=note,
        tendons=_tendons(model, labels),
        sensors=_sensors(model, labels),
        equalities=_equalities(model, labels),
        contacts=_contacts(model, labels),
        options=_options(
            model,
            frame_skip=frame_skip,
            max_episode_steps=(
                effective_steps(episode_limits) if episode_limits else max_episode_steps
            ),
            episode_limits=episode_limits,
        ),
    )


def model_digest(model: mujoco.MjModel) -> str:
    """SHA-256 of the compiled model (its ``mj_saveModel`` bytes): equal models, equal digests."""
    from mjinspect.digest import sha256_hex

    buf = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return sha256_hex(buf.tobytes())
