"""Continuous observations and actions as table indices, for the tabular agents.

**Observation buckets.** The bounds of each observation index come from the rollout statistics of
the layout layer (`mjinspect.introspect.rollout.rollout_stats`: a seeded uniform-random policy, 10k
steps by default, the paper's sample size). Two ways to turn them into a range ``[low, high]``:

* ``"minmax"`` (the paper's): the observed ``[min, max]``, then clipped to ``[-clip, clip]``
  (the paper: 25). With K = 2 the one cut sits at the middle of the observed range, so a single
  outlier in a rollout can put nearly every sample on one side.
* ``"std"``: ``[mean - 2 std, mean + 2 std]`` intersected with ``[min, max]``, then clipped. With
  K = 2 the cut sits at (about) the mean, so both buckets are visited.

``[low, high]`` is cut into K buckets of equal width by the K - 1 inner edges
``low + j (high - low) / K`` (``j = 1 … K-1``); bucket ``b`` holds values with exactly ``b``
edges at or below them, so values below ``low`` fall into bucket 0 and above ``high`` into
bucket K - 1. An index with ``low == high`` (it never changed under the random policy: *idle* in
the observation report's words, or *dead* when proved constant, e.g. Ant's zero contact forces;
here both are called dead, the bucket count does not tell them apart) gets one bucket and does
not enlarge the table.

**State index.** ``"mixed_radix"``: ``row = sum_i b_i * prod_{j<i} K_j`` over the observation
indices (index 0 least significant, dead indices have ``K_j = 1``); exact, one row per bucket
vector. ``"hashed"``: the 64-bit *key* ``sum_i b_i * R_i mod 2**64`` with fixed constants
``R_i = splitmix64(i)``, and ``row = fmix64(key) mod hash_rows`` (MurmurHash3's 64-bit finalizer).
Neither uses Python's ``hash`` or any per-process seed, so a state maps to the same row in every
process, on every machine. The key is the state's fingerprint: two distinct visited keys on one
row are a collision, which the trainer counts.

**Actions.** K buckets per action dimension; bucket ``j`` of ``[low, high]`` acts at its centre
``low + (j + 1/2) (high - low) / K`` (K = 2 on ``[-1, 1]``: ±0.5). Centres, not the ends of the
range: with K = 2 at ±1 every HalfCheetah step pays the full control cost (0.1 · 6 · 1 = 0.6 per
step, ≈ -600 per episode), and a tabular agent with that grid stayed at ≈ -620 over 300 episodes,
worse than a uniform random policy (≈ -287), while the same loop with centres ±0.5 reached about
-133 (measurements in the shared design notes). ``"joint"``: one table column per joint action,
``K**m`` columns, joint index ``sum_i a_i K**i`` (dimension 0 least significant). ``"factored"``:
``m`` blocks of K columns, one ``Q_i(s, a_i)`` per action dimension, with
``Q(s, a) = mean_i Q_i(s, a_i)``.

**Table layout.** Tables are float32. Unless a mode is forced, `choose_layout` takes the first of
(mixed radix, joint), (hashed, joint), (mixed radix, factored), (hashed, factored) whose table fits
``max_table_bytes``, so exact joint actions are kept as long as possible and the state is hashed
before the actions are factored. If none fits, it raises `TableTooLarge` naming the bytes needed,
the cap and the settings to change.

**Set-up.** `discretization` makes all of these for one env and config, before any training:
bounds, buckets, action grid, table layout and state encoder (`Discretization`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
from gymnasium import Env
from gymnasium.spaces import Box

from mjinspect.agents.tabular.config import TabularConfig

BYTES_PER_VALUE = 4  # float32 tables
StateIndex = Literal["mixed_radix", "hashed"]
ActionTable = Literal["joint", "factored"]
BoundsMethod = Literal["minmax", "std"]
STD_WIDTH = 2.0  # the "std" bounds are mean ± STD_WIDTH · std

_MASK64 = (1 << 64) - 1


class TableTooLarge(ValueError):
    """No allowed table layout fits the memory cap."""


class ObsStats(Protocol):
    """What the discretizer reads from `mjinspect.introspect.report.RolloutStats`."""

    mean: Sequence[float]
    std: Sequence[float]
    min: Sequence[float]
    max: Sequence[float]


# --------------------------------------------------------------------------- stable hashing


def splitmix64(i: int) -> int:
    """The ``i``-th output of SplitMix64 started at 0 (Steele et al., 2014), as a Python int."""
    z = (i * 0x9E3779B97F4A7C15 + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def fmix64(key: int) -> int:
    """MurmurHash3's 64-bit finalizer of one key (a Python int in ``[0, 2**64)``)."""
    key ^= key >> 33
    key = (key * 0xFF51AFD7ED558CCD) & _MASK64
    key ^= key >> 33
    key = (key * 0xC4CEB9FE1A85EC53) & _MASK64
    return key ^ (key >> 33)


