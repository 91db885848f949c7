"""Saving the state of an ``MjData`` and putting it back into the same ``MjData``.

Probing an env steps it and changes its ``MjData``, which the env holds: the state must go back
into that object, not into a copy. ``mujoco.mj_copyData`` would do it but mujoco 3.3.0 (the
version Meta-World pins) has no Python binding for it, and ``copy.copy(data)`` makes a new
``MjData``. So the state is saved with ``mj_getState`` as ``mjSTATE_INTEGRATION`` — everything
``mj_step`` reads: time, ``qpos``, ``qvel``, ``act``, the solver's warm start, ``ctrl``,
``qfrc_applied``, ``xfrc_applied``, the mocap poses, ``eq_active``, ``userdata``, plugin state
(and on mujoco 4 the control history and plastic state) — and put back with ``mj_setState``
followed by ``mj_forward``, which recomputes every derived quantity (positions, contacts,
forces …) from it, as an env's reset does. The state comes back bit for bit, so the env steps on
exactly as before; derived quantities agree to rounding (the solver starts from the saved warm
start, not from the one the original ``mj_forward`` started from). Both functions exist with
these signatures on mujoco 3.3.0 and 4.x.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["SavedState", "restore_state", "save_state"]

_SPEC = int(mujoco.mjtState.mjSTATE_INTEGRATION)


@dataclass(frozen=True)
class SavedState:
    """An ``MjData``'s integration state, ``(mj_stateSize(model, mjSTATE_INTEGRATION),)``."""

    values: np.ndarray


def save_state(model: mujoco.MjModel, data: mujoco.MjData) -> SavedState:
    """The state of ``data`` that `restore_state` puts back."""
    values = np.empty(mujoco.mj_stateSize(model, _SPEC))
    mujoco.mj_getState(model, data, values, _SPEC)
    return SavedState(values)


def restore_state(
    model: mujoco.MjModel, data: mujoco.MjData, saved: SavedState, *, forward: bool = True
) -> None:
    """Put ``saved`` back into ``data`` in place, then (``forward``) recompute what derives from
    it with ``mj_forward``.

    Raises:
        ValueError: ``saved`` was taken from a model of another state size.
    """
    if saved.values.size != mujoco.mj_stateSize(model, _SPEC):
        raise ValueError(
            f"saved state has {saved.values.size} numbers; this model's state has "
            f"{mujoco.mj_stateSize(model, _SPEC)}"
        )
    mujoco.mj_setState(model, data, saved.values, _SPEC)
    if forward:
        mujoco.mj_forward(model, data)
        # mujoco 3.3.0's mj_forward also writes the warm start: put the saved one back
        mujoco.mj_setState(model, data, saved.values, _SPEC)
