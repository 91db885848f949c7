"""Observation buckets, state index (mixed radix and hashed), action grid, table layout."""

from __future__ import annotations

import os
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from mjinspect.agents import tabular
from mjinspect.agents.tabular import discretize as d

# --------------------------------------------------------------------------- reference hashing
# Written from the published algorithms (Vigna's splitmix64.c, MurmurHash3's fmix64), not from
# the module, with plain Python integers.

M64 = 2**64


def ref_splitmix64_sequence(n: int) -> list[int]:
    state, out = 0, []
    for _ in range(n):
        state = (state + 0x9E3779B97F4A7C15) % M64
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) % M64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) % M64
        out.append(z ^ (z >> 31))
    return out


def ref_fmix64(k: int) -> int:
    k ^= k >> 33
    k = (k * 0xFF51AFD7ED558CCD) % M64
    k ^= k >> 33
    k = (k * 0xC4CEB9FE1A85EC53) % M64
    return k ^ (k >> 33)


def ref_row(buckets: list[int], hash_rows: int) -> int:
    consts = ref_splitmix64_sequence(len(buckets))
    key = sum(b * c for b, c in zip(buckets, consts, strict=True)) % M64
    return ref_fmix64(key) % hash_rows


def stats_of(low, high, mean=None, std=None):
    low, high = np.asarray(low, float), np.asarray(high, float)
    return SimpleNamespace(
        min=low,
        max=high,
        mean=(low + high) / 2 if mean is None else np.asarray(mean, float),
        std=(high - low) / 4 if std is None else np.asarray(std, float),
    )


# --------------------------------------------------------------------------- bounds and buckets


def test_minmax_bounds_are_the_observed_range_clipped():
    s = stats_of([-100.0, -1.0, 3.0], [100.0, 2.0, 3.0])
    low, high = d.obs_bounds(s, method="minmax", clip=25.0)
    np.testing.assert_array_equal(low, [-25.0, -1.0, 3.0])
    np.testing.assert_array_equal(high, [25.0, 2.0, 3.0])


def test_std_bounds_are_mean_pm_two_std_within_the_range():
    s = stats_of([-10.0, 0.0], [10.0, 1.0], mean=[1.0, 0.9], std=[2.0, 1.0])
    low, high = d.obs_bounds(s, method="std", clip=25.0)
    np.testing.assert_allclose(low, [-3.0, 0.0])
    np.testing.assert_allclose(high, [5.0, 1.0])


def test_bucket_edges_and_out_of_range_values():
    b = d.ObsBuckets.from_bounds(np.array([0.0]), np.array([3.0]), 3)
    np.testing.assert_allclose(b.edges, [[1.0, 2.0]])
    obs = np.array([[-5.0], [0.0], [0.99], [1.0], [2.5], [3.0], [99.0]])
    assert b.buckets(obs)[:, 0].tolist() == [0, 0, 0, 1, 2, 2, 2]


def test_dead_index_has_one_bucket_even_for_inf_and_nan():
    b = d.ObsBuckets.from_bounds(np.array([0.0, 1.0]), np.array([1.0, 1.0]), 2)
    assert b.dead == (1,)
    assert b.counts.tolist() == [2, 1]
    assert b.mixed_radix_rows() == 2
    obs = np.array([[0.9, np.inf], [0.1, -np.inf], [0.9, np.nan]])
    assert b.buckets(obs)[:, 1].tolist() == [0, 0, 0]
    enc = d.StateEncoder.build(b, "mixed_radix", hash_rows=1)
    assert enc.keys(obs).tolist() == [1, 0, 1]


@pytest.mark.parametrize("k", [2, 3, 5])
def test_mixed_radix_round_trip_index_buckets_centres(k):
    rng = np.random.default_rng(k)
    dim = 7
    low = rng.normal(size=dim)
    high = low + rng.uniform(0.5, 3.0, size=dim)
    high[2] = low[2]  # one dead index
    b = d.ObsBuckets.from_bounds(low, high, k)
    enc = d.StateEncoder.build(b, "mixed_radix", hash_rows=1)
    assert enc.n_rows == k ** (dim - 1)
    rows = rng.integers(0, enc.n_rows, size=300)
    buckets = enc.buckets_of_row(rows)
    assert np.all(buckets[:, 2] == 0)
    centres = b.centres(buckets)
    np.testing.assert_array_equal(b.buckets(centres), buckets)
    np.testing.assert_array_equal(enc.keys(centres), rows)
    np.testing.assert_array_equal(enc.key_of_buckets(buckets), rows)
    assert [enc.key_one(c) for c in centres] == rows.tolist()
    key_fn = enc.key_function()
    assert [key_fn(c) for c in centres] == rows.tolist()
    # every row is one bucket vector: the index is a bijection onto range(n_rows)
    all_rows = np.arange(enc.n_rows)
    np.testing.assert_array_equal(enc.key_of_buckets(enc.buckets_of_row(all_rows)), all_rows)