_S33 = np.uint64(33)
_M1 = np.uint64(0xFF51AFD7ED558CCD)
_M2 = np.uint64(0xC4CEB9FE1A85EC53)


def fmix64_array(keys: np.ndarray) -> np.ndarray:
    """`fmix64` of every element of a uint64 array (wrapping arithmetic), as a new array."""
    k = keys ^ (keys >> _S33)
    k *= _M1
    k ^= k >> _S33
    k *= _M2
    k ^= k >> _S33
    return k


# --------------------------------------------------------------------------- observations


def obs_bounds(
    stats: ObsStats, *, method: BoundsMethod, clip: float
) -> tuple[np.ndarray, np.ndarray]:
    """The ``[low, high]`` range of every observation index (see the module docstring).

    Args:
        stats: per-index ``mean``, ``std``, ``min``, ``max`` (a `RolloutStats`).
        method: ``"minmax"`` or ``"std"``.
        clip: bounds are clipped to ``[-clip, clip]``.

    Returns:
        ``(low, high)``, each ``(obs_dim,)`` float64 with ``low <= high``.
    """
    lo = np.asarray(stats.min, dtype=np.float64)
    hi = np.asarray(stats.max, dtype=np.float64)
    if method == "std":
        mean = np.asarray(stats.mean, dtype=np.float64)
        std = np.asarray(stats.std, dtype=np.float64)
        lo = np.maximum(lo, mean - STD_WIDTH * std)
        hi = np.minimum(hi, mean + STD_WIDTH * std)
    elif method != "minmax":
        raise ValueError(f"obs_bounds method must be 'minmax' or 'std', got {method!r}")
    low = np.clip(lo, -clip, clip)
    high = np.clip(hi, -clip, clip)
    return low, np.maximum(high, low)


@dataclass(frozen=True, eq=False)
class ObsBuckets:
    """K equal-width buckets per observation index; one bucket for an index with ``low == high``.

    Attributes:
        low, high: ``(obs_dim,)`` float64 bounds.
        k: buckets per live index.
        counts: ``(obs_dim,)`` int, ``k`` for a live index, 1 for a dead one.
        edges: ``(obs_dim x k-1)`` float64 inner edges; NaN for a dead index (no comparison with
            NaN is true, so it always lands in bucket 0, even for an observation of ±inf).
    """

    low: np.ndarray
    high: np.ndarray
    k: int
    counts: np.ndarray
    edges: np.ndarray

    @classmethod
    def from_bounds(cls, low: np.ndarray, high: np.ndarray, k: int) -> ObsBuckets:
        """Buckets for explicit bounds (``(obs_dim,)`` each)."""
        if k < 2:
            raise ValueError(f"k_obs must be at least 2, got {k}")
        low = np.asarray(low, dtype=np.float64).copy()
        high = np.asarray(high, dtype=np.float64).copy()
        live = high > low
        frac = np.arange(1, k, dtype=np.float64) / k
        edges = low[:, None] + (high - low)[:, None] * frac[None, :]
        edges[~live] = np.nan
        counts = np.where(live, k, 1).astype(np.int64)
        return cls(low=low, high=high, k=k, counts=counts, edges=edges)

    @property
    def dim(self) -> int:
        return int(self.low.size)

    @property
    def dead(self) -> tuple[int, ...]:
        """Indices with one bucket."""
        return tuple(np.flatnonzero(self.counts == 1).tolist())

    def buckets(self, obs: np.ndarray) -> np.ndarray:
        """Bucket of every index: ``(..., obs_dim)`` float → ``(..., obs_dim)`` int64."""
        obs = np.asarray(obs, dtype=np.float64)
        return (obs[..., None] >= self.edges).sum(axis=-1, dtype=np.int64)

    def centres(self, buckets: np.ndarray) -> np.ndarray:
        """Centre of each bucket: ``(..., obs_dim)`` int → ``(..., obs_dim)`` float64.

        A dead index's centre is its one value ``low``.
        """
        b = np.asarray(buckets, dtype=np.float64)
        width = (self.high - self.low) / self.counts
        return self.low + (b + 0.5) * width * (self.counts > 1)

    def mixed_radix_rows(self) -> int:
        """Rows of the exact (mixed radix) state index: the product of ``counts`` (a Python int)."""
        return math.prod(int(c) for c in self.counts)


