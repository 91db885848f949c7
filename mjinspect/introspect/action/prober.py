"""Stepping an env from chosen states, each step stopped at its first MuJoCo call: `Prober`.

A `Prober` saves the env's integration state (`mjinspect.introspect.state.save`) once; each
`Prober.probe` changes that state with a ``prepare`` (`shift_written`, `move_joints`,
`set_far`), calls ``env.step(action)``, reads the written entries (`WRITTEN`) at the step's first
MuJoCo step call on the env's ``MjData`` (the hook raises `Stop` there, before the physics
advances) and puts the state back. What a probe saw is a `Probe`; a step that never reaches
MuJoCo is a `ProbeError`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from mjinspect.introspect.observation.fields import Field
from mjinspect.introspect.physics import Physics
from mjinspect.introspect.state import restore, save

__all__ = [
    "BASES",
    "WRITTEN",
    "Layout",
    "Prepare",
    "Probe",
    "ProbeError",
    "Prober",
    "Stop",
    "move_joints",
    "one_line",
    "set_far",
    "shift_written",
]

# The MjData entries an env's step may write for an action, and the values a delta may start from.
WRITTEN = ("ctrl", "mocap_pos", "mocap_quat", "qfrc_applied", "xfrc_applied")
BASES = ("qpos", "xpos", "xquat", "site_xpos")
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

# A change of the saved state before a probe's step.
Prepare = Callable[[mujoco.MjModel, mujoco.MjData], None]


class Stop(BaseException):
    """Raised by the step hook to stop ``env.step`` before the physics advances (a
    ``BaseException``, so that an env's ``except Exception`` does not swallow it)."""


class ProbeError(Exception):
    """Probing cannot go on; the message says why, for the report."""


@dataclass(frozen=True)
class Layout:
    """Where each probed ``MjData`` field sits in one concatenated vector."""

    fields: tuple[Field, ...]
    starts: tuple[int, ...]
    size: int

    @classmethod
    def of(cls, model: mujoco.MjModel, names: Sequence[str]) -> Layout:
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
class Probe:
    """One stopped step: the written entries before it and at its first MuJoCo call, and the
    values a delta may start from (``BASES``) before it."""

    before: np.ndarray
    after: np.ndarray
    bases: np.ndarray


class Prober:
    """Steps ``env`` from chosen states, stopping each step at its first MuJoCo call."""

    def __init__(self, env: gym.Env, physics: Physics) -> None:
        self.env, self.model, self.data = env, physics.model, physics.data
        self.written = Layout.of(self.model, WRITTEN)
        self.bases = Layout.of(self.model, BASES)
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
            raise Stop

    def cast(self, action: np.ndarray) -> np.ndarray:
        """``action`` as the env receives it (its space's dtype), back in float64."""
        return np.asarray(action, dtype=self.dtype).astype(np.float64)

    def probe(self, action: np.ndarray, prepare: Prepare | None) -> Probe:
        """Step once with ``action`` from the saved state (changed by ``prepare``), stopped.

        Must run inside ``intercept_step(self.hook)``.

        Raises:
            ProbeError: the step returned without a MuJoCo step call on this ``MjData``.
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
            except Stop:
                pass
            finally:
                self._armed = False
            if not self._caught:
                raise ProbeError("env.step returned without calling mj_step on its MjData")
            return Probe(before, self._caught[0], bases)
        finally:
            restore(self.model, self.data, self.saved)

    def step(self, action: np.ndarray) -> None:
        """One real ``env.step(action)`` from the saved state, not stopped (its state is left
        in ``MjData``)."""
        self.count += 1
        self.env.step(np.asarray(action, dtype=self.dtype).reshape(self.shape))

    def after_a_real_step(self, first: np.ndarray, action: np.ndarray) -> Probe:
        """`probe` ``action`` from the state one real ``env.step(first)`` leaves (an offset the
        env keeps itself moves there); the saved state is put back afterwards."""
        original = self.saved
        try:
            self.step(first)
            self.saved = save(self.model, self.data, whole=False)
            return self.probe(action, None)
        finally:
            self.saved = original
            restore(self.model, self.data, original)


# --------------------------------------------------------------------------- states


def shift_written(prober: Prober) -> Prepare:
    """A ``prepare`` shifting every written entry by a distinct amount."""
    k = np.arange(prober.written.size)
    delta = 0.05 + 0.01 * (k % 7)

    def prepare(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        prober.written.write(data, prober.written.read(data) + delta)

    return prepare


def move_joints(seed: int) -> Prepare:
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


def set_far(prober: Prober, entries: np.ndarray, value: float) -> Prepare:
    """A ``prepare`` setting ``entries`` of the written vector to ``value``."""

    def prepare(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        values = prober.written.read(data)
        values[entries] = value
        prober.written.write(data, values)

    return prepare


def one_line(exc: BaseException) -> str:
    """An exception as one line for a note: ``Type: message``."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
