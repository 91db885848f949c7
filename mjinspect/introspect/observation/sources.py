"""Observation indices fed by something other than ``MjData``: the previous read, env attributes.

- `history`: an observation that stacks the previous one (Meta-World's ``_get_obs`` keeps
  ``_prev_obs``) changes between two reads of one state. Reading one state after another shows
  which index carries which index of the previous read; that is the previous step's value,
  since an env reads its observation once per step.
- `attributes`: an index equal to an element of a number array the env holds (a goal, Meta-World's
  ``_target_pos``) is tied to it by writing a new value into that element and seeing the index
  follow; among several that move it (views of one array), the one whose binding the code reads,
  by replacing each binding with a changed copy; the arrays are restored.

Both probe; neither trusts a name.
"""

from __future__ import annotations

import ast
import contextlib
from collections.abc import Callable, Collection, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

__all__ = ["Attribute", "attributes", "drawn_at", "history", "resolve"]

_MAX_DEPTH = 2
_MAX_SIZE = 4096


def history(
    observe: Callable[[], np.ndarray], set_state: Callable[[int], None], *, trials: int = 3
) -> dict[int, int]:
    """Indices that are a copy of another index of the previous read: ``{index: source}``.

    Args:
        observe: reads the flattened observation (once per call, as ``env.step`` does).
        set_state: puts ``MjData`` into the n-th random, physically consistent state.
        trials: state changes every copy must hold over.
    """
    previous = observe()
    found: dict[int, set[int]] | None = None
    for t in range(trials):
        set_state(t)
        first, second = observe(), observe()
        # an index copying index j of the previous read: first[i] == previous[j] and
        # second[i] == first[j], for a state change that moved index j
        moved = first != previous
        candidates: dict[int, set[int]] = {}
        for i in np.flatnonzero(first != second):
            js = np.flatnonzero((previous == first[i]) & (first == second[i]) & moved)
            js = js[js != i]
            if js.size >= 1:
                candidates[int(i)] = {int(j) for j in js}
        if found is None:
            found = candidates
        else:  # an index whose source was moved this time must still match one of its sources
            found = {
                i: (js & candidates[i]) if i in candidates else js
                for i, js in found.items()
                if i in candidates or not np.any(first != second)
            }
            found = {i: js for i, js in found.items() if js}
        previous = second
    return {i: min(js) for i, js in (found or {}).items()}


@dataclass(frozen=True)
class Attribute:
    """An element of a number array the env holds: ``path`` from ``env.unwrapped`` (e.g.
    ``goal``, ``_target_pos``, ``goal['kettle']``) and the flat ``element``.

    ``note`` says how it was told from rival attributes that held the same number (None when
    none did); ``tied`` lists the rivals' sources it could not be told from (then the index is
    not attributed to any).
    """

    path: str
    element: int
    note: str | None = None
    tied: tuple[str, ...] = ()

    @property
    def source(self) -> str:
        return f"{self.path}[{self.element}]"


def _arrays(root: Any) -> Iterator[tuple[str, np.ndarray]]:
    """Float arrays held by ``root`` and by the objects it holds, to depth two (and one level
    into dicts), that are not views of MuJoCo's own structs."""
    seen: set[int] = set()
    stack: list[tuple[Any, str, int]] = [(root, "", 0)]
    while stack:
        obj, path, depth = stack.pop(0)
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        try:
            items = list(vars(obj).items())
        except TypeError:
            continue
        for name, value in items:
            where = f"{path}.{name}" if path else name
            if isinstance(value, (mujoco.MjModel, mujoco.MjData)):
                continue
            if isinstance(value, np.ndarray):
                if _usable(value):
                    yield where, value
            elif isinstance(value, Mapping):
                for key, sub in list(value.items())[:64]:
                    if isinstance(sub, np.ndarray) and _usable(sub):
                        yield f"{where}[{key!r}]", sub
            elif depth + 1 < _MAX_DEPTH and hasattr(value, "__dict__") and not callable(value):
                stack.append((value, where, depth + 1))