@dataclass(frozen=True, eq=False)
class StateEncoder:
    """Observation → 64-bit key → table row, for one observation layout.

    ``keys`` computes ``sum_{i,j} [obs_i >= edges_ij] * w_i``, which is ``sum_i b_i * w_i`` with
    ``w_i`` the radix weight (mixed radix, int64) or ``R_i`` (hashed, uint64 arithmetic wraps
    mod 2**64), in one comparison and one integer matrix product.

    Attributes:
        buckets: the observation buckets.
        mode: ``"mixed_radix"`` or ``"hashed"``.
        n_rows: rows of one table.
        weights: ``(obs_dim * (k-1),)`` int64 (mixed radix) or uint64 (hashed).
    """

    buckets: ObsBuckets
    mode: StateIndex
    n_rows: int
    weights: np.ndarray

    @classmethod
    def build(cls, buckets: ObsBuckets, mode: StateIndex, *, hash_rows: int) -> StateEncoder:
        """The encoder for ``mode`` (``hash_rows`` is used by ``"hashed"`` only)."""
        km1 = buckets.k - 1
        if mode == "mixed_radix":
            n_rows = buckets.mixed_radix_rows()
            if n_rows >= 2**62:
                raise TableTooLarge(f"a mixed radix index of {n_rows} rows is not representable")
            radix = np.cumprod(np.concatenate(([1], buckets.counts[:-1]))).astype(np.int64)
            radix[buckets.counts == 1] = 0
            weights = np.repeat(radix, km1)
        elif mode == "hashed":
            if hash_rows < 1:
                raise ValueError(f"hash_rows must be at least 1, got {hash_rows}")
            n_rows = int(hash_rows)
            consts = np.array([splitmix64(i) for i in range(buckets.dim)], dtype=np.uint64)
            weights = np.repeat(consts, km1)
        else:
            raise ValueError(f"state_index must be 'mixed_radix' or 'hashed', got {mode!r}")
        return cls(buckets=buckets, mode=mode, n_rows=n_rows, weights=weights)

    @property
    def key_dtype(self) -> type:
        return np.int64 if self.mode == "mixed_radix" else np.uint64

    def keys(self, obs: np.ndarray) -> np.ndarray:
        """Keys of a batch: ``(n x obs_dim)`` float → ``(n,)`` int64 (mixed radix) or uint64."""
        if self.buckets.k == 2:  # one edge per index: no broadcasting over edges
            above = obs >= self.buckets.edges.reshape(-1)
        else:
            above = (obs[:, :, None] >= self.buckets.edges).reshape(obs.shape[0], -1)
        return above.dot(self.weights)

    def key_one(self, obs: np.ndarray) -> int:
        """Key of one observation ``(obs_dim,)``; equal to ``keys(obs[None])[0]``."""
        if self.buckets.k == 2:  # edges (obs_dim x 1) ravel to (obs_dim,): no broadcasting
            return int((obs >= self.buckets.edges.reshape(-1)) @ self.weights)
        return int((obs[:, None] >= self.buckets.edges).reshape(-1) @ self.weights)

    def key_function(self) -> Callable[[np.ndarray], int]:
        """`key_one` as a closure over its arrays (no attribute look-ups per call)."""
        weights = self.weights
        if self.buckets.k == 2:
            edges = self.buckets.edges.reshape(-1)
            return lambda obs: int((obs >= edges) @ weights)
        edges2 = self.buckets.edges
        return lambda obs: int((obs[:, None] >= edges2).reshape(-1) @ weights)

    def rows(self, keys: np.ndarray) -> np.ndarray:
        """Table rows of keys: ``(n,)`` → ``(n,)`` intp."""
        if self.mode == "mixed_radix":
            return keys.astype(np.intp, copy=False)
        return (fmix64_array(keys.astype(np.uint64)) % np.uint64(self.n_rows)).astype(np.intp)

    def row_one(self, key: int) -> int:
        """Table row of one key."""
        return key if self.mode == "mixed_radix" else fmix64(key) % self.n_rows

    def key_of_buckets(self, buckets: np.ndarray) -> np.ndarray:
        """Keys of bucket vectors ``(n x obs_dim)`` int → ``(n,)``, without observations."""
        b = np.asarray(buckets, dtype=np.int64)
        per_dim = self.weights[:: max(self.buckets.k - 1, 1)]
        if self.mode == "mixed_radix":
            return b @ per_dim
        return b.astype(np.uint64) @ per_dim

    def buckets_of_row(self, rows: np.ndarray) -> np.ndarray:
        """Inverse of the mixed radix index: ``(n,)`` rows → ``(n x obs_dim)`` buckets."""
        if self.mode != "mixed_radix":
            raise ValueError("a hashed row has no unique bucket vector")
        rest = np.asarray(rows, dtype=np.int64).copy()
        out = np.zeros((rest.size, self.buckets.dim), dtype=np.int64)
        for i, c in enumerate(self.buckets.counts.tolist()):
            if c > 1:
                out[:, i] = rest % c
                rest //= c
        return out


