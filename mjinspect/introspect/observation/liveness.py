"""One meaning of *dead* and *idle*: the only place that decides either.

An observation index is **dead** when it is constant by construction, and a named rule
(`DeadRule`) proves it:

- ``constant``: the probes found no ``MjData`` element and no env attribute that moves it (a
  `Transform.CONSTANT` row; padding is one), *and* it stayed constant over every reset and step
  of the rollout. One that varied there was attributed wrongly: it becomes unattributed, with a
  note, and is never dead.
The other rules cover a row that is ``f(elements)`` for an elementwise ``f`` (identity, clip,
scale, sin …, a difference or sum) of ``MjData`` elements MuJoCo keeps at zero in this model
(``mj_resetData`` zeroes all of them; every rule reads the model, never a rollout):

- ``world_body``: ``cfrc_ext``, ``cvel`` or ``cinert`` of the world body. ``mj_rnePostConstraint``
  zeroes ``cfrc_ext`` and adds only to bodies ``1 … nbody-1``; ``mj_comVel`` zeroes ``cvel[0]``,
  ``mj_comPos`` zeroes ``cinert[0]``.
- ``unactuated_dof``: ``qfrc_actuator`` of a dof no actuator reaches. ``mj_fwdActuation`` sets
  ``qfrc_actuator = actuator_momentᵀ · actuator_force``, adds ``qfrc_gravcomp`` at joints with
  ``actuatorgravcomp`` and clamps; a joint transmission moves only its joint's dofs, a fixed
  tendon only its joints' dofs, and any other transmission is taken to reach every dof.
- ``untouchable_body``: ``cfrc_ext`` of bodies ``k >= 1`` that nothing in
  ``mj_rnePostConstraint`` can reach. That function sums into ``cfrc_ext[k]`` exactly (MuJoCo
  3.x–4.x source):

  1. ``xfrc_applied[k]`` (moved to the subtree centre of mass) when it is not zero;
  2. the force of every active contact (``efc_address >= 0``, no flex) one of whose two geoms
     belongs to ``k``;
  3. the force of every ``connect`` and ``weld`` equality with ``k`` as one of its two bodies (or
     as the body of one of its two sites).

  So ``k`` is untouchable when (1) ``xfrc_applied[k]`` is zero in the probed state, (2) none of
  its geoms can collide: for each geom ``g`` of ``k`` no geom ``h`` of another body has
  ``contype[g] & conaffinity[h]`` or ``contype[h] & conaffinity[g]``, and no explicit ``<pair>``
  names ``g`` (conservative: parent/child and weld filtering, exclusions, margins and the
  disable flags are ignored, so a pair they would filter still counts as colliding), and (3) no
  ``connect`` or ``weld`` equality names it, active or not (``eq_active`` can change at run
  time). An env that writes ``xfrc_applied`` or the collision masks inside ``step()`` is not
  visible in the model; the rollout check below is what catches it.

Every rule is also held against the rollout: a dead-by-rule index that varied along it is not
dead (a ``cfrc_ext`` one keeps its row and gets a note saying the rule was refuted).

Anything not proved dead that stayed still along the seeded random rollout (every
``reset()`` and ``step()`` observation, with resets and the time limit) is **idle** in N steps
with R resets: no proof that it cannot move. Everything else is live. A goal coordinate the env
never re-draws would be dead, but nothing here can prove that an env never re-draws it, so such a
column is idle at most.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mjinspect.introspect.observation.fit import unattributed
from mjinspect.introspect.report import DeadRule, ObsRow, RolloutStats, Transform

__all__ = [
    "Liveness",
    "actuated_dofs",
    "decide",
    "element_rule",
    "reachable_bodies",
    "rollout_resets",
    "silent_elements",
]

# Transforms whose value is a function of the elements the row reads, and of nothing else.
_ELEMENTWISE = frozenset(
    {
        Transform.IDENTITY,
        Transform.SIN,
        Transform.COS,
        Transform.LOG1P,
        Transform.ARCSINH,
        Transform.CLIP,
        Transform.SCALE,
        Transform.OFFSET,
        Transform.AFFINE,
        Transform.DIFFERENCE,
        Transform.INDICATOR,
        Transform.LINEAR,
    }
)


@dataclass(frozen=True)
class Liveness:
    """The rows with ``dead``, ``dead_rule`` and ``idle`` decided, and the rollout that decided
    idle (``steps``/``resets`` None when there was none, and then nothing is idle)."""

    rows: tuple[ObsRow, ...]
    dead: int
    idle: int
    steps: int | None
    resets: int | None


def _colliding_geoms(model: mujoco.MjModel) -> np.ndarray:
    """``(ngeom,)`` bool: geoms that may collide with a geom of another body, or that an
    explicit ``<pair>`` names (filters other than "same body" are ignored: conservative)."""
    ngeom = int(model.ngeom)
    out = np.zeros(ngeom, dtype=bool)
    if ngeom == 0:
        return out
    contype = np.asarray(model.geom_contype, dtype=np.int64)
    conaff = np.asarray(model.geom_conaffinity, dtype=np.int64)
    body = np.asarray(model.geom_bodyid)
    compatible = ((contype[:, None] & conaff[None, :]) != 0) | (
        (conaff[:, None] & contype[None, :]) != 0
    )
    compatible &= body[:, None] != body[None, :]
    out |= compatible.any(axis=1)
    for g in (*np.asarray(model.pair_geom1).tolist(), *np.asarray(model.pair_geom2).tolist()):
        out[int(g)] = True
    return out


def _equality_bodies(model: mujoco.MjModel) -> set[int]:
    """Bodies a ``connect`` or ``weld`` equality names (through a site too), active or not."""
    kinds = {int(mujoco.mjtEq.mjEQ_CONNECT), int(mujoco.mjtEq.mjEQ_WELD)}
    objtype = getattr(model, "eq_objtype", None)
    site = int(mujoco.mjtObj.mjOBJ_SITE)
    out: set[int] = set()
    for e in range(int(model.neq)):
        if int(model.eq_type[e]) not in kinds:
            continue
        for obj in (int(model.eq_obj1id[e]), int(model.eq_obj2id[e])):
            if obj < 0:
                continue
            by_site = objtype is None or int(objtype[e]) == site
            by_body = objtype is None or int(objtype[e]) != site
            if by_body and obj < model.nbody:
                out.add(obj)
            if by_site and obj < model.nsite:
                out.add(int(model.site_bodyid[obj]))
    return out


def reachable_bodies(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """``(nbody,)`` bool: bodies whose ``cfrc_ext`` some force can reach (see the module's
    docstring); the world body (0) is never reachable."""
    reach = np.zeros(int(model.nbody), dtype=bool)
    geoms = _colliding_geoms(model)
    reach[np.asarray(model.geom_bodyid)[geoms]] = True
    for b in _equality_bodies(model):
        reach[b] = True
    applied = np.asarray(data.xfrc_applied).reshape(int(model.nbody), 6)
    reach |= np.any(applied != 0, axis=1)
    reach[0] = False
    return reach


def actuated_dofs(model: mujoco.MjModel) -> np.ndarray:
    """``(nv,)`` bool: dofs ``qfrc_actuator`` may be non-zero at (see the module's docstring):
    those of a joint an actuator drives directly, of the joints of a fixed tendon an actuator
    drives, of a joint with ``actuatorgravcomp``; every dof when any actuator has another
    transmission (a spatial tendon, a site, a body, a slider-crank: conservative)."""
    nv = int(model.nv)
    out = np.zeros(nv, dtype=bool)
    dof_joint = np.asarray(model.dof_jntid)
    joint_kinds = {int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT)}
    tendon_kind = int(mujoco.mjtTrn.mjTRN_TENDON)
    wrap_joint = int(mujoco.mjtWrap.mjWRAP_JOINT)
    for a in range(int(model.nu)):
        kind, target = int(model.actuator_trntype[a]), int(model.actuator_trnid[a, 0])
        if kind in joint_kinds:
            out |= dof_joint == target
            continue
        if kind == tendon_kind:
            first, count = int(model.tendon_adr[target]), int(model.tendon_num[target])
            wraps = range(first, first + count)
            if all(int(model.wrap_type[w]) == wrap_joint for w in wraps):
                for w in wraps:
                    out |= dof_joint == int(model.wrap_objid[w])
                continue
        out[:] = True
        return out
    gravcomp = getattr(model, "jnt_actgravcomp", None)
    if gravcomp is not None:
        for j in np.flatnonzero(np.asarray(gravcomp)):
            out |= dof_joint == int(j)
    return out


@dataclass(frozen=True)
class _Silent:
    """What MuJoCo never writes a non-zero value to, in one model (see `silent_elements`)."""

    reachable: np.ndarray  # (nbody,) bool, from `reachable_bodies`
    actuated: np.ndarray  # (nv,) bool, from `actuated_dofs`

    def rule(self, field: str, element: int) -> DeadRule | None:
        """The rule that keeps ``MjData.<field>[element]`` at zero; None when none does."""
        if field in ("cfrc_ext", "cvel", "cinert"):
            body = element // (10 if field == "cinert" else 6)
            if body == 0:
                return DeadRule.WORLD_BODY
            if field == "cfrc_ext" and body < self.reachable.size and not self.reachable[body]:
                return DeadRule.UNTOUCHABLE_BODY
            return None
        if field == "qfrc_actuator" and 0 <= element < self.actuated.size:
            return None if self.actuated[element] else DeadRule.UNACTUATED_DOF
        return None


def silent_elements(model: mujoco.MjModel, data: mujoco.MjData) -> _Silent:
    """The ``MjData`` elements MuJoCo keeps at zero in this model (the module's rules)."""
    return _Silent(reachable_bodies(model, data), actuated_dofs(model))


def _reads(row: ObsRow) -> list[tuple[str, int]]:
    """The ``MjData`` elements an elementwise row reads (empty for any other row)."""
    if row.transform not in _ELEMENTWISE:
        return []
    if row.transform == Transform.LINEAR:
        return [(t.field, t.element) for t in (row.terms or ())]
    if row.field is None or row.element is None:
        return []
    out = [(row.field, row.element)]
    if row.minus is not None:
        out.append((row.minus.field, row.minus.element))
    return out


def element_rule(row: ObsRow, silent: _Silent) -> DeadRule | None:
    """The rule proving ``row`` dead when it is an elementwise transform of elements MuJoCo keeps
    at zero (``silent`` from `silent_elements`); None otherwise (also for a row the env adds
    noise to). Of several rules, the first that is not ``world_body`` names it."""
    if row.noise:
        return None
    reads = _reads(row)
    if not reads:
        return None
    rules = [silent.rule(f, e) for f, e in reads]
    if any(r is None for r in rules):
        return None
    named = [r for r in rules if r != DeadRule.WORLD_BODY]
    return named[0] if named else DeadRule.WORLD_BODY


def rollout_resets(stats: RolloutStats) -> int:
    """How many ``reset()`` observations a rollout's statistics include: the first, and one after
    every episode that ended before the rollout's last step."""
    ended = len(stats.episode_lengths)
    last_ended = ended > 0 and sum(stats.episode_lengths) == stats.steps
    return 1 + ended - (1 if last_ended else 0)


def _refuted(row: ObsRow, rule: DeadRule, steps: int, resets: int) -> ObsRow:
    """A row a rule called dead that varied along the rollout: never dead."""
    where = f"along the {steps}-step rollout ({resets} resets)"
    if rule == DeadRule.CONSTANT:
        note = (
            f"the probes found nothing that moves it, but it varied {where}: what sets it "
            "(at reset, most likely) is not known"
        )
        return unattributed(row.index, note, key=row.key)
    note = (
        f"the model keeps what it reads at zero ({rule}), but it varied {where} (the env "
        "changes the model, xfrc_applied or MjData at run time)"
    )
    return dataclasses.replace(row, dead=False, dead_rule=None, idle=False, note=note)


def decide(
    rows: Sequence[ObsRow],
    model: mujoco.MjModel,
    data: mujoco.MjData,
    stats: RolloutStats | None = None,
) -> Liveness:
    """Decide ``dead`` (with its `DeadRule`) and ``idle`` for every row of a verified layout.

    Args:
        rows: the layout, in the flattened observation's order.
        model: the env's ``MjModel``.
        data: its ``MjData``, in the state the layout was probed in (read: ``xfrc_applied``).
        stats: the seeded random rollout's statistics (``min``/``max`` per flat index over every
            reset and step observation); None: no rollout, so dead rules are not held against
            one and nothing is idle.

    Returns:
        `Liveness`. The proofs read the model only (no stepping): they cost milliseconds.

    Raises:
        ValueError: ``stats`` covers another number of indices than ``rows``.
    """
    if stats is not None and len(stats.min) != len(rows):
        raise ValueError(
            f"stats: covers {len(stats.min)} observation indices, the layout has {len(rows)}"
        )
    silent = silent_elements(model, data)
    steps = None if stats is None else int(stats.steps)
    resets = None if stats is None else rollout_resets(stats)
    out = []
    for i, row in enumerate(rows):
        rule = DeadRule.CONSTANT if row.transform == Transform.CONSTANT else None
        rule = rule or element_rule(row, silent)
        still = stats is not None and bool(stats.min[i] == stats.max[i])
        if rule is not None and stats is not None and not still:
            assert steps is not None and resets is not None
            out.append(_refuted(row, rule, steps, resets))
            continue
        dead = rule is not None
        out.append(dataclasses.replace(row, dead=dead, dead_rule=rule, idle=still and not dead))
    return Liveness(
        rows=tuple(out),
        dead=sum(r.dead for r in out),
        idle=sum(r.idle for r in out),
        steps=steps,
        resets=resets,
    )