# --------------------------------------------------------------------------- hashing


def test_hash_constants_and_finalizer_match_the_reference():
    assert [d.splitmix64(i) for i in range(5)] == ref_splitmix64_sequence(5)
    # the first output of SplitMix64 seeded with 0, as printed by the reference C program
    assert d.splitmix64(0) == 0xE220A8397B1DCDAF
    keys = [0, 1, 2**63, M64 - 1, 0x123456789ABCDEF0]
    assert [d.fmix64(k) for k in keys] == [ref_fmix64(k) for k in keys]
    arr = np.array(keys, dtype=np.uint64)
    assert d.fmix64_array(arr).tolist() == [ref_fmix64(k) for k in keys]


@pytest.mark.parametrize("k", [2, 4])
def test_hashed_rows_match_the_reference_for_observations(k):
    rng = np.random.default_rng(1)
    dim, hash_rows = 40, 1000
    b = d.ObsBuckets.from_bounds(np.zeros(dim), np.ones(dim), k)
    enc = d.StateEncoder.build(b, "hashed", hash_rows=hash_rows)
    buckets = rng.integers(0, k, size=(50, dim))
    obs = b.centres(buckets)
    rows = enc.rows(enc.keys(obs))
    assert rows.tolist() == [ref_row(list(map(int, v)), hash_rows) for v in buckets]
    assert [enc.row_one(enc.key_one(o)) for o in obs] == rows.tolist()
    assert [enc.row_one(enc.key_function()(o)) for o in obs] == rows.tolist()
    assert rows.min() >= 0 and rows.max() < hash_rows


