"""Gymnasium wrappers that name or select observation columns, by what they read.

- `SelectObservation` keeps (or drops) columns of the flattened observation, chosen by name,
  field, entity, Dict key, index, deadness or idleness: ``SelectObservation(env,
  drop="cfrc_ext")``. ``drop={"dead": True}`` drops only the columns proved constant by
  construction (`mjinspect.columns.Layout.dead`); columns that merely stayed still along the
  random rollout are idle, kept unless asked: ``drop={"idle": True}``.
- `NamedObservation` returns the observation as a ``Dict`` of named groups (``{"qpos": …,
  "qvel": …}``), or leaves it flat and puts the column names in ``info``.

Both have a correct ``observation_space``, pass ``gymnasium.utils.env_checker.check_env``, work
inside ``gymnasium.vector`` envs and keep `mjinspect.layout` true of what they return:
``layout(SelectObservation(env, …)).names`` are the names of the columns kept.

Examples:
    >>> import gymnasium as gym
    >>> from mjinspect.wrappers import SelectObservation
    >>> env = SelectObservation(gym.make("Ant-v5"), drop="cfrc_ext")
    >>> env.observation_space.shape
    (27,)
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from mjinspect.columns import Layout

__all__ = ["NamedObservation", "SelectObservation"]

Columns = str | int | Sequence[str | int] | Mapping[str, Any] | np.ndarray


def _flatten(space: gym.Space, obs: Any) -> np.ndarray:
    if isinstance(space, gym.spaces.Box):
        return np.asarray(obs).reshape(-1)
    return np.asarray(gym.spaces.flatten(space, obs))


def columns_mask(lay: Layout, columns: Columns) -> np.ndarray:
    """The columns ``columns`` names, as a boolean mask over ``lay``.

    ``columns`` is a string (a column name, a dotted prefix of names — ``"cfrc_ext"``,
    ``"cfrc_ext.torso"``, a Dict key ``"observation"`` — or an ``fnmatch`` pattern
    ``"*.torque_x"``), an index, a sequence of those, a boolean mask or index array, or a mapping
    of `Layout.select` criteria (``{"field": "cfrc_ext"}``, ``{"dead": True}`` — proved constant,
    ``{"idle": True}`` — only still along the rollout; criteria in one mapping must all hold, so
    give ``lay.dead | lay.idle`` as a mask for both).

    A mapping of only ``dead``/``idle`` may match no column (an env with nothing dead).

    Raises:
        ValueError: something no column matches (the message names what exists).
    """
    if isinstance(columns, Mapping):
        m = lay.mask(**dict(columns))
        # "no column is dead" is an answer; a field or name that matches nothing is a mistake
        if not m.any() and not set(columns) <= {"dead", "idle"}:
            lay.select(**dict(columns))  # raises, naming the criteria
        return m
    if isinstance(columns, np.ndarray) and columns.dtype == bool:
        if columns.shape != (lay.size,):
            raise ValueError(f"mask: shape {columns.shape}, the layout has ({lay.size},) columns")
        return columns.copy()
    items = [columns] if isinstance(columns, (str, int, np.integer)) else list(columns)
    if not items:
        raise ValueError("no columns given: name at least one (a name, prefix, pattern or index)")
    m = np.zeros(lay.size, dtype=bool)
    names = lay.names
    for item in items:
        if isinstance(item, (int, np.integer)):
            i = int(item)
            if not -lay.size <= i < lay.size:
                raise ValueError(
                    f"observation index {i} is out of range: this layout has indices "
                    f"0..{lay.size - 1}"
                )
            m[i] = True
            continue
        if not isinstance(item, str):
            raise ValueError(f"columns: {item!r} is neither a name, a pattern nor an index")
        hit = np.fromiter(
            (n == item or n.startswith(item + ".") for n in names), dtype=bool, count=lay.size
        )
        if not hit.any() and any(c in item for c in "*?["):
            hit = lay.mask(name=item)  # a pattern; raises naming close names when none match
        if not hit.any():
            raise ValueError(_no_column(lay, item))
        m |= hit
    return m


def _env_layout(env: gym.Env, layout: Layout | None) -> Layout:
    """``layout`` (made with `mjinspect.layout` when None), checked against ``env``'s size."""
    if layout is None:
        from mjinspect.api import layout as make_layout

        layout = make_layout(env)
    size = gym.spaces.flatdim(env.observation_space)
    if layout.size != size:
        raise ValueError(f"layout: {layout.size} columns, the env's observation has {size}")
    return layout


def _no_column(lay: Layout, item: str) -> str:
    import difflib

    prefixes = {".".join(n.split(".")[:k]) for n in lay.names for k in range(1, n.count(".") + 1)}
    close = difflib.get_close_matches(item, sorted(prefixes | set(lay.names)), n=3)
    hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
    heads = ", ".join(dict.fromkeys(n.split(".")[0] for n in lay.names))
    return (
        f"no column {item!r}: no name, dotted prefix of names or pattern matches it{hint} "
        f"(names begin with {heads}; see mjinspect.layout(env).names)"
    )


