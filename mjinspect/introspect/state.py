"""Saving the state of an ``MjData`` and putting it back into the same object: `save`, `restore`.

Probing an env changes its ``MjData``, which the env holds: the state must go back into that
object, not into a copy (``copy.copy(data)`` makes a new ``MjData``). Two probes need two depths,
and `save` asks which (``whole``):

- ``whole=False``, the integration state, for a probe that *steps* the env (the action prober,
  `mjinspect.introspect.action`): saved with ``mj_getState`` as ``mjSTATE_INTEGRATION`` —
  everything ``mj_step`` reads: time, ``qpos``, ``qvel``, ``act``, the solver's warm start,
  ``ctrl``, ``qfrc_applied``, ``xfrc_applied``, the mocap poses, ``eq_active``, ``userdata``,
  plugin state (and on mujoco 4 the control history and plastic state) — and put back with
  ``mj_setState`` followed by ``mj_forward``, which recomputes every derived quantity (positions,
  contacts, forces …) from it, as an env's reset does. The state comes back bit for bit, so the
  env steps on exactly as before; derived quantities agree to rounding (the solver starts from
  the saved warm start, not from the one the original ``mj_forward`` started from). Both
  functions exist with these signatures on mujoco 3.3.0 and 4.x.
- ``whole=True``, a copy of every ``MjData`` array, for a probe that writes numbers straight into
  derived fields (the observation probe, `mjinspect.introspect.observation`, fills ``xpos``,
  ``sensordata``, ``cfrc_ext`` … and calls ``_get_obs()``): those fields must come back bit for
  bit, which ``mj_forward`` from the integration state does not promise. Copied with
  ``mujoco.mj_copyData`` where MuJoCo has it (it arrived after 3.3.0, the version Meta-World
  pins); otherwise every array ``MjData`` exposes is copied element for element (arrays whose
  size differs, such as the constraint arrays of another number of contacts, are sized by
  ``ncon``/``nefc``, which are copied too, and are then filled as far as they go), with the time.
  What lives in ``MjData``'s arena (the constraint and island arrays) a fresh copy does not
  hold there, so that path does not bring it back: the next ``mj_forward`` recomputes it, and
  the observation probe writes and reads fields sized by the model only.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["SavedState", "restore", "save"]

_SPEC = int(mujoco.mjtState.mjSTATE_INTEGRATION)
# MjData's scalars the field-by-field copy sets before the arrays (the sizes of the sized ones)
_SCALARS = ("time", "ncon", "nefc", "ne", "nf", "nl", "nisland")


@dataclass(frozen=True)
class SavedState:
    """What `save` took from an ``MjData``: its integration state ``values``
    (``(mj_stateSize(model, mjSTATE_INTEGRATION),)``), or a ``copy`` of the whole ``MjData``."""

    values: np.ndarray | None = None
    copy: mujoco.MjData | None = None

    @property
    def whole(self) -> bool:
        """Whether this is a copy of every array (``save(..., whole=True)``)."""
        return self.copy is not None


def save(model: mujoco.MjModel, data: mujoco.MjData, *, whole: bool) -> SavedState:
    """The state of ``data`` that `restore` puts back: every array (``whole``) or the
    integration state (see the module docstring for which probe needs which)."""
    if whole:
        copy_ = mujoco.MjData(model)
        _copy_data(model, copy_, data)
        return SavedState(copy=copy_)
    values = np.empty(mujoco.mj_stateSize(model, _SPEC))
    mujoco.mj_getState(model, data, values, _SPEC)
    return SavedState(values=values)


def restore(
    model: mujoco.MjModel, data: mujoco.MjData, saved: SavedState, *, forward: bool = True
) -> None:
    """Put ``saved`` back into ``data`` in place.

    A whole copy makes every array of ``data`` equal to the saved one (``forward`` does not
    apply: the derived quantities come back with it). An integration state is set, then
    (``forward``) what derives from it is recomputed with ``mj_forward``.

    Raises:
        ValueError: ``saved`` was taken from a model of another size.
    """
    if saved.copy is not None:
        _check_sizes(model, saved.copy)
        _copy_data(model, data, saved.copy)
        return
    assert saved.values is not None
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


def _check_sizes(model: mujoco.MjModel, copy_: mujoco.MjData) -> None:
    sizes = {"qpos": model.nq, "qvel": model.nv, "act": model.na, "ctrl": model.nu}
    sizes["xpos"] = 3 * model.nbody
    for name, size in sizes.items():
        if getattr(copy_, name).size != size:
            raise ValueError(
                f"the saved MjData has {getattr(copy_, name).size} {name} numbers; this "
                f"model's has {size}"
            )


def _array_names(data: mujoco.MjData) -> tuple[str, ...]:
    names = []
    for name in dir(data):
        if name.startswith("_"):
            continue
        with contextlib.suppress(Exception):
            if isinstance(getattr(data, name), np.ndarray):
                names.append(name)
    return tuple(names)


def _copy_data(model: mujoco.MjModel, data: mujoco.MjData, saved: mujoco.MjData) -> None:
    """Make ``data`` equal to ``saved`` in place: ``mj_copyData``, else field by field."""
    copy_data = getattr(mujoco, "mj_copyData", None)
    if copy_data is not None:
        copy_data(data, model, saved)
        return
    for name in _SCALARS:
        with contextlib.suppress(Exception):
            setattr(data, name, getattr(saved, name))
    for name in _array_names(saved):
        with contextlib.suppress(Exception):
            dst, src = getattr(data, name), getattr(saved, name)
            if dst.shape == src.shape and dst.flags.writeable:
                dst[...] = src