def test_hashed_rows_are_stable_across_processes():
    code = (
        "import numpy as np\n"
        "from mjinspect.agents.tabular import discretize as d\n"
        "b = d.ObsBuckets.from_bounds(np.zeros(30), np.ones(30), 3)\n"
        "enc = d.StateEncoder.build(b, 'hashed', hash_rows=4096)\n"
        "obs = b.centres(np.arange(90).reshape(3, 30) % 3)\n"
        "print(enc.rows(enc.keys(obs)).tolist())\n"
    )
    outputs = set()
    for seed in ("0", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        outputs.add(out.stdout.strip())
    b = d.ObsBuckets.from_bounds(np.zeros(30), np.ones(30), 3)
    enc = d.StateEncoder.build(b, "hashed", hash_rows=4096)
    here = str(enc.rows(enc.keys(b.centres(np.arange(90).reshape(3, 30) % 3))).tolist())
    assert outputs == {here}


# --------------------------------------------------------------------------- actions


def test_action_buckets_sit_at_centres():
    g = d.ActionGrid.build(np.array([-1.0, 0.0]), np.array([1.0, 4.0]), 2)
    np.testing.assert_allclose(g.values, [[-0.5, 0.5], [1.0, 3.0]])
    g3 = d.ActionGrid.build(np.array([-1.0]), np.array([1.0]), 3)
    np.testing.assert_allclose(g3.values, [[-2 / 3, 0.0, 2 / 3]])


def test_joint_index_round_trip_and_table():
    g = d.ActionGrid.build(-np.ones(6), np.ones(6), 2)
    assert g.joint_size == 64  # HalfCheetah with K = 2
    idx = np.arange(64)
    np.testing.assert_array_equal(g.joint_of_buckets(g.buckets_of_joint(idx)), idx)
    table = g.joint_table()
    assert table.shape == (64, 6)
    assert len({tuple(r) for r in table.tolist()}) == 64
    # dimension 0 is the least significant digit
    np.testing.assert_array_equal(g.buckets_of_joint(np.array(1)), [1, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(table[1], [0.5, -0.5, -0.5, -0.5, -0.5, -0.5])


def test_factored_and_joint_agree_on_a_separable_table():
    """Where both fit: a joint table built as mean_i Q_i(s, a_i) acts and bootstraps alike."""
    rng = np.random.default_rng(3)
    rows, m, k = 5, 3, 3
    grid = d.ActionGrid.build(-np.ones(m), np.ones(m), k)
    qf = rng.normal(size=(rows, m, k)).astype(np.float32)
    joint_buckets = grid.buckets_of_joint(np.arange(grid.joint_size))  # (27 x 3)
    qj = qf[:, np.arange(m), joint_buckets].mean(axis=2, dtype=np.float64)  # (rows x 27)
    r = np.arange(rows)
    never = np.zeros(rows, dtype=bool)
    gj = tabular.joint_select(qj, r, never, np.zeros(rows, dtype=np.int64))
    gf = tabular.factored_select(qf, r, never, np.zeros((rows, m), dtype=np.int64))
    np.testing.assert_array_equal(grid.buckets_of_joint(gj), gf)
    np.testing.assert_array_equal(grid.joint_table()[gj], grid.actions_of_buckets(gf))
    # a Q-learning step from the same transition bootstraps on the same max over joint actions
    args = dict(
        rows=np.array([0]),
        reward=np.array([0.5]),
        discount=np.array([0.9]),
        next_rows=np.array([2]),
        explore=np.array([False]),
        alpha=np.array([1.0]),
        sarsa=False,
    )
    qj32, qf2 = np.ascontiguousarray(qj, dtype=np.float32), qf.copy()
    a_f = np.array([[1, 0, 2]])
    tabular.factored_td_step(qf2, actions=a_f, rand=np.zeros((1, m), np.int64), **args)
    tabular.joint_td_step(
        qj32, actions=grid.joint_of_buckets(a_f), rand=np.zeros(1, np.int64), **args
    )
    target = 0.5 + 0.9 * qj[2].max()
    np.testing.assert_allclose(qf2[0, np.arange(m), a_f[0]], target, rtol=1e-6)
    np.testing.assert_allclose(qj32[0, grid.joint_of_buckets(a_f)[0]], target, rtol=1e-6)


# --------------------------------------------------------------------------- layout


def test_layout_halfcheetah_is_exact_joint():
    lay = d.choose_layout(
        mixed_rows=2**17, hash_rows=2**16, act_dim=6, k_act=2, max_table_bytes=512 << 20
    )
    assert (lay.state_index, lay.action_table) == ("mixed_radix", "joint")
    assert (lay.n_rows, lay.n_cols, lay.table_bytes) == (2**17, 64, 2**17 * 64 * 4)


def test_layout_humanoid_is_hashed_and_factored_and_says_why():
    lay = d.choose_layout(
        mixed_rows=2**300, hash_rows=2**16, act_dim=17, k_act=2, max_table_bytes=512 << 20
    )
    assert (lay.state_index, lay.action_table) == ("hashed", "factored")
    assert lay.n_cols == 34
    assert "hashed+joint needs" in lay.reason and "over the cap" in lay.reason


def test_layout_prefers_hashing_states_to_factoring_actions():
    lay = d.choose_layout(
        mixed_rows=2**23, hash_rows=2**16, act_dim=7, k_act=2, max_table_bytes=512 << 20
    )
    assert (lay.state_index, lay.action_table) == ("hashed", "joint")


def test_layout_refuses_what_cannot_fit_naming_bytes_cap_and_settings():
    with pytest.raises(d.TableTooLarge) as err:
        d.choose_layout(
            mixed_rows=2**17,
            hash_rows=2**16,
            act_dim=6,
            k_act=2,
            max_table_bytes=1000,
            state_index="mixed_radix",
        )
    msg = str(err.value)
    # the smallest allowed layout: mixed radix states, factored actions (2**17 x 12 x 4 bytes)
    assert "6.0 MiB" in msg and "1000 bytes" in msg and "max_table_bytes" in msg
    assert "\n" not in msg


def test_forced_modes_are_respected():
    lay = d.choose_layout(
        mixed_rows=16,
        hash_rows=8,
        act_dim=2,
        k_act=2,
        max_table_bytes=1 << 20,
        state_index="hashed",
        action_table="factored",
    )
    assert (lay.state_index, lay.action_table, lay.n_rows, lay.n_cols) == (
        "hashed",
        "factored",
        8,
        4,
    )
