"""Plain, frozen data passed between the introspection layer and the renderers.

Only the introspection modules (``model``, ``observation``, ``action``, ``reward``, ``rollout``)
touch ``mujoco.MjModel``/``MjData``; they return these dataclasses. Renderers (terminal, Markdown,
JSON, site) take them and never import mujoco. ``to_jsonable`` turns any of them into plain JSON
data and ``from_jsonable`` reads it back (`mjinspect.introspect.codec`, re-exported here).
Together the dataclasses are one schema, describe's JSON: ``mjinspect schema describe`` is
generated from them, so they stay in one module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from mjinspect.introspect.codec import from_jsonable, to_jsonable

__all__ = [
    "ActionBase",
    "ActionEffect",
    "ActionReport",
    "ActionRow",
    "ActionVerification",
    "Actuator",
    "Body",
    "CatalogRow",
    "ContactRule",
    "DeadRule",
    "Derivation",
    "EnvReport",
    "EpisodeLimit",
    "Equality",
    "Geom",
    "GoalForm",
    "GoalKind",
    "GoalReward",
    "GoalShape",
    "InfoFit",
    "InfoValue",
    "Joint",
    "Minus",
    "ModelCounts",
    "ModelReport",
    "ObsKeyReport",
    "ObsRow",
    "ObservationReport",
    "Options",
    "RewardKind",
    "RewardReport",
    "RewardTerm",
    "RolloutStats",
    "Sensor",
    "Site",
    "SumCheck",
    "Target",
    "Tendon",
    "TendonElement",
    "Term",
    "TermStats",
    "Termination",
    "Verification",
    "WeightedSum",
    "from_jsonable",
    "to_jsonable",
]

# --------------------------------------------------------------------------- model


@dataclass(frozen=True)
class Geom:
    id: int
    label: str
    named: bool
    type: str  # plane, hfield, sphere, capsule, ellipsoid, cylinder, box, mesh, sdf
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    material: str | None
    mesh: str | None
    contype: int
    conaffinity: int


@dataclass(frozen=True)
class Site:
    id: int
    label: str
    named: bool
    pos: tuple[float, float, float]


@dataclass(frozen=True)
class Body:
    id: int
    label: str
    named: bool
    parent: int  # -1 for the world body
    depth: int
    mass: float  # kg
    inertia: tuple[float, float, float]  # principal moments, kg·m²
    pos: tuple[float, float, float]  # in the parent frame, m
    joints: tuple[int, ...]
    geoms: tuple[Geom, ...]
    sites: tuple[Site, ...]
    children: tuple[int, ...]


@dataclass(frozen=True)
class Joint:
    id: int
    label: str
    named: bool
    type: str  # free, ball, slide, hinge
    body: int
    body_label: str
    qpos_adr: int
    qpos_width: int
    dof_adr: int
    dof_width: int
    limited: bool
    # native unit: rad (hinge, ball) or m (slide); None if unlimited
    range: tuple[float, float] | None
    range_deg: tuple[float, float] | None  # hinge/ball only
    damping: tuple[float, ...]  # per dof
    armature: tuple[float, ...]
    frictionloss: tuple[float, ...]
    stiffness: float
    unit: str  # of its qpos: rad, m, or "m / unitless (quaternion)"


@dataclass(frozen=True)
class Actuator:
    index: int  # actuator id (= action index before mujoco 4, where one actuator = one control)
    label: str
    named: bool
    ctrl_adr: int  # its first control, MjData.ctrl[ctrl_adr]: action index of a MujocoEnv
    ctrl_num: int  # its controls (mujoco 4: 3 or 4 for an orientation servo, 3 for a pid …)
    ctrl_inputs: tuple[str, ...]  # their names when several (expmap_x …, pos/vel/ff); () for one
    trntype: str  # joint, jointinparent, slidercrank, tendon, site, body
    target_type: str  # joint, tendon, site, body
    target: str
    target_id: int
    target_qpos_adr: int | None  # joints only
    target_dof_adr: int | None  # joints only
    gear: tuple[float, ...]  # the full 6-vector (of its first force output on mujoco 4)
    dyntype: str
    gaintype: str
    biastype: str
    gain: float  # gainprm[0]
    ctrllimited: bool
    ctrlrange: tuple[float, float] | None
    forcelimited: bool
    forcerange: tuple[float, float] | None
    # gear[0] × gain × ctrlrange, clipped by forcerange; None when the force depends on state
    # (a bias term or a non-fixed gain) or the control is unlimited.
    generalized_force_range: tuple[float, float] | None
    force_unit: str  # of the generalized force: N·m, N, or "-" when unknown


@dataclass(frozen=True)
class TendonElement:
    type: str  # site, geom, pulley, joint
    target: str
    coef: float | None  # joints of a fixed tendon; pulley divisor


@dataclass(frozen=True)
class Tendon:
    id: int
    label: str
    named: bool
    kind: str  # fixed or spatial
    limited: bool
    range: tuple[float, float] | None
    stiffness: float
    damping: float
    path: tuple[TendonElement, ...]


@dataclass(frozen=True)
class Sensor:
    id: int
    label: str
    named: bool
    type: str  # MuJoCo's name without mjSENS_, lower case: accelerometer, jointpos, …
    object_type: str
    object: str
    dim: int
    adr: int  # into sensordata
    noise: float
    cutoff: float


@dataclass(frozen=True)
class Equality:
    id: int
    label: str
    named: bool
    type: str  # connect, weld, joint, tendon, flex, distance
    object_type: str
    obj1: str
    obj2: str
    active: bool


@dataclass(frozen=True)
class ContactRule:
    kind: str  # pair or exclude
    label: str
    first: str
    second: str


@dataclass(frozen=True)
class EpisodeLimit:
    """One episode step limit a layer of the env imposes (`mjinspect.introspect.limits`).

    ``source`` is the attribute it was read from (module, class, attribute; a time limit with
    the control timestep it is divided by); ``confirmed`` when setting it alone to a few steps
    ended the next episode there, truncated; ``ended_there`` and ``longer`` count the describe
    rollout's episodes that lasted exactly ``steps`` and more (None: no rollout).
    """

    source: str
    steps: int
    confirmed: bool
    ended_there: int | None = None
    longer: int | None = None


@dataclass(frozen=True)
class Options:
    timestep: float
    integrator: str
    gravity: tuple[float, float, float]
    solver: str
    iterations: int
    tolerance: float
    cone: str
    jacobian: str
    wind: tuple[float, float, float]
    density: float
    viscosity: float
    # only for an env:
    frame_skip: int | None
    dt: float | None  # timestep × frame_skip
    # the limit episodes run into (mjinspect.introspect.limits.effective_steps of episode_limits)
    max_episode_steps: int | None
    # absent from reports stored before it was read ("later": the schema does not require it)
    episode_limits: tuple[EpisodeLimit, ...] = field(default=(), metadata={"later": True})


@dataclass(frozen=True)
class ModelCounts:
    nbody: int
    njnt: int
    nq: int
    nv: int
    nu: int
    ngeom: int
    nsite: int
    ntendon: int
    nsensor: int
    nsensordata: int
    neq: int
    nkey: int
    nmesh: int


@dataclass(frozen=True)
class ModelReport:
    counts: ModelCounts
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    actuators: tuple[Actuator, ...]
    # True when the actuator of ctrl i drives a joint of lower qpos address than that of ctrl
    # i-1 (Ant's does): the action order of a model file; an env's is ActionReport.order_differs
    action_order_differs: bool
    action_order_note: str | None
    tendons: tuple[Tendon, ...]
    sensors: tuple[Sensor, ...]
    equalities: tuple[Equality, ...]
    contacts: tuple[ContactRule, ...]
    options: Options


# --------------------------------------------------------------------------- observation


@dataclass(frozen=True)
class Minus:
    """The subtrahend of a ``difference`` row: obs = field[element] - minus.field[minus.element]."""

    field: str
    element: int
    entity: str


@dataclass(frozen=True)
class Term:
    """One addend of a ``linear`` row: ``weight · MjData.<field>[element]``."""

    field: str
    element: int
    entity: str | None
    component: str | None
    weight: float


class Transform(StrEnum):
    """How an observation index is made from what it reads (`ObsRow.transform`).

    From an ``MjData`` element ``x`` (``field``/``element``): ``identity`` (``x``), ``sin``,
    ``cos``, ``log1p``, ``arcsinh`` (of ``x``), ``clip`` (``clip(x, *clip)``), ``scale``
    (``scale·x``), ``offset`` (``x + offset``), ``affine`` (``scale·x + offset``),
    ``difference`` (``x − minus``, times ``scale`` when given), ``indicator`` (1 if ``x >
    threshold`` else 0, scaled and offset when given). From several: ``linear`` (``offset + Σ
    terms``), ``derived`` (``scale`` times a quantity MuJoCo derives, ``derivation``, less
    ``derivation_minus``). From no ``MjData`` element: ``attribute`` (an env attribute,
    ``source``), ``previous`` (the previous step's value of index ``source``), ``constant``
    (``offset``). ``unattributed``: nothing explains it (never guessed; ``note`` says why).
    """

    IDENTITY = "identity"
    SIN = "sin"
    COS = "cos"
    LOG1P = "log1p"
    ARCSINH = "arcsinh"
    CLIP = "clip"
    SCALE = "scale"
    OFFSET = "offset"
    AFFINE = "affine"
    DIFFERENCE = "difference"
    INDICATOR = "indicator"
    LINEAR = "linear"
    DERIVED = "derived"
    ATTRIBUTE = "attribute"
    PREVIOUS = "previous"
    CONSTANT = "constant"
    UNATTRIBUTED = "unattributed"


class DeadRule(StrEnum):
    """The rule that proved an observation index constant by construction (`ObsRow.dead_rule`;
    decided by `mjinspect.introspect.observation.liveness`).

    ``constant``: no ``MjData`` element and no env attribute moves it (padding is one), and it
    stayed constant over every reset and step of the rollout. ``world_body``: it reads only
    ``cfrc_ext``, ``cvel`` or ``cinert`` of the world body, which MuJoCo keeps at zero.
    ``untouchable_body``: it reads only ``cfrc_ext`` of bodies no contact, connect or weld
    equality and ``xfrc_applied`` can reach. ``unactuated_dof``: it reads only ``qfrc_actuator``
    of dofs no actuator (nor actuator gravity compensation) reaches.
    """

    CONSTANT = "constant"
    WORLD_BODY = "world_body"
    UNTOUCHABLE_BODY = "untouchable_body"
    UNACTUATED_DOF = "unactuated_dof"


class DerivationKind(StrEnum):
    """Which quantity MuJoCo derives a `Derivation` is (see there)."""

    VELOCITY = "velocity"
    EULER = "euler"
    QUATERNION = "quaternion"
    RELATIVE = "relative"
    DISTANCE = "distance"


@dataclass(frozen=True)
class Derivation:
    """A quantity MuJoCo derives from ``MjData`` for an entity (``obj_type`` body, site or geom):
    ``velocity`` (its Jacobian times ``qvel``, world frame; component 0–2 angular, 3–5 linear),
    ``euler`` (Euler angles of its rotation matrix in the Tait–Bryan convention ``axes``),
    ``quaternion`` (of its rotation matrix, component order ``axes``: xyzw as scipy, wxyz as
    MuJoCo),
    ``relative`` (its position minus the ``ref`` entity's, in the ``ref`` entity's frame) or
    ``distance`` (to the ``ref`` entity)."""

    kind: DerivationKind
    obj_type: str
    obj: int
    label: str
    component: int
    ref_type: str | None = None
    ref: int | None = None
    ref_label: str | None = None
    axes: str | None = None


@dataclass(frozen=True)
class ObsRow:
    """Where one observation index comes from.

    ``field``/``element`` name the flat element of ``MjData.<field>`` that feeds it;
    ``transform`` (a `Transform`) says how the index is made from it, or from what else
    (an env attribute, the previous step, a constant); an ``unattributed`` row has ``field``,
    ``element``, ``entity`` … None: never guessed, and ``note`` says why. ``key`` is the
    ``Dict`` observation's key (None for a ``Box``), and ``index`` counts within that key.
    ``noise`` is the largest deviation between the env's observation and the rebuilt value for
    an observation that adds noise at every call. ``step_clip`` and ``step_noise`` are what
    ``step()`` does to the observer's value before returning it (a clip to ``[lo, hi]``, noise
    of that largest size), found by `mjinspect.introspect.observation.steppath`.
    """

    index: int
    field: str | None
    element: int | None
    entity: str | None
    entity_type: str | None  # joint, body, site, tendon, actuator, sensor
    component: str | None  # x, qw, torque_x, lin_z, angle, I_xx, …
    transform: Transform
    unit: str
    dead: bool
    clip: tuple[float, float] | None = None
    minus: Minus | None = None
    scale: float | None = None
    key: str | None = None
    offset: float | None = None
    terms: tuple[Term, ...] | None = None
    source: str | None = None
    noise: float | None = None
    note: str | None = None
    threshold: float | None = None  # indicator rows: obs = 1 if field[element] > threshold else 0
    derivation: Derivation | None = None  # derived rows: obs = scale · (derivation − minus)
    derivation_minus: Derivation | None = None
    dead_rule: DeadRule | None = None  # the rule that proved ``dead`` (None when not dead)
    idle: bool = False  # not dead, yet constant over the whole rollout (reset() and step())
    step_clip: tuple[float, float] | None = None  # step() clips what the observer returns
    step_noise: float | None = None  # step() adds noise of this largest size to it


@dataclass(frozen=True)
class Verification:
    states: int
    max_abs_error: float
    ok: bool


@dataclass(frozen=True)
class ObsKeyReport:
    """One key of a ``Dict`` observation (``name`` None for a ``Box``): where its indices sit in
    the flattened observation, and how the env's values relate to the space's bounds."""

    name: str | None
    offset: int
    size: int
    verification: Verification
    unattributed: int
    outside_bounds: int  # indices whose rollout values left the space's bounds


@dataclass(frozen=True)
class ObservationReport:
    size: int
    rows: tuple[ObsRow, ...]
    verification: Verification
    unattributed: int
    dead: int
    keys: tuple[ObsKeyReport, ...] = ()
    observer: str | None = None  # how the observation was read, e.g. env.unwrapped._get_obs()
    not_probed: tuple[str, ...] = ()  # MjData fields the env raised on when probed, with why
    notes: tuple[str, ...] = ()  # e.g. the returned dict's key order differs from the space's
    idle: int = 0  # indices not proved dead that stayed constant over the rollout
    idle_steps: int | None = None  # the rollout that decided idle: its steps (None: no rollout)
    idle_resets: int | None = None  # and its resets (the first one included)


# --------------------------------------------------------------------------- action


@dataclass(frozen=True)
class ActionBase:
    """The current ``MjData`` value an action effect starts from (a delta on the state): the
    entry itself (Meta-World's ``mocap_pos += 0.01·a``), or another value (Fetch's mocap follows
    ``xpos`` of the body welded to it, its gripper controls ``qpos`` of the finger joints)."""

    field: str  # qpos, xpos, xquat, site_xpos, or the effect's own field
    element: int  # flat, row-major index into MjData.<field>
    entity: str | None
    entity_type: str | None
    component: str | None


@dataclass(frozen=True)
class ActionEffect:
    """One ``MjData`` entry an action index moves, found by probing ``env.step``.

    When the step first calls MuJoCo, ``MjData.<field>[element]`` = clip(base + offset +
    scale·a, clip), where ``base`` is the current value named by `ActionBase` (0 when None) and
    ``a`` the action entry; other indices in ``shared_with`` add their own scale·a.
    """

    field: str  # ctrl, mocap_pos, mocap_quat, qfrc_applied, xfrc_applied
    element: int  # flat, row-major index into MjData.<field>
    entity: str | None  # the actuator (ctrl), the mocap body, the joint of a dof, the body
    entity_type: str | None  # actuator, body, joint
    component: str | None  # x, qw, force_x …; for ctrl the control of a multi-control actuator
    unit: str
    scale: float  # d entry / d action (0 for an entry the step sets whatever the action)
    offset: float
    base: ActionBase | None = None
    # True when the offset changes with the state and no MjData value explains it; ``offset``
    # is then its value in the seeded reset state
    offset_varies: bool = False
    clip: tuple[float, float] | None = None  # bounds the entry saturated at (±inf: none seen)
    shared_with: tuple[int, ...] = ()  # other action indices that move this entry too
    # for ctrl: what the actuator drives, and its full gear
    target_type: str | None = None  # joint, tendon, site, body
    target: str | None = None
    gear: tuple[float, ...] | None = None


@dataclass(frozen=True)
class ActionRow:
    """What action index ``index`` does, probed: the entries it moves, and the actuator behind
    it when it moves exactly one control (None fields otherwise).

    ``mapping``: ``ctrl`` (written to ``ctrl[index]`` unchanged, as Gymnasium's MujocoEnv does),
    ``affine`` (offset + scale·a), ``delta`` (added to a current ``MjData`` value), ``state``
    (added to an offset that changes with the env's state, not an ``MjData`` value), ``mixed``,
    ``none`` (moves nothing), ``nonlinear`` (moves ``unexplained`` entries in a way no fit
    explains) or ``unprobed`` (see the report's ``note``).
    """

    index: int
    low: float  # action space bounds
    high: float
    mapping: str
    effects: tuple[ActionEffect, ...]
    unexplained: tuple[str, ...]  # entries it moves that no fit explains, e.g. "ctrl[3]"
    actuator: str | None
    actuator_named: bool
    control: str | None  # which control of a multi-control actuator (expmap_x, pos, …)
    target_type: str | None
    target: str | None
    qpos_adr: int | None
    dof_adr: int | None
    gear: tuple[float, ...] | None  # the actuator's full gear (a site's 6-vector)
    ctrlrange: tuple[float, float] | None
    generalized_force_range: tuple[float, float] | None
    force_unit: str | None


@dataclass(frozen=True)
class ActionVerification:
    """The probed layout rebuilding every written entry on spread action vectors."""

    vectors: int  # (state, action vector) pairs
    max_abs_error: float
    ok: bool
    failed: tuple[str, ...] = ()  # entries it did not rebuild, e.g. "ctrl[3]"


@dataclass(frozen=True)
class ActionReport:
    size: int
    rows: tuple[ActionRow, ...]
    # the joints that indices driving one joint's actuator alone drive are out of qpos order
    # (mjinspect.introspect.action.order: from these rows, never from the ctrl order)
    order_differs: bool
    order_note: str | None
    # every index i is written to ctrl[i] unchanged, verified (Gymnasium's MujocoEnv)
    identity: bool = False
    probes: int = 0  # env.step calls made (each stopped before the physics advances)
    verification: ActionVerification | None = None
    # entries the step sets whatever the action (Meta-World's mocap_quat = (1, 0, 1, 0))
    set_each_step: tuple[ActionEffect, ...] = ()
    note: str | None = None  # what could not be probed, and why


# --------------------------------------------------------------------------- reward, stats


@dataclass(frozen=True)
class TermStats:
    mean: float
    std: float
    min: float
    max: float


@dataclass(frozen=True)
class RewardTerm:
    key: str  # the info key, e.g. reward_forward
    weight_kwarg: str | None  # the constructor kwarg that weights it, if one can be tied to it
    weight: float | None
    stats: TermStats


@dataclass(frozen=True)
class SumCheck:
    steps: int
    terms: tuple[str, ...]  # the info keys that are summed
    max_abs_residual: float  # max |reward - sum(terms) - constant|
    # the residual's mean: a constant offset the info does not report (HumanoidStandup: +1)
    constant: float
    ok: bool
    # every reward-like scalar info key the env reports (the keys the decomposition chose from)
    candidates: tuple[str, ...] = ()
    # info key -> the summed term it equals at every step (Ant-v4: forward_reward, x_velocity)
    aliases: dict[str, str] = field(default_factory=dict)
    # one plain sentence on what was found: a constant, duplicates, or why it does not sum
    note: str | None = None


@dataclass(frozen=True)
class Termination:
    terminate_when_unhealthy: bool | None
    healthy_ranges: dict[str, Any]  # kwarg name -> value, e.g. healthy_z_range
    max_episode_steps: int | None
    reset_noise_scale: float | None
    episodes: int
    early_termination_fraction: float  # of random-policy episodes


@dataclass(frozen=True)
class InfoValue:
    """A real scalar ``info`` value and its per-step statistics over the rollout."""

    key: str
    stats: TermStats


@dataclass(frozen=True)
class WeightedSum:
    """``reward = Σ weights[i] · info[keys[i]] + constant``, as fitted over the rollout."""

    keys: tuple[str, ...]
    weights: tuple[float, ...]
    constant: float
    max_abs_residual: float


@dataclass(frozen=True)
class InfoFit:
    """Which weighted sums of the scalar ``info`` values (plus a constant) equal the reward.

    Fitted by least squares over every subset of ``keys``, smallest first: ``fits`` are the
    smallest subsets whose sum equals the reward at every step (best first: no constant, unit
    weights, info order); ``closest`` is the fit over all of them when none does.
    """

    keys: tuple[str, ...]  # the keys fitted: non-constant, one of each set of equal columns
    ok: bool
    fits: tuple[WeightedSum, ...]
    closest: WeightedSum | None
    duplicates: dict[str, str] = field(default_factory=dict)  # key -> the fitted key it equals
    constants: dict[str, float] = field(default_factory=dict)  # keys constant over the rollout


class RewardKind(StrEnum):
    """How a reward is explained (`RewardReport.kind`)."""

    TERMS = "terms"  # info terms that sum to it (or, reported as such, fail to)
    GOAL = "goal"  # a goal-conditioned compute_reward(achieved_goal, desired_goal, info)
    INFO = "info"  # info values, not terms, of which some weighted sum equals it
    NONE = "none"  # info reports nothing the reward is made of


class GoalKind(StrEnum):
    """How ``compute_reward`` depends on one goal's distance (`GoalShape.kind`)."""

    SPARSE = "sparse"
    DENSE = "dense"
    CONSTANT = "constant"
    UNKNOWN = "unknown"


class GoalForm(StrEnum):
    """The form of a dense goal reward in the distance ``d`` (`GoalShape.form`)."""

    NEGATIVE_DISTANCE = "negative_distance"  # −scale·d
    EXP_NEGATIVE_DISTANCE = "exp_negative_distance"  # exp(−scale·d)
    DISTANCE_FUNCTION = "distance_function"  # another function of d alone
    OTHER = "other"  # depends on more than d


@dataclass(frozen=True)
class GoalShape:
    """How ``compute_reward`` depends on the distance ``d = ‖achieved − desired‖`` of one goal,
    found by calling it with goals at controlled distances along several directions.

    ``kind`` is ``sparse`` (two values: ``reached`` within ``threshold``, else
    ``not_reached``), ``dense`` (``form`` ``negative_distance``: ``−scale·d``;
    ``exp_negative_distance``: ``exp(−scale·d)``; ``distance_function``: some other function of
    ``d`` alone, see ``samples``; ``other``: it depends on more than ``d``), ``constant`` (the
    goal does not change it) or ``unknown`` (values that fit none of these).
    """

    key: str | None  # the goal's key under achieved_goal/desired_goal; None for an array goal
    size: int
    kind: GoalKind
    form: GoalForm | None = None
    scale: float | None = None
    threshold: float | None = None  # sparse, the same along every probed direction
    inclusive: bool | None = None  # reached at d == threshold (d ≤ t) or not (d < t)
    # sparse: the reward with the goal reached and not; for one key of a Dict goal, with that
    # key reached (or not) and every other key away from its goal
    reached: float | None = None
    not_reached: float | None = None
    # sparse whose switch is not at one distance: the switch along each goal axis (None: none)
    per_axis: tuple[float | None, ...] = ()
    samples: tuple[tuple[float, float], ...] = ()  # (d, reward) along the first axis


@dataclass(frozen=True)
class GoalReward:
    """A goal-conditioned reward, ``compute_reward(achieved_goal, desired_goal, info)``."""

    function: str  # how it was called, e.g. env.unwrapped.compute_reward(achieved_goal, …)
    parts: tuple[GoalShape, ...]  # one for an array goal, one per key of a Dict goal
    # Dict goals: the reward with every key far from its goal, and whether reaching all keys at
    # once gives unreached + Σ (reached − unreached)
    unreached: float | None
    additive: bool | None
    steps: int  # rollout steps at which compute_reward was compared with the env's reward
    mismatches: int
    max_abs_residual: float
    ok: bool
    note: str


@dataclass(frozen=True)
class RewardReport:
    terms: tuple[RewardTerm, ...]
    weights: dict[str, Any]  # every weight-like constructor kwarg and its value
    sum_check: SumCheck
    termination: Termination
    reward_stats: TermStats
    source: dict[str, str]  # "_get_obs", "step", "_get_rew", … -> source text
    kind: RewardKind = RewardKind.TERMS
    summary: str = ""  # one plain sentence on what the reward is
    goal: GoalReward | None = None
    info_values: tuple[InfoValue, ...] = ()  # kind info or none: every real scalar info value
    info_fit: InfoFit | None = None
    info_keys: tuple[str, ...] = ()  # every key of the first step's info, scalar or not
    # a per-step range the env's family declares (dm_control's suite: [0, 1]) and who declares it
    declared_range: tuple[float, float] | None = None
    declared_by: str | None = None
    not_computed: tuple[str, ...] = ()  # what could not be computed, and the env's exception


@dataclass(frozen=True)
class RolloutStats:
    """Per observation index statistics over ``steps`` seeded random-policy steps.

    Indices are flat: a ``Dict`` observation is flattened in its space's key order, and then
    ``key[i]``/``key_index[i]`` name the key of flat index ``i`` and its index within that key
    (both empty for a ``Box`` observation).
    """

    steps: int
    seed: int
    mean: tuple[float, ...]
    std: tuple[float, ...]
    min: tuple[float, ...]
    max: tuple[float, ...]
    episode_lengths: tuple[int, ...]
    episode_returns: tuple[float, ...]
    steps_per_second: float
    key: tuple[str, ...] = ()
    key_index: tuple[int, ...] = ()
    stopped: str | None = None  # why the rollout made fewer than the steps asked (the env raised)


# --------------------------------------------------------------------------- the whole report


@dataclass(frozen=True)
class Target:
    kind: str  # env or file
    id: str  # env id or path
    kwargs: dict[str, Any] = field(default_factory=dict)
    entry_point: str | None = None
    # MuJoCo's own warnings while compiling the model (e.g. deprecated attributes)
    warnings: tuple[str, ...] = ()
    # where the env keeps its MjModel (``env.unwrapped.point_env.model`` …), for env targets
    physics: str | None = None
    # MuJoCo steps one env.step makes, counted on a real step (frame skip, substeps, n_sub_steps)
    substeps: int | None = None


@dataclass(frozen=True)
class EnvReport:
    target: Target
    versions: dict[str, str]
    model: ModelReport
    observation: ObservationReport | None = None
    action: ActionReport | None = None
    reward: RewardReport | None = None
    stats: RolloutStats | None = None
    # the env constructor's keyword arguments and the values in use (an env only)
    constructor: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class CatalogRow:
    """One registered MuJoCo env id (or one task of it), as ``mjinspect list`` shows it."""

    id: str
    buildable: bool
    reason: str | None  # why it does not build (needs mujoco-py, another MuJoCo version …)
    obs_dim: int | None  # flattened: a Dict observation's keys together (``obs_keys``)
    action_dim: int | None
    nbody: int | None
    njnt: int | None
    nu: int | None
    dt: float | None
    max_episode_steps: int | None
    entry_point: str | None
    kwargs: dict[str, Any] = field(default_factory=dict)  # one task's: env_name of Meta-World/MT1
    family: str | None = None  # its family's title (``families.toml``), if it has one
    flags: str = ""  # what ``describe`` needs besides the id: ``--import …``, ``--kw …``
    obs_keys: dict[str, int] | None = None  # a Dict observation's leaves and their sizes