def _usable(array: np.ndarray) -> bool:
    return (
        np.issubdtype(array.dtype, np.floating)
        and 0 < array.size <= _MAX_SIZE
        and array.flags.writeable
        and (array.flags.c_contiguous or array.ndim == 1)
    )


def _followed(obs: np.ndarray, index: int, new: float) -> bool:
    return bool(obs[index] == new or np.isclose(obs[index], new, rtol=1e-6, atol=0))


def attributes(
    root: Any,
    observe: Callable[[], np.ndarray],
    indices: list[int],
    base: np.ndarray,
    reads: Collection[str] = (),
) -> dict[int, Attribute]:
    """Which of ``indices`` equal an element of an array the env holds, by intervention.

    Every element equal to an index's value is written, in place, with a new number; the
    elements the index follows move it. Where several do (two attributes holding one array,
    views sharing memory, as Meta-World's ``_target_pos`` is a view of ``_last_rand_vec``),
    each one's binding is replaced by a changed copy: the index follows only the binding the
    observation code reads. Where that does not tell them apart either, the rival named in
    ``reads`` (the ``self.<name>`` the observation code loads, `mjinspect.introspect.source.
    self_reads`) is kept, if exactly one is. Every array is restored, object and contents.

    Args:
        root: ``env.unwrapped``.
        observe: reads the flattened observation.
        indices: the flat indices to explain.
        base: the observation now.
        reads: the attribute names the observation code loads from ``self``.

    Returns:
        ``{index: Attribute}`` for every index that followed a write into an element; one
        with ``tied`` set where rivals could not be told apart.
    """
    movers: dict[int, list[tuple[str, int]]] = {}
    arrays: dict[str, np.ndarray] = {}
    todo = set(indices)
    for path, array in _arrays(root):
        values = array.reshape(-1)
        for element in range(values.size):
            matching = [i for i in todo if base[i] == values[element]]
            if not matching:
                continue
            old = values[element]
            new = old + 0.123456789 * (1.0 + abs(old))
            try:
                values[element] = new
                obs = observe()
            except Exception:  # noqa: BLE001 - the env's code refused the value: not this one
                continue
            finally:
                values[element] = old
            for i in matching:
                if _followed(obs, i, new):
                    movers.setdefault(i, []).append((path, element))
                    arrays[path] = array
    return {
        i: _one(root, observe, i, found, arrays, reads) if len(found) > 1 else Attribute(*found[0])
        for i, found in movers.items()
    }


def _one(
    root: Any,
    observe: Callable[[], np.ndarray],
    index: int,
    found: list[tuple[str, int]],
    arrays: dict[str, np.ndarray],
    reads: Collection[str],
) -> Attribute:
    """The one of several elements that moved ``index`` whose binding the code reads."""
    names = [f"{p}[{e}]" for p, e in found]
    shared = any(
        np.shares_memory(arrays[p], arrays[q]) for p, _ in found for q, _ in found if p != q
    )
    how = "views of one array" if shared else "holding one number"
    rebound = [(p, e) for p, e in found if _rebinding_moves(root, observe, index, p, e, arrays[p])]
    if len(rebound) == 1:
        path, element = rebound[0]
        others = ", ".join(n for n in names if n != f"{path}[{element}]")
        return Attribute(
            path,
            element,
            note=f"writing {others} moves it too ({how}); only replacing {path} by a changed "
            "copy moves it, so the observation code reads " + path,
        )
    read = [(p, e) for p, e in (rebound or found) if p.split(".")[0].split("[")[0] in reads]
    if len(read) == 1:
        path, element = read[0]
        others = ", ".join(n for n in names if n != f"{path}[{element}]")
        return Attribute(
            path,
            element,
            note=f"writing {others} moves it too ({how}); the observation code reads self.{path}",
        )
    path, element = found[0]
    return Attribute(path, element, tied=tuple(names[1:]))