class SelectObservation(
    gym.ObservationWrapper[np.ndarray, Any, Any], gym.utils.RecordConstructorArgs
):
    """The columns of the flattened observation chosen by ``keep`` or ``drop`` (exactly one),
    as one ``Box`` in the observation's order.

    Args:
        env: a MuJoCo env (wrapped or not; a ``Dict`` observation is flattened first).
        keep: the columns to keep (see `columns_mask`: names, prefixes such as ``"qpos"``,
            patterns, indices, a mask, or ``{"field": …, "dead": …}`` criteria).
        drop: the columns to leave out, given the same ways (``"cfrc_ext"``,
            ``{"dead": True}``: the columns proved constant, with the rule in
            ``layout.dead_rules``; idle columns, which merely stayed still along the rollout,
            are dropped only by ``{"idle": True}``).
        layout: the env's `mjinspect.Layout`, when you have it already.

    Raises:
        ValueError: both or neither of ``keep``/``drop``; columns that do not exist; a selection
            that keeps nothing.
    """

    def __init__(
        self,
        env: gym.Env,
        keep: Columns | None = None,
        drop: Columns | None = None,
        *,
        layout: Layout | None = None,
    ) -> None:
        if (keep is None) == (drop is None):
            raise ValueError("SelectObservation: give exactly one of keep= and drop=")
        gym.utils.RecordConstructorArgs.__init__(self, keep=keep, drop=drop)
        gym.ObservationWrapper.__init__(self, env)
        layout = _env_layout(env, layout)
        inner = env.observation_space
        chosen = columns_mask(layout, keep if keep is not None else drop)  # type: ignore[arg-type]
        if drop is not None:
            chosen = ~chosen
        if not chosen.any():
            raise ValueError("SelectObservation: the selection leaves no column")
        self.indices = np.flatnonzero(chosen).astype(np.int64)
        self._inner_space = inner
        self._layout = layout.take(self.indices)
        lo, hi = int(self.indices[0]), int(self.indices[-1]) + 1
        self._slice = slice(lo, hi) if hi - lo == len(self.indices) else None
        flat = gym.spaces.flatten_space(inner)
        assert isinstance(flat, gym.spaces.Box)
        self.observation_space = gym.spaces.Box(
            low=flat.low[self.indices],
            high=flat.high[self.indices],
            dtype=flat.dtype,
        )
        # a 1-D Box observation is indexed as it comes (no flattening on the hot path)
        self._as_is = isinstance(inner, gym.spaces.Box) and len(inner.shape) == 1

    def observation(self, observation: Any) -> np.ndarray:
        flat = observation if self._as_is else _flatten(self._inner_space, observation)
        if self._slice is not None:
            return flat[self._slice].copy()
        return flat.take(self.indices)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.observation(obs), reward, terminated, truncated, info

    def mjinspect_layout(self, inner: Layout) -> Layout:
        """The layout of what this wrapper returns, given the layout of what it wraps."""
        return inner.take(self.indices)

    @property
    def layout(self) -> Layout:
        """The layout of the selected columns."""
        return self._layout


class NamedObservation(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """The observation with its columns named.

    ``as_dict=True`` (the default): a ``Dict`` observation of the contiguous groups of
    `mjinspect.Layout.slices` (``by="field"``: ``{"qpos": …, "qvel": …, "cfrc_ext": …}``;
    ``by="entity"``: ``{"qpos.root": …, "cfrc_ext.torso": …}``), in the observation's order, so
    flattening it gives back the flat observation. ``as_dict=False``: the flat observation (a
    ``Dict`` one flattened) with ``info["observation_names"]``, the names of its columns, in
    every ``reset`` and ``step`` info.

    Args:
        env: a MuJoCo env (wrapped or not).
        as_dict: the observation as named groups, or flat with the names in ``info``.
        by: how `Layout.slices` groups the columns (``field``, ``entity`` or ``key``).
        layout: the env's `mjinspect.Layout`, when you have it already.
    """

    INFO_KEY = "observation_names"

    def __init__(
        self,
        env: gym.Env,
        *,
        as_dict: bool = True,
        by: str = "field",
        layout: Layout | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, as_dict=as_dict, by=by)
        gym.Wrapper.__init__(self, env)
        layout = _env_layout(env, layout)
        inner = env.observation_space
        self._inner_space = inner
        self._layout = layout
        self.as_dict = as_dict
        flat = gym.spaces.flatten_space(inner)
        assert isinstance(flat, gym.spaces.Box)
        if as_dict:
            self.groups = layout.slices(by)
            self.observation_space = gym.spaces.Dict(
                OrderedDict(
                    (
                        g.name,
                        gym.spaces.Box(
                            low=flat.low[g.slice], high=flat.high[g.slice], dtype=flat.dtype
                        ),
                    )
                    for g in self.groups
                )
            )
        else:
            self.groups = ()
            self.observation_space = flat
        self.names = layout.names
        self._as_is = isinstance(inner, gym.spaces.Box) and len(inner.shape) == 1
        self._cuts = [(g.name, g.slice) for g in self.groups]

    def _observe(self, observation: Any) -> Any:
        if not self.as_dict:
            return observation if self._as_is else _flatten(self._inner_space, observation)
        # views into one copy (an env may reuse its observation buffer), in the space's order
        flat = observation.copy() if self._as_is else _flatten(self._inner_space, observation)
        return {name: flat[cut] for name, cut in self._cuts}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        if not self.as_dict:
            info[self.INFO_KEY] = self.names
        return self._observe(obs), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if not self.as_dict:
            info[self.INFO_KEY] = self.names
        return self._observe(obs), reward, terminated, truncated, info

    def mjinspect_layout(self, inner: Layout) -> Layout:
        """The layout of this wrapper's flattened observation: the wrapped one's (the groups are
        in its order)."""
        return inner

    @property
    def layout(self) -> Layout:
        return self._layout
