"""Action index → the ``MjData`` entries it moves, found by stepping the env; the actuator behind.

Gymnasium's ``MujocoEnv`` writes ``action[i]`` to ``data.ctrl[i]``; other envs do not. Adroit
writes ``act_mean + a·act_rng``, Fetch and Meta-World move a mocap body by a scaled delta
(Meta-World clips the new position to bounds) and drive two gripper actuators from one index.
Nothing is typed in per env or class. Each probe puts the env's ``MjData`` in a chosen state and
calls ``env.step(action)`` under `mjinspect.introspect.physics.intercept_step`; at the step's first
MuJoCo step call on that ``MjData`` the hook reads ``ctrl``, ``mocap_pos``, ``mocap_quat``,
``qfrc_applied`` and ``xfrc_applied`` and stops the step before the physics advances; the state
is then put back (`mjinspect.introspect.state.restore` of the integration state).

The probes, all from the seeded reset state unless said:

- first whole action vectors, from the reset state and others: an env that writes ``action[i]``
  to ``ctrl[i]`` unchanged and nothing else (Gymnasium's ``MujocoEnv``) is done after a few
  (`_one_to_one`); any other goes on to
- the midpoint of the bounds, and each index alone over a grid that includes its bounds (a finer
  one where it does not fit): every entry an index moves is fitted as ``offset + scale·a``,
  clipped where it saturates;
- the midpoint action from a state whose written entries are shifted (an entry that is a delta
  on its current value follows the shift), and from two states with other joint positions and
  velocities (an offset that follows a ``qpos``, ``xpos``, ``xquat`` or ``site_xpos`` value is a
  delta on that value: Fetch's mocap starts from the gripper body welded to it, its gripper
  controls from the finger joints' ``qpos``); the related values (the actuator's joint, the
  bodies a mocap is welded to) are tried first;
- for an entry that is a delta on itself, the same from far values of it: a new value clipped to
  bounds (Meta-World's mocap box) shows the bounds;
- the layout so fitted rebuilding every entry on spread action vectors, from two states;
- last, one real step and the midpoint action again: an offset that moved where no ``MjData``
  value says (Franka Kitchen starts from its own last, noisy, reading of ``qpos``) is said to
  vary with the env's state.

The env is reset with the seed before and after probing: a step, even stopped, can change the
env's own Python state (a step counter, a passive checker's flag). Any exception the env raises
is caught; the report then says what could not be probed, and the rows say ``unprobed``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from mjinspect.introspect.model import control_actuators
from mjinspect.introspect.observation.fields import Field, Semantics
from mjinspect.introspect.physics import Physics, find_physics, intercept_step
from mjinspect.introspect.report import (
    ActionBase,
    ActionEffect,
    ActionReport,
    ActionRow,
    ActionVerification,
    Actuator,
    ModelReport,
)
from mjinspect.introspect.state import restore, save

__all__ = ["action_report"]

# The MjData entries an env's step may write for an action, and the values a delta may start from.
_WRITTEN = ("ctrl", "mocap_pos", "mocap_quat", "qfrc_applied", "xfrc_applied")
_BASES = ("qpos", "xpos", "xquat", "site_xpos")
_SHAPES = {
    "ctrl": ("nu", 1),
    "mocap_pos": ("nmocap", 3),
    "mocap_quat": ("nmocap", 4),
    "qfrc_applied": ("nv", 1),
    "xfrc_applied": ("nbody", 6),
    "qpos": ("nq", 1),
    "xpos": ("nbody", 3),
    "xquat": ("nbody", 4),
    "site_xpos": ("nsite", 3),
}
_GRID, _FINE = 5, 17  # probe values per index, first and where the first does not fit
_RANDOM_VECTORS = 4  # spread action vectors for the check, besides all-low and all-high
_FAR = 1e3  # a far value of a delta entry, to find the bounds its new value is clipped to
# Relative tolerance of a fit: float32 actions (Meta-World scales them in float32) round at 6e-8.
_RTOL = 1e-6


class _Stop(BaseException):
    """Raised by the step hook to stop ``env.step`` before the physics advances (a
    ``BaseException``, so that an env's ``except Exception`` does not swallow it)."""


class _ProbeError(Exception):
    """Probing cannot go on; the message says why, for the report."""


@dataclass(frozen=True)
class _Layout:
    """Where each probed ``MjData`` field sits in one concatenated vector."""

    fields: tuple[Field, ...]
    starts: tuple[int, ...]
    size: int

    @classmethod
    def of(cls, model: mujoco.MjModel, names: Sequence[str]) -> _Layout:
        fields, starts, start = [], [], 0
        for name in names:
            size, width = _SHAPES[name]
            count = int(getattr(model, size, 0))
            if count:
                fields.append(Field(name, size, width, count))
                starts.append(start)
                start += count * width
        return cls(tuple(fields), tuple(starts), start)

    def read(self, data: mujoco.MjData) -> np.ndarray:
        if not self.fields:
            return np.zeros(0)
        return np.concatenate([getattr(data, f.name).reshape(-1) for f in self.fields])

    def write(self, data: mujoco.MjData, values: np.ndarray) -> None:
        for f, start in zip(self.fields, self.starts, strict=True):
            getattr(data, f.name).reshape(-1)[:] = values[start : start + f.count * f.width]

    def locate(self, k: int) -> tuple[Field, int]:
        """The field and flat element of entry ``k``."""
        for f, start in zip(self.fields, self.starts, strict=True):
            if start <= k < start + f.count * f.width:
                return f, k - start
        raise IndexError(k)


@dataclass(frozen=True)
class _Probe:
    """One stopped step: the written entries before it and at its first MuJoCo call, and the
    values a delta may start from (``_BASES``) before it."""

    before: np.ndarray
    after: np.ndarray
    bases: np.ndarray


class _Prober:
    """Steps ``env`` from chosen states, stopping each step at its first MuJoCo call."""

    def __init__(self, env: gym.Env, physics: Physics) -> None:
        self.env, self.model, self.data = env, physics.model, physics.data
        self.written = _Layout.of(self.model, _WRITTEN)
        self.bases = _Layout.of(self.model, _BASES)
        self.saved = save(self.model, self.data, whole=False)
        space = env.action_space
        self.dtype, self.shape = space.dtype, space.shape
        self.count = 0
        self._armed = False
        self._caught: list[np.ndarray] = []

    def hook(self, name: str, args: tuple, kwargs: dict) -> None:
        data = args[1] if len(args) > 1 else kwargs.get("d")
        if self._armed and data is self.data:
            self._armed = False
            self._caught.append(self.written.read(self.data))
            raise _Stop

    def cast(self, action: np.ndarray) -> np.ndarray:
        """``action`` as the env receives it (its space's dtype), back in float64."""
        return np.asarray(action, dtype=self.dtype).astype(np.float64)

    def probe(
        self, action: np.ndarray, prepare: Callable[[mujoco.MjModel, mujoco.MjData], None] | None
    ) -> _Probe:
        """Step once with ``action`` from the saved state (changed by ``prepare``), stopped.

        Must run inside ``intercept_step(self.hook)``.

        Raises:
            _ProbeError: the step returned without a MuJoCo step call on this ``MjData``.
            Exception: whatever ``env.step`` raised.
        """
        try:
            if prepare is not None:
                prepare(self.model, self.data)
            before, bases = self.written.read(self.data), self.bases.read(self.data)
            self._caught.clear()
            self._armed = True
            self.count += 1
            try:
                self.env.step(np.asarray(action, dtype=self.dtype).reshape(self.shape))
            except _Stop:
                pass
            finally:
                self._armed = False
            if not self._caught:
                raise _ProbeError("env.step returned without calling mj_step on its MjData")
            return _Probe(before, self._caught[0], bases)
        finally:
            restore(self.model, self.data, self.saved)

    def step(self, action: np.ndarray) -> None:
        """One real ``env.step(action)`` from the saved state, not stopped (its state is left
        in ``MjData``)."""
        self.count += 1
        self.env.step(np.asarray(action, dtype=self.dtype).reshape(self.shape))


# --------------------------------------------------------------------------- states


def _shift(prober: _Prober) -> Callable[[mujoco.MjModel, mujoco.MjData], None]:
    """A ``prepare`` shifting every written entry by a distinct amount."""
    k = np.arange(prober.written.size)
    delta = 0.05 + 0.01 * (k % 7)

    def prepare(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        prober.written.write(data, prober.written.read(data) + delta)

    return prepare


def _moved_state(seed: int) -> Callable[[mujoco.MjModel, mujoco.MjData], None]:
    """A ``prepare`` moving every joint (a limited one to a random place well inside its range,
    another by 0.05–0.2) and its velocity, then computing positions with ``mj_forward``: a
    consistent state other than the reset one."""

    def prepare(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        rng = np.random.default_rng(seed)
        for j in range(model.njnt):
            q, kind = int(model.jnt_qposadr[j]), int(model.jnt_type[j])
            if kind == mujoco.mjtJoint.mjJNT_FREE:
                data.qpos[q : q + 3] += rng.uniform(-0.05, 0.05, 3)
                q += 3
            if kind in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
                turn = np.empty(4)
                mujoco.mju_axisAngle2Quat(turn, rng.normal(size=3), rng.uniform(0.05, 0.2))
                mujoco.mju_mulQuat(data.qpos[q : q + 4], data.qpos[q : q + 4].copy(), turn)
            elif model.jnt_limited[j]:  # somewhere well inside its range, not at a limit
                lo, hi = model.jnt_range[j]
                data.qpos[q] = lo + (hi - lo) * rng.uniform(0.2, 0.8)
            else:
                data.qpos[q] += rng.uniform(0.05, 0.2) * rng.choice((-1.0, 1.0))
        data.qvel[:] += rng.uniform(-0.1, 0.1, model.nv)
        mujoco.mj_forward(model, data)

    return prepare


def _far(prober: _Prober, entries: np.ndarray, value: float) -> Callable:
    """A ``prepare`` setting ``entries`` of the written vector to ``value``."""

    def prepare(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        values = prober.written.read(data)
        values[entries] = value
        prober.written.write(data, values)

    return prepare


# --------------------------------------------------------------------------- fitting


def _tol(values: np.ndarray) -> float:
    return _RTOL * max(1.0, float(np.max(np.abs(values))) if values.size else 1.0)


@dataclass(frozen=True)
class _Line:
    """``y = clip(offset + scale·x, clip)``."""

    scale: float
    offset: float
    clip: tuple[float, float] | None = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        y = self.offset + self.scale * x
        return y if self.clip is None else np.clip(y, *self.clip)


def _decimal(value: float) -> float:
    """A float32 value as the decimal float32 prints (``0.05``, not ``0.05000000074505806``):
    Fetch and Meta-World scale float32 actions in float32. Other values are kept exact."""
    if not math.isfinite(value):
        return value
    single = float(np.float32(value))
    if abs(single - value) > 1e-12 * abs(value):  # the fit's own rounding, far below float32's
        return value
    return float(str(np.float32(value))) + 0.0  # + 0.0: no -0.0


def _fit(x: np.ndarray, y: np.ndarray) -> _Line | None:
    """``y = clip(offset + scale·x)`` over the probes ``(K,)``, or None when that does not fit."""
    tol = _tol(y)

    def fits(line: _Line) -> bool:
        return bool(np.all(np.abs(line(x) - y) <= tol))

    line = None
    scale, offset = np.polyfit(x, y, 1)
    if fits(_Line(float(scale), float(offset))):
        line = _Line(float(scale), float(offset))
    else:
        low, high = float(y.min()), float(y.max())
        at_low, at_high = np.abs(y - low) <= tol, np.abs(y - high) <= tol
        inner = ~at_low & ~at_high
        if inner.sum() >= 2:
            scale, offset = np.polyfit(x[inner], y[inner], 1)
            free = scale * x + offset
            lo = low if np.any(at_low & (free < low - tol)) else -math.inf
            hi = high if np.any(at_high & (free > high + tol)) else math.inf
            candidate = _Line(float(scale), float(offset), (lo, hi))
            if scale != 0 and fits(candidate):
                line = candidate
    if line is None:
        return None
    if np.any(x == 0) and (line.clip is None or line.clip[0] < line.offset < line.clip[1]):
        line = _Line(line.scale, float(y[x == 0][0]) + 0.0, line.clip)  # exact, not fitted
    snapped = _Line(_decimal(line.scale), _decimal(line.offset), line.clip)
    return snapped if fits(snapped) else line


@dataclass
class _Entry:
    """What probing found about one written entry."""

    k: int  # index into the written vector
    scales: dict[int, float]  # action index -> scale
    constant: float  # the offset without any base
    clip: tuple[float, float] | None = None
    base: tuple[str, int] | None = None  # ("written", k) itself or (base field, element)
    base_k: int | None = None  # index into the vector of base values (None: itself or none)
    varies: bool = False
    unexplained: bool = False


def _probe_range(low: float, high: float) -> tuple[float, float]:
    """Where to probe an index: its bounds, or ±1 about what bound there is."""
    lo = low if math.isfinite(low) else (high - 2.0 if math.isfinite(high) else -1.0)
    hi = high if math.isfinite(high) else lo + 2.0
    return lo, hi


@dataclass(frozen=True)
class _Found:
    """The probed action layout, before it is named."""

    entries: dict[int, _Entry]  # moved by an action index or set each step
    unexplained: dict[int, tuple[int, ...]]  # action index -> written entries no fit explains
    verification: ActionVerification
    probes: int
    notes: tuple[str, ...]


def _one_to_one(prober: _Prober, ranges: list[tuple[float, float]], seed: int) -> _Found | None:
    """The layout of an env that writes action i to ``ctrl[i]`` unchanged and nothing else, as
    Gymnasium's ``MujocoEnv`` does, checked on a few whole action vectors instead of index by
    index; None when it does not hold (then every index is probed).

    Checked: the midpoint, all-low, all-high and random vectors from the reset state, random
    vectors from a state with every written entry shifted and from one with other joint
    positions, and one after a real step: every index takes five distinct values, its bounds
    among them, so ``ctrl[i] = offset + scale·a[i]`` can only be the identity.
    """
    n = len(ranges)
    ctrl = next((f for f in prober.written.fields if f.name == "ctrl"), None)
    if ctrl is None or n != ctrl.count:
        return None
    rng = np.random.default_rng(seed)
    lows, highs = np.array(ranges).T
    vectors = [(lows + highs) / 2, lows, highs] + [rng.uniform(lows, highs) for _ in range(2)]
    checks = [(prober.cast(v), None) for v in vectors]
    checks += [(prober.cast(rng.uniform(lows, highs)), _shift(prober))]
    checks += [(prober.cast(rng.uniform(lows, highs)), _moved_state(seed + 1))]
    start = prober.written.starts[prober.written.fields.index(ctrl)]
    for action, prepare in checks:
        p = prober.probe(action, prepare)
        expected = p.before.copy()
        expected[start : start + n] = action
        if not np.array_equal(p.after, expected):
            return None
    original = prober.saved  # and after a real step (Franka Kitchen's offsets move there)
    try:
        prober.step(checks[0][0])
        prober.saved = save(prober.model, prober.data, whole=False)
        action = checks[-1][0]
        p = prober.probe(action, None)
    finally:
        prober.saved = original
        restore(prober.model, prober.data, original)
    expected = p.before.copy()
    expected[start : start + n] = action
    if not np.array_equal(p.after, expected):
        return None
    entries = {start + i: _Entry(start + i, {i: 1.0}, 0.0) for i in range(n)}
    verification = ActionVerification(vectors=len(checks) + 1, max_abs_error=0.0, ok=True)
    return _Found(entries, {}, verification, prober.count, ())


def _probe_layout(prober: _Prober, low: np.ndarray, high: np.ndarray, seed: int) -> _Found:
    n = low.size
    ranges = [_probe_range(float(lo), float(hi)) for lo, hi in zip(low, high, strict=True)]
    fast = _one_to_one(prober, ranges, seed)
    if fast is not None:
        return fast
    a0 = prober.cast(np.array([(lo + hi) / 2 for lo, hi in ranges]))
    base = prober.probe(a0, None)
    y0 = base.after

    # each index alone over a grid: which entries it moves, and how
    grids: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for i, (lo, hi) in enumerate(ranges):
        values = prober.cast(np.linspace(lo, hi, _GRID))
        grids[i] = (values, _grid_probe(prober, a0, i, values, y0))
    moved: dict[int, np.ndarray] = {}
    lines: dict[tuple[int, int], _Line] = {}
    unexplained: dict[int, list[int]] = {}
    for i in range(n):
        values, ys = grids[i]
        tol = np.maximum(1.0, np.abs(ys).max(axis=0)) * _RTOL
        moved[i] = np.flatnonzero(np.any(np.abs(ys - y0) > tol, axis=0))
        refined = False
        for k in moved[i]:
            line = _fit(values, ys[:, k])
            if line is None and not refined:
                values = prober.cast(np.linspace(*ranges[i], _FINE))
                ys = _grid_probe(prober, a0, i, values, y0)
                refined = True
                line = _fit(values, ys[:, k])
            if line is None:
                unexplained.setdefault(i, []).append(int(k))
            else:
                lines[(i, int(k))] = line

    entries: dict[int, _Entry] = {}
    for (i, k), line in lines.items():
        entry = entries.setdefault(k, _Entry(k, {}, 0.0))
        entry.scales[i] = line.scale
        if line.clip is not None:
            entry.clip = _tighter(entry.clip, line.clip)
    for k, entry in entries.items():
        i = next(iter(entry.scales))
        others = sum(s * a0[j] for j, s in entry.scales.items() if j != i)
        entry.constant = lines[(i, k)].offset + others
    bad = {k for ks in unexplained.values() for k in ks}
    for k in bad:  # an entry no fit explains for one index is not explained for the others
        dropped = entries.pop(k, None)
        for i in dropped.scales if dropped is not None else ():
            unexplained.setdefault(i, []).append(k)

    # the same midpoint action from other states: what the offsets follow
    states = [prober.probe(a0, _shift(prober)), prober.probe(a0, _moved_state(seed + 1))]
    states.append(prober.probe(a0, _moved_state(seed + 2)))
    probes = [base, *states]
    written = {
        k
        for p in probes
        for k in np.flatnonzero(np.abs(p.after - p.before) > _RTOL * np.maximum(1, np.abs(p.after)))
    }
    for k in sorted(written - set(entries) - bad):
        entries[k] = _Entry(int(k), {}, 0.0)
    for entry in entries.values():
        _explain_offset(entry, probes, a0, prober)

    # far values of the entries that are deltas on themselves: the bounds a new value is clipped to
    selfish = np.array([k for k, e in entries.items() if e.base == ("written", k)], dtype=int)
    if selfish.size:
        for sign in (-1.0, 1.0):
            near = prober.probe(a0, _far(prober, selfish, sign * _FAR))
            far = prober.probe(a0, _far(prober, selfish, 2 * sign * _FAR))
            for k in selfish:
                entry = entries[k]
                free = near.before[k] + _offset_part(entry, a0)
                if abs(near.after[k] - free) <= _tol(np.array([free])):
                    continue
                if abs(near.after[k] - far.after[k]) <= _tol(np.array([near.after[k]])):
                    bound = float(near.after[k])
                    lo, hi = entry.clip or (-math.inf, math.inf)
                    entry.clip = (lo, bound) if sign > 0 else (bound, hi)
                else:
                    entry.unexplained = True

    # the check: every written entry rebuilt on spread action vectors, from two states
    rng = np.random.default_rng(seed)
    lows = np.array([lo for lo, _ in ranges])
    highs = np.array([hi for _, hi in ranges])
    vectors = [lows, highs] + [rng.uniform(lows, highs) for _ in range(_RANDOM_VECTORS)]
    checks = [(prober.cast(v), None) for v in vectors]
    checks += [(prober.cast(rng.uniform(lows, highs)), _moved_state(seed + 3)) for _ in range(2)]
    worst, failed = 0.0, set()
    for action, prepare in checks:
        p = prober.probe(action, prepare)
        predicted, known = _predict(entries, p, action, moved_state=prepare is not None)
        err = np.abs(predicted - p.after)
        tol = _RTOL * np.maximum(1.0, np.abs(p.after))
        worst = max(worst, float(err[known].max()) if known.any() else 0.0)
        failed |= set(np.flatnonzero(known & (err > tol)).tolist())
    for k in failed:
        if k in entries:
            entries[k].unexplained = True
    # last, as it changes the env's own state: an offset the env keeps itself (Franka Kitchen
    # starts from its last noisy observation of qpos) does not follow MjData, so after one real
    # step it is not where the layout says
    notes = []
    try:
        _after_a_real_step(prober, entries, a0)
    except Exception as exc:  # noqa: BLE001 - the env's own step failed
        notes.append(f"one real step, to check the offsets, raised {_one_line(exc)}")
    for k, entry in entries.items():
        if entry.unexplained:
            for i in entry.scales:
                unexplained.setdefault(i, []).append(k)
    verification = ActionVerification(
        vectors=len(checks),
        max_abs_error=worst,
        ok=not failed and not any(e.unexplained for e in entries.values()),
        failed=tuple(_label(prober, k) for k in sorted(failed)),
    )
    return _Found(
        {k: e for k, e in entries.items() if not e.unexplained},
        {i: tuple(sorted(set(ks))) for i, ks in unexplained.items()},
        verification,
        prober.count,
        tuple(notes),
    )


def _after_a_real_step(prober: _Prober, entries: dict[int, _Entry], a0: np.ndarray) -> None:
    """Mark entries whose offset one real ``env.step(a0)`` moves where no MjData value says."""
    original = prober.saved
    try:
        prober.step(a0)
        prober.saved = save(prober.model, prober.data, whole=False)
        p = prober.probe(a0, None)
    finally:
        prober.saved = original
        restore(prober.model, prober.data, original)
    predicted, known = _predict(entries, p, a0, moved_state=True)
    tol = _RTOL * np.maximum(1.0, np.abs(p.after))
    for k, entry in entries.items():
        if known[k] and abs(predicted[k] - p.after[k]) > tol[k]:
            entry.varies = True


def _grid_probe(
    prober: _Prober, a0: np.ndarray, i: int, values: np.ndarray, y0: np.ndarray
) -> np.ndarray:
    """The written entries ``(K x size)`` with index ``i`` at each of ``values``, others at a0."""
    rows = []
    for v in values:
        if v == a0[i]:
            rows.append(y0)
            continue
        action = a0.copy()
        action[i] = v
        rows.append(prober.probe(action, None).after)
    return np.array(rows)


def _tighter(a: tuple[float, float] | None, b: tuple[float, float]) -> tuple[float, float]:
    if a is None:
        return b
    return (max(a[0], b[0]), min(a[1], b[1]))


def _offset_part(entry: _Entry, action: np.ndarray) -> float:
    """The entry's constant plus the action's part, before any base and clip."""
    return entry.constant + sum(s * action[i] for i, s in entry.scales.items())


def _explain_offset(entry: _Entry, probes: list[_Probe], a0: np.ndarray, prober: _Prober) -> None:
    """Whether the entry's offset is constant, follows its own current value, or another."""
    k = entry.k
    action_part = sum(s * a0[i] for i, s in entry.scales.items())
    usable = [p for p in probes if entry.clip is None or entry.clip[0] < p.after[k] < entry.clip[1]]
    if len(usable) < min(2, len(probes)):  # saturated: the offsets there say nothing
        entry.varies = True
        return
    offsets = np.array([p.after[k] - action_part for p in usable])
    tol = _tol(offsets)
    changes = offsets - offsets[0]
    if np.all(np.abs(changes) <= tol):
        entry.constant = float(offsets[0])
        return
    own = np.array([p.before[k] for p in usable])
    if np.all(np.abs(changes - (own - own[0])) <= tol):
        entry.base = ("written", k)
        entry.constant = float(offsets[0] - own[0])
        return
    pool = np.array([p.bases for p in usable])  # (states x bases)
    moves = pool - pool[0]
    match = np.all(np.abs(moves - changes[:, None]) <= tol, axis=0) & np.any(
        np.abs(moves) > tol, axis=0
    )
    candidates = np.flatnonzero(match)
    if candidates.size:
        preferred = [c for c in _related(prober, k) if c in set(candidates.tolist())]
        b = preferred[0] if preferred else int(candidates[0])
        field, element = prober.bases.locate(b)
        entry.base = (field.name, element)
        entry.base_k = b
        entry.constant = float(offsets[0] - pool[0, b])
        return
    entry.varies = True
    entry.constant = float(offsets[0])


def _related(prober: _Prober, k: int) -> list[int]:
    """Base values structurally tied to written entry ``k``, most likely first: the ``qpos`` of
    the joint a control's actuator drives; the ``xpos``/``xquat`` of bodies a mocap body is
    welded or connected to."""
    model = prober.model
    field, element = prober.written.locate(k)
    out: list[tuple[str, int]] = []
    if field.name == "ctrl":
        a = control_actuators(model)[element]
        joint = int(model.actuator_trnid[a, 0])
        trn = int(model.actuator_trntype[a])
        if trn in (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT)):
            out.append(("qpos", int(model.jnt_qposadr[joint])))
    elif field.name in ("mocap_pos", "mocap_quat"):
        mocap, comp = divmod(element, field.width)
        body = int(np.flatnonzero(model.body_mocapid == mocap)[0])
        target = "xpos" if field.name == "mocap_pos" else "xquat"
        body_obj = int(mujoco.mjtObj.mjOBJ_BODY)
        for e in range(model.neq):
            if int(model.eq_objtype[e]) != body_obj:
                continue
            one, two = int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
            if body in (one, two):
                out.append((target, (two if one == body else one) * field.width + comp))
    located = []
    for name, element in out:
        for f, start in zip(prober.bases.fields, prober.bases.starts, strict=True):
            if f.name == name:
                located.append(start + element)
    return located


def _predict(
    entries: dict[int, _Entry], probe: _Probe, action: np.ndarray, *, moved_state: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The written entries the layout predicts for ``action`` from ``probe``'s state, and which
    of them it can predict (an offset that varies unexplained is known in the reset state only)."""
    predicted = probe.before.copy()
    known = np.ones(predicted.size, dtype=bool)
    for k, entry in entries.items():
        if entry.unexplained or (entry.varies and moved_state):
            known[k] = False
            continue
        value = _offset_part(entry, action)
        if entry.base is not None:
            value += probe.before[k] if entry.base_k is None else probe.bases[entry.base_k]
        if entry.clip is not None:
            value = min(max(value, entry.clip[0]), entry.clip[1])
        predicted[k] = value
    return predicted, known


# --------------------------------------------------------------------------- naming


def _label(prober: _Prober, k: int) -> str:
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


class _Names:
    """Entities, components and units of written entries and base values."""

    def __init__(self, prober: _Prober, model: ModelReport) -> None:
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

    def base(self, entry: _Entry) -> ActionBase | None:
        if entry.base is None:
            return None
        if entry.base_k is None:
            field, element, entity, kind, component, _ = self.written(entry.k)
            return ActionBase(field, element, entity, kind, component)
        field, element = self.prober.bases.locate(entry.base_k)
        m = self.semantics.of(field, element)
        return ActionBase(field.name, element, m.entity, m.entity_type, m.component)

    def effect(self, entry: _Entry, index: int | None) -> ActionEffect:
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
            offset=_decimal(entry.constant),
            base=self.base(entry),
            offset_varies=entry.varies,
            clip=entry.clip,
            shared_with=tuple(i for i in sorted(entry.scales) if i != index),
            target_type=None if a is None else a.target_type,
            target=None if a is None else a.target,
            gear=None if a is None else a.gear,
        )


# --------------------------------------------------------------------------- the report


def _mapping(index: int, effects: Sequence[ActionEffect], unexplained: Sequence[str]) -> str:
    if unexplained:
        return "nonlinear"
    if not effects:
        return "none"
    if len(effects) == 1:
        e = effects[0]
        plain = e.base is None and not e.offset_varies and e.clip is None and not e.shared_with
        if e.field == "ctrl" and e.element == index and plain and e.scale == 1 and e.offset == 0:
            return "ctrl"
    if all(e.base is None and not e.offset_varies for e in effects):
        return "affine"
    if all(e.base is not None for e in effects):
        return "delta"
    if all(e.offset_varies for e in effects):
        return "state"
    return "mixed"


def _row(
    index: int,
    bounds: tuple[float, float],
    mapping: str,
    effects: tuple[ActionEffect, ...],
    unexplained: tuple[str, ...],
    names: _Names | None,
) -> ActionRow:
    controls = [e for e in effects if e.field == "ctrl"]
    a = component = None
    if names is not None and len(controls) == 1:
        a, component = names.actuator_of(controls[0].element)
    return ActionRow(
        index=index,
        low=bounds[0],
        high=bounds[1],
        mapping=mapping,
        effects=effects,
        unexplained=unexplained,
        actuator=None if a is None else a.label,
        actuator_named=False if a is None else a.named,
        control=component,
        target_type=None if a is None else a.target_type,
        target=None if a is None else a.target,
        qpos_adr=None if a is None else a.target_qpos_adr,
        dof_adr=None if a is None else a.target_dof_adr,
        gear=None if a is None else a.gear,
        ctrlrange=None if a is None else a.ctrlrange,
        generalized_force_range=None if a is None else a.generalized_force_range,
        force_unit=None if a is None else a.force_unit,
    )


def _unprobed(low: np.ndarray, high: np.ndarray, note: str) -> ActionReport:
    rows = tuple(
        _row(i, (float(low[i]), float(high[i])), "unprobed", (), (), None) for i in range(low.size)
    )
    return ActionReport(size=low.size, rows=rows, order_differs=False, order_note=None, note=note)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def action_report(
    env: gym.Env, model: ModelReport, *, seed: int = 0, physics: Physics | None = None
) -> ActionReport:
    """The action layout of ``env``, probed: per index, the ``MjData`` entries it moves and how.

    The env is reset with ``seed`` before and after probing.

    Args:
        env: a Gymnasium env holding MuJoCo physics, with a ``Box`` action space.
        model: the report of its model (the actuators are named from it).
        seed: the seed of the resets (and of the spread action vectors of the check).
        physics: where the env keeps its model and data (found with `find_physics` if None).

    Returns:
        One row per action index. Never raises for the env's sake: an exception from the env,
        an action space that is not a ``Box`` or a step that does not reach MuJoCo leaves the
        rows ``unprobed`` and says why in ``note``.
    """
    space = env.action_space
    if not isinstance(space, gym.spaces.Box):
        size = int(getattr(space, "n", 0) or 0)
        nan = np.full(size, np.nan)
        return _unprobed(nan, nan, f"the action space is a {type(space).__name__}, not a Box")
    low = np.asarray(space.low, dtype=np.float64).reshape(-1)
    high = np.asarray(space.high, dtype=np.float64).reshape(-1)
    physics = physics if physics is not None else find_physics(env)
    if physics is None:
        return _unprobed(low, high, "the env holds no MjModel and MjData to probe")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the env's own warnings on its first steps
        found, note = None, None
        try:
            env.reset(seed=seed)
            # the physics the env steps after its reset (a dm_control composer task compiles anew)
            physics = find_physics(env) or physics
            prober = _Prober(env, physics)
            with intercept_step(prober.hook):
                found = _probe_layout(prober, low, high, seed)
        except _ProbeError as exc:
            note = f"could not probe the actions: {exc}"
        except Exception as exc:  # noqa: BLE001 - the env's own code failed under probing
            note = f"could not probe the actions: the env raised {_one_line(exc)}"
        try:
            env.reset(seed=seed)
        except Exception as exc:  # noqa: BLE001
            extra = f"resetting the env after probing raised {_one_line(exc)}"
            note = extra if note is None else f"{note}; {extra}"
    if found is None:
        return _unprobed(low, high, note or "could not probe the actions")
    note = "; ".join([*found.notes, *([note] if note else [])]) or None
    names = _Names(prober, model)
    rows = []
    for i in range(low.size):
        effects = tuple(
            names.effect(e, i) for k, e in sorted(found.entries.items()) if i in e.scales
        )
        unexplained = tuple(_label(prober, k) for k in found.unexplained.get(i, ()))
        mapping = _mapping(i, effects, unexplained)
        rows.append(_row(i, (float(low[i]), float(high[i])), mapping, effects, unexplained, names))
    set_each_step = tuple(
        names.effect(e, None) for _, e in sorted(found.entries.items()) if not e.scales
    )
    identity = (
        low.size == physics.model.nu
        and found.verification.ok
        and all(r.mapping == "ctrl" for r in rows)
        and not set_each_step
    )
    one_to_one = all(
        len(r.effects) == 1 and r.effects[0].field == "ctrl" and r.effects[0].element == r.index
        for r in rows
    )
    return ActionReport(
        size=low.size,
        rows=tuple(rows),
        order_differs=model.action_order_differs and one_to_one,
        order_note=model.action_order_note if one_to_one else None,
        identity=identity,
        probes=found.probes,
        verification=found.verification,
        set_each_step=set_each_step,
        note=note,
    )