def _rebinding_moves(
    root: Any,
    observe: Callable[[], np.ndarray],
    index: int,
    path: str,
    element: int,
    array: np.ndarray,
) -> bool:
    """Whether ``index`` follows ``path`` bound to a changed copy of ``array`` (the original
    object is bound again afterwards)."""
    owner, key = _binding(root, path)
    if owner is None:
        return False
    copy = array.copy()
    flat_copy = copy.reshape(-1)
    new = flat_copy[element] + 0.123456789 * (1.0 + abs(flat_copy[element]))
    flat_copy[element] = new
    try:
        _bind(owner, key, copy)
    except Exception:  # noqa: BLE001 - a binding the object refuses: not a rebindable one
        return False
    try:
        return _followed(observe(), index, new)
    except Exception:  # noqa: BLE001 - the env's code refused the copy
        return False
    finally:
        _bind(owner, key, array)


def _binding(root: Any, path: str) -> tuple[Any, Any]:
    """The object (or mapping) holding the last part of ``path``, and its attribute or key."""
    obj = root
    parts = path.split(".")
    for part in parts[:-1]:
        obj = getattr(obj, part, None)
        if obj is None:
            return None, None
    last = parts[-1]
    if "[" in last:
        name, _, rest = last.partition("[")
        key: Any = rest[:-1] if rest.endswith("]") else rest
        with contextlib.suppress(ValueError, SyntaxError):
            key = ast.literal_eval(key)
        mapping = getattr(obj, name, None)
        return (mapping, (key,)) if isinstance(mapping, Mapping) else (None, None)
    return obj, last


def _bind(owner: Any, key: Any, value: np.ndarray) -> None:
    if isinstance(key, tuple):
        owner[key[0]] = value
    else:
        setattr(owner, key, value)


# Where a goal the env holds may be drawn: positions of sites, bodies and mocap bodies.
_PLACES = (
    ("site_xpos", mujoco.mjtObj.mjOBJ_SITE, "site"),
    ("xpos", mujoco.mjtObj.mjOBJ_BODY, "body"),
    ("mocap_pos", None, "mocap body"),
)


def drawn_at(model: Any, data: Any, values: np.ndarray) -> str | None:
    """Which site, body or mocap body ``values`` (an env attribute of 1–3 numbers, a goal)
    equals in position now, in words (``site 'target' (site_xpos[0], first 2 components)``), or
    None when none does, or more than one (no single place it is drawn at)."""
    values = np.asarray(values, dtype=float).reshape(-1)
    k = values.size
    if not 1 <= k <= 3 or not np.all(np.isfinite(values)) or not np.any(values):
        return None
    found = []
    for field, kind, label in _PLACES:
        table = np.asarray(getattr(data, field)).reshape(-1, 3)
        for row in np.flatnonzero(np.all(np.abs(table[:, :k] - values) <= 1e-9, axis=1)):
            if kind is None:
                body = int(np.flatnonzero(model.body_mocapid == row)[0])
                name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or f"#{body}"
            else:
                name = mujoco.mj_id2name(model, kind, int(row)) or f"#{row}"
            found.append(
                f"{label} {name!r} ({field}[{row}]" + (f", first {k} components)" if k < 3 else ")")
            )
    # a site on a mocap body sits where the body does: one place, named by the site
    return found[0] if len(found) == 1 or (len(found) == 2 and "mocap" in found[1]) else None


def resolve(root: Any, path: str) -> np.ndarray:
    """The array an `Attribute` path names, from ``env.unwrapped``."""
    obj = root
    for part in path.split("."):
        key = None
        if "[" in part:
            part, _, rest = part.partition("[")
            key = rest.rstrip("]")
        obj = getattr(obj, part)
        if key is not None:
            with contextlib.suppress(ValueError, SyntaxError):
                key = ast.literal_eval(key)
            obj = obj[key]
    return np.asarray(obj).reshape(-1)
