"""`mjinspect.diff.compare`: two reports aligned by meaning — observation rows, reward terms,
kwargs, model parameters."""

from __future__ import annotations

import pytest

from mjinspect.diff import (
    Comparison,
    Status,
    align_rows,
    compare,
    compare_kwargs,
    summarize_pairs,
)
from mjinspect.introspect.report import ObsRow, Target


def _row(index: int, field: str | None, entity: str | None, component: str | None, **kw):
    return ObsRow(
        index=index,
        field=field,
        element=None if field is None else index,
        entity=entity,
        entity_type=None if entity is None else "body",
        component=component,
        transform=kw.pop("transform", "identity"),
        unit=kw.pop("unit", "m"),
        dead=False,
        **kw,
    )


def test_align_rows_matches_by_source_not_index():
    a = [
        _row(0, "qpos", "torso", "z"),
        _row(1, "cinert", "world", "I_xx"),
        _row(2, "cinert", "torso", "I_xx"),
        _row(3, "qvel", "torso", "x"),
        _row(4, None, None, None, transform="unattributed", unit="-"),
    ]
    b = [
        _row(0, "qpos", "torso", "z"),
        _row(1, "cinert", "torso", "I_xx"),
        _row(2, "qvel", "torso", "x", transform="clip", clip=(-10.0, 10.0)),
        _row(3, "cfrc_ext", "torso", "torque_x"),
    ]
    pairs = align_rows(a, b)
    got = [(p.status, p.a.index if p.a else None, p.b.index if p.b else None) for p in pairs]
    assert got == [
        (Status.SAME, 0, 0),
        (Status.REMOVED, 1, None),
        (Status.SAME, 2, 1),
        (Status.CHANGED, 3, 2),
        (Status.REMOVED, 4, None),
        (Status.ADDED, None, 3),
    ]
    blocks = summarize_pairs(pairs)
    assert [(b.status, b.field, b.a_start, b.a_stop, b.b_start, b.b_stop) for b in blocks][:3] == [
        (Status.SAME, "qpos", 0, 1, 0, 1),
        (Status.REMOVED, "cinert", 1, 2, None, None),
        (Status.SAME, "cinert", 2, 3, 1, 2),
    ]


def test_compare_reports_humanoid_drops_the_world_body(tmp_path):
    """v5 dropped Humanoid's world-body rows (Gymnasium#204): 376 → 348, nothing else."""
    from mjinspect.introspect.constructor import constructor_kwargs
    from mjinspect.introspect.describe import describe_loaded
    from mjinspect.introspect.targets import load

    reports = {}
    for env_id in ("Humanoid-v4", "Humanoid-v5"):
        loaded = load(env_id, {})
        try:
            reports[env_id] = (
                describe_loaded(loaded, steps=200, sections=("observation", "reward")),
                constructor_kwargs(loaded.env),
            )
        finally:
            loaded.close()
    (a, ka), (b, kb) = reports["Humanoid-v4"], reports["Humanoid-v5"]
    c = compare(a, b, kwargs_a=ka, kwargs_b=kb)
    assert (c.obs_size_a, c.obs_size_b) == (376, 348)
    only_v4 = [p.a for p in c.pairs if p.status == Status.REMOVED]
    assert c.status_count(Status.SAME) == 348 and c.status_count(Status.ADDED) == 0
    assert {r.entity for r in only_v4} == {"world", "root"}
    assert {r.field for r in only_v4} == {"cinert", "cvel", "qfrc_actuator", "cfrc_ext"}
    renamed = {(t.key_a, t.key_b) for t in c.terms if t.status == Status.RENAMED}
    assert ("reward_linvel", "reward_forward") in renamed
    kw = {k.name: k for k in c.kwargs}
    assert kw["include_cinert_in_observation"].status == Status.ADDED
    assert kw["ctrl_cost_weight"].status is Status.SAME


def test_compare_kwargs_by_repr():
    diffs = {d.name: d for d in compare_kwargs({"a": 1, "b": (0, 1)}, {"a": 1.5, "c": None})}
    assert (diffs["a"].status, diffs["a"].a, diffs["a"].b) == ("changed", "1", "1.5")
    assert diffs["b"].status == Status.REMOVED and diffs["c"].status == Status.ADDED


def test_status_count_refuses_a_status_that_does_not_exist():
    a = [_row(0, "qpos", "torso", "z")]
    pairs = align_rows(a, a)
    ta, tb = Target("env", "a"), Target("env", "b")
    c = Comparison(ta, tb, 1, 1, 0, 0, (), pairs, (), (), None, None, (), (), ())
    assert c.status_count("same") == 1 and c.status_count(Status.ADDED) == 0
    with pytest.raises(ValueError, match="only_a"):
        c.status_count("only_a")
