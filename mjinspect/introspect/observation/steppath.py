"""What ``step()`` and ``reset()`` return against what the observer returns: `step_path`.

The layout is derived and verified on the observer (``env.unwrapped._get_obs()``, a dm_control
task's ``get_observation``), but an agent reads what ``step()`` and ``reset()`` return, which may
differ: Meta-World's ``step()`` clips its whole observation to its observation space, and its
``reset()`` does not. `step_path` compares the two paths index by index, in place on the env:

1. Genuine calls: the observer is wrapped to record what it returns, and ``reset()`` and one
   ``step()`` are called. This shows whether each path calls the observer at all, and gives
   the difference on a real state; a path that does not call it is compared with the
   observer's read of the state it left (a difference there is unexplained).
2. Crafted values: the observer is replaced by one returning chosen vectors — inside the
   observation space's bounds, beyond its high bound at two levels, below its low bound at two
   levels, per index — and the path is called once per vector (the inside vector three more
   times on ``step()``, from the same ``MjData`` each time, for noise; the env's random
   generators go on). Per index, what came out against what went in is explained as passed
   through; a clip (to the space's bounds, or to bounds read off the clipped values:
   the two levels beyond a bound must give the same value); noise (repeated calls on one
   vector differ; its size is the largest deviation seen); a copy of another index; or
   nothing found (``unexplained``, with the largest difference), never guessed. ``reset()``,
   which can cost many physics steps, gets the inside vector and one beyond the bounds (even
   indices above, odd ones below): a clip to the space's bounds (seen on that side) or a copy
   shows, a clip to other bounds reads as unexplained.

Only the outermost env's ``step``/``reset`` are called, so wrappers count too. Everything is
put back afterwards: ``MjData`` from a whole copy (`mjinspect.introspect.state`), the env's,
its wrappers' and held objects' attributes (`mjinspect.introspect.envstate`), and the observer
(the crafted one is an instance attribute, removed). A path that raises is reported as such.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from mjinspect.introspect.envstate import put_back, snapshot
from mjinspect.introspect.observation.probe import Observed
from mjinspect.introspect.physics import ObsKeys
from mjinspect.introspect.report import ObsRow
from mjinspect.introspect.state import restore, save

__all__ = ["IndexPath", "PathReport", "StepPath", "step_path"]

_REPEATS = 3  # step() calls on the inside vector that show noise added in step()
_TOL = 1e-9


@dataclass(frozen=True)
class IndexPath:
    """How one path returns one flat index, given what the observer returned.

    ``kind`` is ``clip`` (to ``bounds``; ``space_bounds`` says whether they are the observation
    space's), ``noise`` (of ``size``), ``copy`` (of flat index ``source``) or ``unexplained``
    (off by up to ``size``).
    """

    kind: str
    bounds: tuple[float, float] | None = None
    space_bounds: bool = False
    size: float | None = None
    source: int | None = None


@dataclass(frozen=True)
class PathReport:
    """One path (``step`` or ``reset``): whether it called the observer, the indices it returns
    otherwise than the observer did (flat index → `IndexPath`), and the largest difference on a
    genuine call not explained by them (None when it did not call the observer). ``error`` is
    what the path raised, if it did."""

    name: str
    calls_observer: bool
    differs: dict[int, IndexPath]
    genuine_error: float | None = None
    error: str | None = None


@dataclass(frozen=True)
class StepPath:
    """Both paths of one env, or why they were not compared (``skipped``)."""

    step: PathReport | None
    reset: PathReport | None
    skipped: str | None = None


def _site(env: gymnasium.Env, how: str) -> tuple[Any, str] | None:
    """The object and attribute name of the observer ``how`` describes, to replace on the
    instance: ``env.unwrapped._get_obs`` or a held task's / updater's ``get_observation``."""
    root = getattr(env, "unwrapped", env)
    if how.startswith("env.unwrapped._get_obs("):
        return root, "_get_obs"
    head = how.split(";")[-1].strip().split("(")[0]
    if not head.startswith("env.unwrapped.") or not head.endswith(".get_observation"):
        return None
    obj = root
    for part in head.removeprefix("env.unwrapped.").split(".")[:-1]:
        obj = getattr(obj, part, None)
        if obj is None:
            return None
    return obj, "get_observation"


def _filled(template: Any, keys: ObsKeys, vector: np.ndarray) -> Any:
    """``template`` (what the observer returned: an array, a dict, an ``(obs, info)`` pair) with
    its numbers replaced by ``vector`` (flat, keys in the space's order), dtypes kept."""
    if isinstance(template, tuple) and len(template) == 2 and isinstance(template[1], dict):
        return (_filled(template[0], keys, vector), template[1])
    if not keys.is_dict:
        arr = np.asarray(template)
        return vector.astype(arr.dtype).reshape(arr.shape)
    out = _rebuilt_mapping(template)
    for key in keys.keys:
        holder = out
        for part in key.path[:-1]:
            holder = holder[part]
        leaf = np.asarray(holder[key.path[-1]])
        part = vector[key.offset : key.offset + key.size]
        holder[key.path[-1]] = part.astype(leaf.dtype).reshape(leaf.shape)
    return out


def _rebuilt_mapping(value: Any) -> Any:
    """A copy of the nested mappings of ``value`` (of their own type where it can be built
    empty, else a dict), its leaves shared."""
    if not isinstance(value, Mapping):
        return value
    try:
        made = type(value)()
    except TypeError:
        made = {}
    for k, v in value.items():
        made[k] = _rebuilt_mapping(v)
    return made


def _beyond(
    bound: np.ndarray, base: np.ndarray, sign: float, level: int, spread: np.ndarray
) -> np.ndarray:
    """Values beyond ``bound`` (sign +1: above, -1: below) at ``level`` 1 or 2, each index by
    another margin (``spread`` in [1, 2)); where the bound is infinite, far beyond ``base``."""
    start = np.where(np.isfinite(bound), bound, base)
    step = (1.0 + np.abs(start)) * (10.0 if level == 1 else 1e3) * spread
    return start + sign * step


@contextlib.contextmanager
def _replaced(obj: Any, name: str, func: Callable[..., Any]) -> Iterator[None]:
    had = name in vars(obj)
    old = vars(obj).get(name)
    setattr(obj, name, func)
    try:
        yield
    finally:
        if had:
            setattr(obj, name, old)
        else:
            with contextlib.suppress(AttributeError):
                delattr(obj, name)


def _obs_of(result: Any) -> Any:
    """The observation of what ``reset()`` or ``step()`` returned."""
    return result[0] if isinstance(result, tuple) else result


def _classify(
    pairs: Sequence[tuple[np.ndarray, np.ndarray]],
    repeats: Sequence[np.ndarray],
    low: np.ndarray,
    high: np.ndarray,
    levels: dict[str, list[int]],
) -> dict[int, IndexPath]:
    """Per index, what turns the crafted inputs into the outputs (see the module docstring).

    ``pairs`` are (input, output) flat vectors; ``repeats`` outputs of one input (the first
    pair's); ``levels`` names the pairs beyond the high (``above``) and low (``below``) bounds.
    """
    ins = np.array([p[0] for p in pairs])
    outs = np.array([p[1] for p in pairs])
    n = ins.shape[1]
    found: dict[int, IndexPath] = {}
    with np.errstate(all="ignore"):
        tol = _TOL + 4 * float(np.finfo(np.float32).eps) * np.abs(ins)
        same = (np.abs(outs - ins) <= tol) | (outs == ins)
    spread = np.zeros(n)
    if repeats:
        stack = np.array([outs[0], *repeats])
        spread = np.nanmax(stack, axis=0) - np.nanmin(stack, axis=0)
    for i in range(n):
        if spread[i] > 0:
            dev = float(
                np.nanmax(np.abs(np.array([outs[0][i], *[r[i] for r in repeats]]) - ins[0][i]))
            )
            found[i] = IndexPath("noise", size=dev)
            continue
        if same[:, i].all():
            continue
        found[i] = _explain(i, ins, outs, tol[:, i], low[i], high[i], levels)
    return found


def _explain(
    i: int,
    ins: np.ndarray,
    outs: np.ndarray,
    tol: np.ndarray,
    low: float,
    high: float,
    levels: dict[str, list[int]],
) -> IndexPath:
    """One index that a path does not pass through: a clip, a copy, or unexplained."""
    x, y = ins[:, i], outs[:, i]

    def fits(lo: float, hi: float) -> bool:
        return bool(np.all(np.abs(np.clip(x, lo, hi) - y) <= tol))

    if fits(low, high):
        return IndexPath("clip", (float(low), float(high)), space_bounds=True)
    hi = _read_bound(y, x, levels["above"], above=True)
    lo = _read_bound(y, x, levels["below"], above=False)
    if (hi is not None or lo is not None) and fits(
        -math.inf if lo is None else lo, math.inf if hi is None else hi
    ):
        bounds = (-math.inf if lo is None else lo, math.inf if hi is None else hi)
        return IndexPath("clip", bounds, space_bounds=bounds == (float(low), float(high)))
    for j in range(ins.shape[1]):
        if j != i and np.all(np.abs(ins[:, j] - y) <= tol) and np.ptp(ins[:, j]) > 0:
            return IndexPath("copy", source=j)
    with np.errstate(all="ignore"):
        size = float(np.nanmax(np.abs(y - x))) if np.isfinite(y).any() else math.inf
    return IndexPath("unexplained", size=size)


def _read_bound(y: np.ndarray, x: np.ndarray, rows: list[int], *, above: bool) -> float | None:
    """The bound a clip holds beyond: the same output for both levels, short of both inputs."""
    if len(rows) < 2:
        return None
    a, b = y[rows[0]], y[rows[1]]
    short = (a < x[rows[0]]) if above else (a > x[rows[0]])
    return float(a) if a == b and bool(short) and math.isfinite(a) else None


def _action(env: gymnasium.Env, seed: int) -> Any:
    space = env.action_space
    if isinstance(space, gymnasium.spaces.Box):
        return np.clip(np.zeros(space.shape), space.low, space.high).astype(space.dtype)
    space.seed(seed)
    return space.sample()


def _one_path(
    name: str,
    call: Callable[[], Any],
    obs: Observed,
    site: tuple[Any, str],
    inputs: dict[str, np.ndarray],
    repeats: int,
) -> PathReport:
    """Call one path (``call``: ``reset()`` or ``step(action)``) genuinely, then on each crafted
    vector of ``inputs``, and compare what it returned with what the observer returned."""
    obj, attr = site
    original = getattr(obj, attr)
    keys = obs.keys
    model, data = obs.physics.model, obs.physics.data
    seen: list[Any] = []

    def spy(*args: Any, **kwargs: Any) -> Any:
        value = original(*args, **kwargs)
        seen.append(value)
        return value

    with _replaced(obj, attr, spy):
        returned = keys.flatten(_obs_of(call()))
    if not seen:  # compare with a read of the same state (its side effects are put back)
        return _without_observer(name, returned, obs.observe())
    template = seen[-1]
    observed = keys.flatten(template[0] if isinstance(template, tuple) else template)
    pairs: list[tuple[np.ndarray, np.ndarray]] = []
    levels: dict[str, list[int]] = {"above": [], "below": []}
    outs_repeat: list[np.ndarray] = []
    for label, vector in inputs.items():
        sent = keys.flatten(_filled(template, keys, vector))

        def crafted(*args: Any, sent: np.ndarray = sent, **kwargs: Any) -> Any:
            original(*args, **kwargs)  # what the env's observer does besides returning
            return _filled(template, keys, sent)

        with _replaced(obj, attr, crafted):
            start = save(model, data, whole=False) if label == "inside" and repeats else None
            got = keys.flatten(_obs_of(call()))
            if start is not None:  # the same state again: only random draws can differ
                for _ in range(repeats):
                    restore(model, data, start)
                    outs_repeat.append(keys.flatten(_obs_of(call())))
        if label.startswith(("above", "below")):
            levels[label[:5]].append(len(pairs))
        pairs.append((sent, got))
    low = np.concatenate([k.low for k in keys.keys]) if keys.keys else np.zeros(0)
    high = np.concatenate([k.high for k in keys.keys]) if keys.keys else np.zeros(0)
    differs = _classify(pairs, outs_repeat, low, high, levels)
    explained = _apply(differs, observed)
    with np.errstate(all="ignore"):
        gap = np.abs(explained - returned)
        gap = np.where((explained == returned) | np.isnan(explained), 0.0, gap)
    genuine = float(np.max(gap)) if gap.size else 0.0
    return PathReport(name, calls_observer=True, differs=differs, genuine_error=genuine)


def _without_observer(name: str, returned: np.ndarray, read: np.ndarray) -> PathReport:
    """A path that did not call the observer: what it returned against the observer's read of
    the state it left, index by index (a difference there is unexplained)."""
    with np.errstate(all="ignore"):
        gap = np.abs(returned - read)
        gap = np.where((returned == read) | (np.isnan(returned) & np.isnan(read)), 0.0, gap)
    tol = _TOL + 4 * float(np.finfo(np.float32).eps) * np.nan_to_num(np.abs(read))
    differs = {
        int(i): IndexPath("unexplained", size=float(gap[i])) for i in np.flatnonzero(gap > tol)
    }
    return PathReport(name, calls_observer=False, differs=differs)


def _apply(differs: dict[int, IndexPath], observed: np.ndarray) -> np.ndarray:
    """The genuine return the found differences predict from the observer's value (NaN where
    they predict nothing: noise, unexplained)."""
    out = observed.copy()
    for i, d in differs.items():
        if d.kind == "clip" and d.bounds is not None:
            out[i] = min(max(observed[i], d.bounds[0]), d.bounds[1])
        elif d.kind == "copy" and d.source is not None:
            out[i] = observed[d.source]
        else:
            out[i] = math.nan
    return out


def _inputs(obs: Observed, seed: int) -> dict[str, np.ndarray]:
    """The crafted vectors: inside the bounds, beyond the high and the low bound at two levels."""
    keys = obs.keys
    low = np.concatenate([k.low for k in keys.keys])
    high = np.concatenate([k.high for k in keys.keys])
    base = np.nan_to_num(obs.observe(), nan=0.0, posinf=0.0, neginf=0.0)
    rng = np.random.default_rng(seed)
    frac = rng.uniform(0.1, 0.9, base.size)  # distinct per index, so that a copy shows
    finite = np.isfinite(low) & np.isfinite(high)
    inside = np.where(finite, low + frac * (high - low), base + frac)
    inside = np.clip(inside, low, high)
    spread = 1.0 + frac
    return {
        "inside": inside,
        "above1": _beyond(high, base, +1.0, 1, spread),
        "above2": _beyond(high, base, +1.0, 2, spread),
        "below1": _beyond(low, base, -1.0, 1, spread),
        "below2": _beyond(low, base, -1.0, 2, spread),
    }


def _reset_inputs(inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The inside vector, and one with even indices above their high bound and odd ones below
    their low bound (a reset can cost many physics steps: Meta-World's moves the hand in 50)."""
    beyond = inputs["above1"].copy()
    beyond[1::2] = inputs["below1"][1::2]
    return {"inside": inputs["inside"], "beyond": beyond}


def step_path(env: gymnasium.Env, obs: Observed, *, seed: int = 0) -> StepPath:
    """Compare what ``env.reset()`` and ``env.step()`` return with the observer, per index.

    Args:
        env: the env as described (its outermost wrapper is called).
        obs: its physics, observer and keys (`mjinspect.introspect.observation.probe.observed`).
        seed: the seed of ``reset`` and of a sampled action (a ``Box`` action is its zero, or
            the point of the space nearest it).

    Returns:
        `StepPath`; the env, its wrappers' and its ``MjData`` state are put back exactly.
    """
    site = _site(env, obs.observer.how)
    if site is None:
        return StepPath(None, None, skipped=f"the observer ({obs.observer.how}) cannot be replaced")
    model, data = obs.physics.model, obs.physics.data
    saved_env = snapshot(env)
    saved = save(model, data, whole=True)
    reports: dict[str, PathReport | None] = {"reset": None, "step": None}
    # reset() first: the step() path then starts an episode (an env may refuse to step past
    # its own episode limit, as Meta-World's does)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            inputs = _inputs(obs, seed)
            action = _action(env, seed)
            calls = {"reset": lambda: env.reset(seed=seed), "step": lambda: env.step(action)}
            for name, call in calls.items():
                try:
                    if name == "step":
                        reports[name] = _one_path(name, call, obs, site, inputs, _REPEATS)
                    else:
                        few = _reset_inputs(inputs)
                        reports[name] = _one_path(name, call, obs, site, few, 0)
                except Exception as exc:  # noqa: BLE001 - the env's own code: reported
                    reports[name] = PathReport(
                        name, calls_observer=False, differs={}, error=f"{type(exc).__name__}: {exc}"
                    )
                    env.reset(seed=seed)
    finally:
        put_back(saved_env)
        restore(model, data, saved)
    return StepPath(step=reports["step"], reset=reports["reset"])


def with_step_path(rows: Sequence[ObsRow], found: StepPath) -> list[ObsRow]:
    """``rows`` (`ObsRow`) with ``step_clip`` and ``step_noise`` set from ``found.step``."""
    out = list(rows)
    if found.step is None:
        return out
    for i, d in found.step.differs.items():
        if i >= len(out):
            continue
        if d.kind == "clip" and d.bounds is not None:
            out[i] = dataclasses.replace(out[i], step_clip=d.bounds)
        elif d.kind == "noise" and d.size is not None:
            out[i] = dataclasses.replace(out[i], step_noise=d.size)
    return out


def _where(keys: ObsKeys, indices: Sequence[int]) -> str:
    """Flat indices as runs, named within their key for a ``Dict`` observation:
    ``indices 0–3, 36`` or ``observation[3–5], desired_goal[0]``."""
    runs: list[tuple[str | None, int, int]] = []
    for i in sorted(indices):
        key, within = keys.key_of(i)
        if runs and runs[-1][0] == key.name and runs[-1][2] == within - 1:
            runs[-1] = (key.name, runs[-1][1], within)
        else:
            runs.append((key.name, within, within))
    parts = []
    for name, lo, hi in runs:
        span = f"{lo}" if lo == hi else f"{lo}–{hi}"
        parts.append(f"{name}[{span}]" if name is not None else span)
    if all(name is None for name, _, _ in runs):
        return ("index " if len(indices) == 1 else "indices ") + ", ".join(parts)
    return ", ".join(parts)


def _path_notes(path: PathReport, keys: ObsKeys, other: PathReport | None) -> list[str]:
    who = f"{path.name}()"
    if path.error is not None:
        return [f"{who} raised on the crafted observations, not compared: {path.error}"]
    if not path.calls_observer:
        if not path.differs:
            return [
                f"{who} does not call the observer; what it returned equals the observer's "
                "read of the state it left"
            ]
        size = max(d.size or 0.0 for d in path.differs.values())
        return [
            f"{who} does not call the observer, and what it returned differs from the "
            f"observer's read of the state it left at {_where(keys, list(path.differs))} "
            f"(largest {size:.3g}); not explained"
        ]
    notes = []
    by_kind: dict[str, list[int]] = {}
    for i, d in path.differs.items():
        by_kind.setdefault(d.kind, []).append(i)
    clips = by_kind.get("clip", [])
    if clips:
        space = [i for i in clips if path.differs[i].space_bounds]
        other_bounds = [i for i in clips if not path.differs[i].space_bounds]
        text = f"{who} clips {len(clips)} indices of what the observer returns"
        parts = []
        if space:
            parts.append(f"to the observation space's bounds at {_where(keys, space)}")
        if other_bounds:
            parts.append(f"to bounds other than the space's at {_where(keys, other_bounds)}")
        text += " (" + "; ".join(parts) + ")"
        if other is not None and other.calls_observer and other.error is None:
            also = [i for i in clips if other.differs.get(i) == path.differs[i]]
            if len(also) == len(clips):
                text += f"; {other.name}() clips them too"
            elif not also:
                text += f"; {other.name}() returns them unclipped"
            else:
                text += f"; {other.name}() clips {_where(keys, also)} only"
        notes.append(text)
    if by_kind.get("noise"):
        noisy = by_kind["noise"]
        size = max(path.differs[i].size or 0.0 for i in noisy)
        notes.append(
            f"{who} adds noise to {_where(keys, noisy)} (largest deviation seen {size:.3g}); "
            "the observer's values are the noise-free ones"
        )
    if by_kind.get("copy"):
        copies = by_kind["copy"]
        sources = [path.differs[i].source for i in copies]
        notes.append(
            f"{who} returns at {_where(keys, copies)} the values of "
            f"{_where(keys, [s for s in sources if s is not None])}, not the observer's"
        )
    if by_kind.get("unexplained"):
        bad = by_kind["unexplained"]
        size = max(path.differs[i].size or 0.0 for i in bad)
        notes.append(
            f"{who} returns {_where(keys, bad)} otherwise than the observer, and the difference "
            f"is not explained (largest {size:.3g})"
        )
    if path.genuine_error is not None and path.genuine_error > 1e-6:
        notes.append(
            f"on a genuine {who} the differences found leave {path.genuine_error:.3g} "
            "between what it returned and the observer's value"
        )
    return notes


def step_notes(found: StepPath, keys: ObsKeys) -> list[str]:
    """The report's notes on both paths: clips (and whether the other path clips too), noise,
    copies, unexplained differences, a path that does not call the observer or raised."""
    if found.skipped is not None:
        return [f"step() and reset() not compared with the observer: {found.skipped}"]
    notes = []
    if found.step is not None:
        notes.extend(_path_notes(found.step, keys, found.reset))
    if found.reset is not None:
        reset = found.reset
        if found.step is not None and found.step.calls_observer:  # "clips them too" said it
            step = found.step.differs
            rest = {i: d for i, d in reset.differs.items() if d.kind != "clip" or step.get(i) != d}
            reset = dataclasses.replace(reset, differs=rest)
        notes.extend(_path_notes(reset, keys, None))
    return [note + "." for note in notes]