# --------------------------------------------------------------------------- actions


@dataclass(frozen=True, eq=False)
class ActionGrid:
    """K bucket centres per action dimension.

    Attributes:
        low, high: ``(act_dim,)`` float64 action-space bounds.
        k: buckets per dimension.
        values: ``(act_dim x k)`` float64, the action each bucket applies.
    """

    low: np.ndarray
    high: np.ndarray
    k: int
    values: np.ndarray

    @classmethod
    def build(cls, low: np.ndarray, high: np.ndarray, k: int) -> ActionGrid:
        """Bucket centres for the bounds of a ``Box`` action space."""
        if k < 2:
            raise ValueError(f"k_act must be at least 2, got {k}")
        low = np.asarray(low, dtype=np.float64).ravel().copy()
        high = np.asarray(high, dtype=np.float64).ravel().copy()
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError("the action space must be bounded to place action buckets")
        frac = (np.arange(k, dtype=np.float64) + 0.5) / k
        values = low[:, None] + (high - low)[:, None] * frac[None, :]
        return cls(low=low, high=high, k=k, values=values)

    @property
    def dim(self) -> int:
        return int(self.low.size)

    @property
    def joint_size(self) -> int:
        """``k ** act_dim`` (a Python int)."""
        return self.k**self.dim

    @property
    def radix(self) -> np.ndarray:
        """``(act_dim,)`` int64 weights ``k**i`` of the joint index."""
        return self.k ** np.arange(self.dim, dtype=np.int64)

    def joint_of_buckets(self, buckets: np.ndarray) -> np.ndarray:
        """``(..., act_dim)`` bucket indices → ``(...)`` joint index."""
        return np.asarray(buckets, dtype=np.int64) @ self.radix

    def buckets_of_joint(self, joint: np.ndarray) -> np.ndarray:
        """``(...)`` joint index → ``(..., act_dim)`` bucket indices."""
        j = np.asarray(joint, dtype=np.int64)
        return (j[..., None] // self.radix) % self.k

    def actions_of_buckets(self, buckets: np.ndarray) -> np.ndarray:
        """``(..., act_dim)`` bucket indices → ``(..., act_dim)`` float64 actions."""
        return self.values[np.arange(self.dim), np.asarray(buckets, dtype=np.int64)]

    def joint_table(self) -> np.ndarray:
        """Action of every joint index: ``(k**act_dim x act_dim)`` float64."""
        return self.actions_of_buckets(self.buckets_of_joint(np.arange(self.joint_size)))


# --------------------------------------------------------------------------- layout


@dataclass(frozen=True)
class TableLayout:
    """The table shape chosen for one run, and why.

    Attributes:
        state_index: ``"mixed_radix"`` or ``"hashed"``.
        action_table: ``"joint"`` or ``"factored"``.
        n_rows: table rows (states).
        n_cols: values per row (``k**m`` joint actions, or ``m * k``).
        table_bytes: ``n_rows * n_cols * 4``.
        options: bytes of every (state index, action table) combination considered.
        reason: one sentence saying why this layout was taken.
    """

    state_index: StateIndex
    action_table: ActionTable
    n_rows: int
    n_cols: int
    table_bytes: int
    options: dict[str, int]
    reason: str


def format_bytes(n: int) -> str:
    """``1536`` → ``"1.5 KiB"``."""
    value = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if value < 1024 or unit == "PiB":
            return f"{value:.0f} {unit}" if unit == "B" else f"{value:.1f} {unit}"
        value /= 1024
    raise AssertionError("unreachable")


def _fmt_count(n: int) -> str:
    return f"{n:,}" if n < 10**15 else f"{n:.3e}"


def choose_layout(
    *,
    mixed_rows: int,
    hash_rows: int,
    act_dim: int,
    k_act: int,
    max_table_bytes: int,
    state_index: Literal["auto", "mixed_radix", "hashed"] = "auto",
    action_table: Literal["auto", "joint", "factored"] = "auto",
) -> TableLayout:
    """Pick the table layout (see the module docstring for the order).

    Args:
        mixed_rows: rows of the exact state index (`ObsBuckets.mixed_radix_rows`).
        hash_rows: rows of a hashed table.
        act_dim: action dimensions ``m``.
        k_act: buckets per action dimension.
        max_table_bytes: the cap on one table.
        state_index, action_table: ``"auto"`` or a forced mode.

    Returns:
        The `TableLayout`.

    Raises:
        TableTooLarge: no allowed layout fits; the message names the bytes and the settings.
    """
    cols = {"joint": k_act**act_dim, "factored": act_dim * k_act}
    rows = {"mixed_radix": mixed_rows, "hashed": hash_rows}
    order = [
        ("mixed_radix", "joint"),
        ("hashed", "joint"),
        ("mixed_radix", "factored"),
        ("hashed", "factored"),
    ]
    options = {f"{s}+{a}": rows[s] * cols[a] * BYTES_PER_VALUE for s, a in order}
    allowed = [
        (s, a) for s, a in order if state_index in ("auto", s) and action_table in ("auto", a)
    ]
    if not allowed:
        raise ValueError(f"unknown state_index {state_index!r} or action_table {action_table!r}")
    for s, a in allowed:
        need = options[f"{s}+{a}"]
        if need <= max_table_bytes:
            rejected = [
                f"{key} needs {format_bytes(options[key])}"
                for key in (f"{s2}+{a2}" for s2, a2 in order[: order.index((s, a))])
                if tuple(key.split("+")) in allowed
            ]
            why = f"{s} states × {a} actions: {_fmt_count(rows[s])} rows × {cols[a]:,} values"
            why += f" = {format_bytes(need)} fits max_table_bytes {format_bytes(max_table_bytes)}"
            if rejected:
                why += " (" + "; ".join(rejected) + ", over the cap)"
            elif state_index != "auto" or action_table != "auto":
                why += " (forced by state_index/action_table)"
            return TableLayout(
                state_index=s,  # type: ignore[arg-type]
                action_table=a,  # type: ignore[arg-type]
                n_rows=int(rows[s]),
                n_cols=int(cols[a]),
                table_bytes=int(need),
                options=options,
                reason=why + ".",
            )
    s, a = min(allowed, key=lambda sa: options[f"{sa[0]}+{sa[1]}"])
    need = options[f"{s}+{a}"]
    raise TableTooLarge(
        f"the Q table needs {format_bytes(need)} ({_fmt_count(rows[s])} {s} rows × "
        f"{cols[a]:,} {a} action values × {BYTES_PER_VALUE} bytes) but max_table_bytes is "
        f"{format_bytes(max_table_bytes)} ({max_table_bytes} bytes); lower hash_rows, k_obs or "
        "k_act, leave state_index/action_table at auto, or raise max_table_bytes "
        "(--set name=value)"
    )


# --------------------------------------------------------------------------- set-up


@dataclass(frozen=True, eq=False)
class Discretization:
    """Everything a run needs to turn observations into rows and actions into env actions."""

    encoder: StateEncoder
    grid: ActionGrid
    layout: TableLayout
    stats: ObsStats

    def notes(self, cfg: TabularConfig) -> dict[str, Any]:
        """JSON-able facts for the run record."""
        b = self.encoder.buckets
        mixed = b.mixed_radix_rows()
        return {
            "obs_bounds": cfg.obs_bounds,
            "obs_bounds_rule": (
                "[min, max] of the rollout"
                if cfg.obs_bounds == "minmax"
                else "[mean - 2 std, mean + 2 std] within [min, max] of the rollout"
            )
            + f", clipped to [-{cfg.obs_clip}, {cfg.obs_clip}]",
            "stats_steps": cfg.stats_steps,
            "stats_seed": cfg.stats_seed,
            "obs_low": b.low.tolist(),
            "obs_high": b.high.tolist(),
            "k_obs": b.k,
            "dead_obs_indices": list(b.dead),
            "mixed_radix_rows": mixed if mixed < 2**63 else f"{b.k}^{b.dim - len(b.dead)}",
            "action_low": self.grid.low.tolist(),
            "action_high": self.grid.high.tolist(),
            "k_act": self.grid.k,
            "action_values": self.grid.values.tolist(),
            "action_placement": "bucket centres: low + (j + 1/2) (high - low) / k_act",
            "state_index": self.layout.state_index,
            "action_table": self.layout.action_table,
            "n_rows": self.layout.n_rows,
            "n_cols": self.layout.n_cols,
            "table_bytes": self.layout.table_bytes,
            "layout_options_bytes": dict(self.layout.options),
            "layout_reason": self.layout.reason,
        }


def discretization(
    env: Env, cfg: TabularConfig, *, stats: ObsStats | None = None
) -> Discretization:
    """Bounds, buckets and table layout for ``env`` under ``cfg``, before any training.

    Args:
        env: the env (a ``Box`` observation and action space).
        cfg: the config.
        stats: per-index observation statistics; by default
            ``rollout_stats(env, steps=cfg.stats_steps, seed=cfg.stats_seed)``.

    Raises:
        TableTooLarge: no table layout fits ``cfg.max_table_bytes``.
        ValueError: the spaces are not bounded boxes.
    """
    if not isinstance(env.action_space, Box) or not isinstance(env.observation_space, Box):
        raise ValueError("tabular agents need Box observation and action spaces")
    if stats is None:  # the rollout imports mujoco: only when it runs (no cycle either way)
        from mjinspect.introspect.rollout import rollout_stats

        stats = rollout_stats(env, steps=cfg.stats_steps, seed=cfg.stats_seed)
    n_obs = int(np.prod(env.observation_space.shape))
    if len(stats.min) != n_obs:
        raise ValueError(f"stats have {len(stats.min)} observation indices, the env {n_obs}")
    low, high = obs_bounds(stats, method=cfg.obs_bounds, clip=cfg.obs_clip)
    buckets = ObsBuckets.from_bounds(low, high, cfg.k_obs)
    grid = ActionGrid.build(env.action_space.low, env.action_space.high, cfg.k_act)
    layout = choose_layout(
        mixed_rows=buckets.mixed_radix_rows(),
        hash_rows=cfg.hash_rows,
        act_dim=grid.dim,
        k_act=cfg.k_act,
        max_table_bytes=cfg.max_table_bytes,
        state_index=cfg.state_index,
        action_table=cfg.action_table,
    )
    encoder = StateEncoder.build(buckets, layout.state_index, hash_rows=cfg.hash_rows)
    return Discretization(encoder=encoder, grid=grid, layout=layout, stats=stats)
