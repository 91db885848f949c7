"""The public API: mjinspect.describe, mjinspect.layout and the Layout it returns."""

from __future__ import annotations

import csv
import io
import json
import re
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import BUILDABLE, use_package
from make_obs_names import FIXTURE, current_names

import mjinspect
from mjinspect import api
from mjinspect.diff import Status, align_rows
from mjinspect.introspect.report import EnvReport, ObsRow

SAFE = re.compile(r"[A-Za-z0-9_:+\-]+(\.[A-Za-z0-9_:+\-]+)*(~\d+)?")


def make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs)


# --------------------------------------------------------------------------- the package


def test_the_package_exports_the_api_lazily():
    code = (
        "import sys, mjinspect; assert 'mujoco' not in sys.modules, 'imported eagerly'; "
        "assert callable(mjinspect.layout) and callable(mjinspect.describe); "
        "import mjinspect.introspect.describe, mjinspect.columns; assert callable(mjinspect.describe); "
        "print(sorted(mjinspect.__all__))"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    names = set(eval(out.stdout))  # noqa: S307 - our own printed list
    assert {"describe", "layout", "Layout", "EnvReport", "ObsRow", "UserError"} <= names
    for name in names - {"__version__"}:
        assert getattr(mjinspect, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        mjinspect.nothing  # noqa: B018


def test_describe_is_cached_on_disk_keyed_on_model_and_kwargs(tmp_path, monkeypatch):
    first = mjinspect.describe("InvertedPendulum-v5", steps=50, cache=tmp_path)
    assert isinstance(first, EnvReport) and first.observation.size == 4
    assert len(list((tmp_path / "reports").glob("*.json"))) == 1

    def refuse(*args, **kwargs):
        raise AssertionError("described again although cached")

    monkeypatch.setattr("mjinspect.introspect.describe.describe_loaded", refuse)
    again = mjinspect.describe("InvertedPendulum-v5", steps=50, cache=tmp_path)
    assert again == first
    with pytest.raises(AssertionError, match="described again"):  # other kwargs: another key
        mjinspect.describe(
            "InvertedPendulum-v5", kwargs={"reset_noise_scale": 0.1}, steps=50, cache=tmp_path
        )


def test_describe_rejects_bad_input_in_one_line():
    from mjinspect.errors import UserError

    with pytest.raises(UserError, match="Ant-v5") as err:
        mjinspect.describe("Ant-v55", cache=False)
    assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="unknown report section 'stat'"):
        mjinspect.describe("Ant-v5", sections=["stat"], cache=False)


# --------------------------------------------------------------------------- names


def test_names_are_unique_csv_safe_and_the_committed_fixture():
    # The fixture holds every name of every v4/v5 id: a change of name fails here until
    # tests/make_obs_names.py is run on purpose (and the JSON diff shows what moved).
    committed = json.loads(FIXTURE.read_text())
    now = current_names()
    assert sorted(committed) == sorted(BUILDABLE)
    for env_id in BUILDABLE:
        names = now[env_id]
        assert len(set(names)) == len(names), env_id
        assert all(SAFE.fullmatch(n) for n in names), [n for n in names if not SAFE.fullmatch(n)]
        assert names == committed[env_id], f"{env_id}: names changed; see tests/make_obs_names.py"


@pytest.mark.parametrize(
    ("index", "name"),
    [(0, "qpos.root.z"), (1, "qpos.root.qw"), (13, "qvel.root.lin_x"), (27, "cfrc_ext.torso.torque_x"),
     (32, "cfrc_ext.torso.force_z"), (104, "cfrc_ext.body_13_child_of_aux_4.force_z")],
)  # fmt: skip
def test_names_say_what_the_rows_read(index, name):
    lay = mjinspect.layout("Ant-v5")
    assert lay.names[index] == name
    row = lay.rows[index]  # an unnamed body's label, "body 13 (child of aux_4)", made CSV-safe
    assert name.split(".")[0] == row.field
    assert re.sub(r"[^A-Za-z0-9_:+\-]+", "_", row.entity).strip("_") == name.split(".")[1]


@pytest.mark.parametrize("task", ["Ant", "Humanoid", "HalfCheetah", "Hopper", "Reacher", "Swimmer"])
def test_the_same_meaning_has_the_same_name_in_v4_and_v5(task):
    # v4 and v5 rows matched by what they read (the diff's alignment) carry one name, so two
    # layouts join by name; rows only on one side have names the other side does not use
    a, b = mjinspect.layout(f"{task}-v4"), mjinspect.layout(f"{task}-v5")
    name_a = dict(zip(a.rows, a.names, strict=True))
    name_b = dict(zip(b.rows, b.names, strict=True))
    matched = 0
    for pair in align_rows(a.rows, b.rows):
        if pair.status in (Status.SAME, Status.CHANGED):
            assert name_a[pair.a] == name_b[pair.b]
            matched += 1
        elif pair.a is not None:
            assert name_a[pair.a] not in b.names
        else:
            assert name_b[pair.b] not in a.names
    assert matched >= min(a.size, b.size) - 6  # Humanoid-v4's world-body rows are v4 only


def test_ant_v4_with_contact_forces_joins_ant_v5_by_name():
    v4 = mjinspect.layout("Ant-v4", kwargs={"use_contact_forces": True})
    v5 = mjinspect.layout("Ant-v5")
    # v4's optional contact forces are v5's plus the world body's six, which v5 dropped
    assert v4.size == 111 and set(v5.names) <= set(v4.names)
    only_v4 = [n for n in v4.names if n not in v5.names]
    assert only_v4 == [f"cfrc_ext.world.{c}" for c in
                       ("torque_x", "torque_y", "torque_z", "force_x", "force_y", "force_z")]  # fmt: skip
    assert v4.select(entity="world").tolist() == list(range(27, 33))


def test_names_of_a_dict_observation_carry_the_key():
    use_package("gymnasium_robotics")
    lay = mjinspect.layout("PointMaze_UMaze-v3")
    assert lay.names == (
        "achieved_goal.qpos.ball_x", "achieved_goal.qpos.ball_y",
        "desired_goal.goal.0", "desired_goal.goal.1",
        "observation.qpos.ball_x", "observation.qpos.ball_y",
        "observation.qvel.ball_x", "observation.qvel.ball_y",
    )  # fmt: skip
    assert lay.select(key="desired_goal").tolist() == [2, 3]
    assert [(s.name, s.start, s.stop) for s in lay.slices(by="key")] == [
        ("achieved_goal", 0, 2), ("desired_goal", 2, 4), ("observation", 4, 8),
    ]  # fmt: skip
    with pytest.raises(ValueError, match=r"no key 'goal'.*achieved_goal, desired_goal"):
        lay.select(key="goal")


def test_every_row_kind_gets_a_name_from_its_meaning():
    from mjinspect.columns import column_names
    from mjinspect.introspect.report import Derivation, Minus, Term

    def row(i, transform, **kw):
        base = {"field": None, "element": None, "entity": None, "entity_type": None,
                "component": None, "unit": "-", "dead": False}  # fmt: skip
        return ObsRow(index=i, transform=transform, **{**base, **kw})

    rows = [
        row(0, "sin", field="qpos", element=1, entity="hinge", component="angle"),
        row(1, "difference", field="site_xpos", element=6, entity="object0", component="x",
            minus=Minus(field="site_xpos", element=3, entity="robot0:grip")),
        row(2, "derived", entity="ball", component="x in the frame of torso",
            derivation=Derivation("relative", "body", 3, "ball", 0, "body", 1, "torso")),
        row(3, "derived", entity="peg", component="qx (xyzw)",
            derivation=Derivation("quaternion", "site", 2, "peg head", 0, axes="xyzw")),
        row(4, "attribute", source="goal['bottom burner'][0]"),
        row(5, "previous", source="obs[1]"),
        row(6, "constant", offset=0.0),
        row(7, "unattributed", note="why"),
        row(8, "linear", terms=(Term("site_xpos", 0, "a", "x", 2.0), Term("site_xpos", 3, "b", "x", -2.0))),
        row(9, "indicator", field="qpos", element=2, entity="door", component="angle", threshold=1.0),
        row(10, "identity", field="qpos", element=1, entity="hinge", component="angle"),
        row(11, "identity", field="qpos", element=1, entity="hinge", component="angle"),
    ]  # fmt: skip
    assert column_names(rows) == (
        "qpos.hinge.sin",
        "site_xpos.object0-robot0:grip.x",
        "pos_in_torso.ball.x",
        "quat.peg_head.qx",
        "goal.bottom_burner.0",
        "prev.site_xpos.object0-robot0:grip.x",
        "const.6",
        "unattributed.7",
        "site_xpos.a-b.x",
        "qpos.door.gt_1",
        "qpos.hinge",
        "qpos.hinge~2",
    )


# --------------------------------------------------------------------------- select / slices


@pytest.mark.parametrize(
    "env_id", ["Ant-v5", "Humanoid-v5", "Reacher-v5", "InvertedDoublePendulum-v5"]
)
def test_select_and_slices_agree_with_the_rows(env_id):
    lay = mjinspect.layout(env_id)
    rows = lay.rows
    for field in {r.field for r in rows if r.field}:
        want = [i for i, r in enumerate(rows) if r.field == field]
        assert lay.select(field=field).tolist() == want
    for s in lay.slices():
        assert len({rows[i].field for i in range(s.start, s.stop)}) == 1
        assert s.names == lay.names[s.start : s.stop]
    cover = [i for s in lay.slices() for i in range(s.start, s.stop)]
    assert cover == list(range(lay.size))  # contiguous, in order, every index once
    for s in lay.slices(by="entity"):
        assert len({(rows[i].field, rows[i].entity) for i in range(s.start, s.stop)}) == 1
    entity, component = rows[-1].entity, rows[-1].component
    both = lay.select(entity=entity, component=component)
    assert all(rows[i].entity == entity and rows[i].component == component for i in both)
    pattern = lay.names[-1].rsplit(".", 1)[0] + ".*"
    assert lay.select(name=pattern).tolist() == [
        i for i, n in enumerate(lay.names) if n.startswith(pattern[:-1])
    ]
    dead, idle = lay.dead, lay.idle
    assert lay.mask(dead=True).tolist() == dead.tolist()
    assert [r.dead for r in rows] == dead.tolist() and [r.idle for r in rows] == idle.tolist()
    assert not (dead & idle).any()


def test_ant_v5_contact_forces_of_the_torso_and_the_idle_columns():
    lay = mjinspect.layout("Ant-v5")
    assert lay.select(field="cfrc_ext", entity="torso").tolist() == list(range(27, 33))
    assert [(s.name, s.start, s.stop) for s in lay.slices()] == [
        ("qpos", 0, 13), ("qvel", 13, 27), ("cfrc_ext", 27, 105),
    ]  # fmt: skip
    stats = mjinspect.describe("Ant-v5").stats  # the same seeded 1000-step rollout
    assert not lay.dead.any()  # every Ant body can touch the floor: nothing is proved dead
    assert lay.idle.tolist() == (np.asarray(stats.min) == np.asarray(stats.max)).tolist()
    assert 0 < lay.idle.sum() < 78 and lay.select(idle=True).min() >= 27
    assert (lay.idle_steps, lay.idle_resets) == (1000, 11)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"field": "cfrc_ex"}, r"no field 'cfrc_ex' in this layout; did you mean 'cfrc_ext'\?"),
        ({"entity": "torsoo"}, r"no entity 'torsoo'.*'torso'"),
        ({"component": "torque"}, r"no component 'torque'.*torque_x"),
        ({"key": "observation"}, r"no key 'observation': this observation is a Box, not a Dict"),
        ({"name": "nothing.*"}, r"no column 'nothing\.\*'"),
        ({"field": "qpos", "entity": "hip_1", "component": "qw"}, r"matches no column"),
    ],
)
def test_every_selection_error_is_one_value_error_naming_what_exists(kwargs, message):
    lay = mjinspect.layout("Ant-v5")
    with pytest.raises(ValueError, match=message) as err:
        lay.select(**kwargs)
    assert "\n" not in str(err.value)


def test_index_take_explain_and_the_records():
    lay = mjinspect.layout("Ant-v5")
    assert lay.index("cfrc_ext.torso.torque_x") == 27
    with pytest.raises(ValueError, match="did you mean 'cfrc_ext.torso.torque_x'"):
        lay.index("cfrc_ext.torso.torquex")
    with pytest.raises(ValueError, match=r"index 105 is out of range.*0\.\.104"):
        lay.explain(105)
    sub = lay.take([27, 0])
    assert sub.names == ("cfrc_ext.torso.torque_x", "qpos.root.z")
    assert sub.dead.tolist() == lay.dead[[27, 0]].tolist()
    assert sub.idle.tolist() == lay.idle[[27, 0]].tolist()
    with pytest.raises(ValueError, match="given twice"):
        lay.take([1, 1])
    assert lay.explain(27).startswith("obs[27] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso")
    records = lay.to_records()
    assert [r["name"] for r in records] == list(lay.names)
    assert records[27]["explain"] == lay.explain(27)
    parsed = list(csv.DictReader(io.StringIO(lay.to_csv())))
    assert len(parsed) == 105 and parsed[27]["name"] == "cfrc_ext.torso.torque_x"
    assert parsed[27]["field"] == "cfrc_ext" and parsed[27]["dead"] == "False"
    assert parsed[33]["idle"] == "True" and parsed[33]["dead_rule"] == ""
    frame = lay.to_dict(np.zeros((3, 105)))
    assert list(frame) == list(lay.names) and frame["qpos.root.z"].shape == (3,)
    with pytest.raises(ValueError, match="last axis has 27 values"):
        lay.to_dict(np.zeros(27))


# --------------------------------------------------------------------------- live envs and cache


def _rollout(env: gym.Env, steps: int = 60, seed: int = 3) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [np.asarray(gym.spaces.flatten(env.observation_space, obs))]
    for _ in range(steps):
        a = rng.uniform(env.action_space.low, env.action_space.high)
        obs, _, term, trunc, _ = env.step(a)
        out.append(np.asarray(gym.spaces.flatten(env.observation_space, obs)))
        if term or trunc:
            obs, _ = env.reset()
    return out


def test_layout_of_a_live_env_leaves_it_as_it_was(tmp_path):
    env, twin = make("Hopper-v5"), make("Hopper-v5")
    env.reset(seed=5)
    twin.reset(seed=5)
    for _ in range(7):
        env.step(env.action_space.sample() * 0)
        twin.step(twin.action_space.sample() * 0)
    lay = mjinspect.layout(env, cache=tmp_path)
    assert lay.idle.shape == (11,)  # the rollout ran, on a copy
    a, b = _rollout(env, seed=9), _rollout(twin, seed=9)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_a_cached_layout_is_reused_checked_and_rederived_when_stale(tmp_path, monkeypatch):
    import dataclasses
    import pickle

    import mjinspect.introspect.observation as observation

    env = make("Walker2d-v5")
    env.reset(seed=0)
    first = mjinspect.layout(env, cache=tmp_path)
    first.idle  # noqa: B018 - the rollout's mask goes into the cache entry too
    (entry,) = (tmp_path / "layouts").glob("*.pickle")
    report, (idle, resets) = pickle.loads(entry.read_bytes())
    assert report.size == first.size and report.rows[0].field == first.rows[0].field
    assert idle.tolist() == first.idle.tolist() and resets == first.idle_resets > 1
    calls = []
    real = observation.observation_report
    monkeypatch.setattr(
        observation, "observation_report", lambda *a, **k: calls.append(1) or real(*a, **k)
    )
    again = mjinspect.layout(env, cache=tmp_path)
    assert calls == [] and again.names == first.names and again.idle.tolist() == first.idle.tolist()
    # a cache entry that no longer rebuilds the observation is derived again, not trusted
    rows = list(report.rows)
    rows[0], rows[1] = dataclasses.replace(rows[1], index=0), dataclasses.replace(rows[0], index=1)
    entry.write_bytes(pickle.dumps((dataclasses.replace(report, rows=tuple(rows)), (idle, resets))))
    fixed = mjinspect.layout(env, cache=tmp_path)
    assert calls == [1] and fixed.names == first.names
    entry.write_bytes(b"not a pickle")
    assert mjinspect.layout(env, cache=tmp_path).names == first.names and calls == [1, 1]
    entry.write_bytes(pickle.dumps({"something": "else"}))
    assert mjinspect.layout(env, cache=tmp_path).names == first.names and calls == [1, 1, 1]


def test_the_cache_key_follows_constructor_kwargs(tmp_path):
    plain = mjinspect.layout("HalfCheetah-v5", cache=tmp_path)
    wide = mjinspect.layout(
        "HalfCheetah-v5",
        kwargs={"exclude_current_positions_from_observation": False},
        cache=tmp_path,
    )
    assert plain.size == 17 and wide.size == 18 and wide.names[0] == "qpos.rootx"
    assert len(list((tmp_path / "layouts").glob("*.pickle"))) == 2


def test_layout_refuses_what_it_cannot_follow():
    with pytest.raises(ValueError, match="kwargs apply to an env id"):
        mjinspect.layout(make("Hopper-v5"), kwargs={"a": 1})
    stacked = gym.wrappers.FrameStackObservation(make("Hopper-v5"), 2)
    with pytest.raises(
        ValueError, match="FrameStackObservation changes the observation from 11 to 22"
    ):
        mjinspect.layout(stacked)
    with pytest.raises(ValueError, match="takes a Gymnasium env or an env id"):
        mjinspect.layout(42)
    normalized = gym.wrappers.NormalizeObservation(make("Hopper-v5"))
    assert mjinspect.layout(normalized).names == mjinspect.layout("Hopper-v5").names


# --------------------------------------------------------------------------- docs


def test_the_docstring_examples_run():
    import doctest

    import mjinspect.api
    import mjinspect.columns
    import mjinspect.wrappers

    for module in (mjinspect.api, mjinspect.columns, mjinspect.wrappers):
        result = doctest.testmod(
            module, globs={"mjinspect": mjinspect}, optionflags=doctest.ELLIPSIS
        )
        assert result.attempted > 0 and result.failed == 0, module.__name__


def test_obs_prints_names_csv_and_json():
    from tests.cli.test_cli import run

    names = run("obs", "Reacher-v5", "--format", "names", "--steps", "100")
    assert names.exit_code == 0 and names.stdout.splitlines() == list(
        mjinspect.layout("Reacher-v5").names
    )
    table = list(
        csv.DictReader(
            io.StringIO(run("obs", "Reacher-v5", "--format", "csv", "--steps", "100").stdout)
        )
    )
    assert [r["name"] for r in table][8:] == ["xpos.fingertip-target.x", "xpos.fingertip-target.y"]
    picked = json.loads(run("obs", "Ant-v5", "27", "--format", "json", "--steps", "100").stdout)
    assert picked[0]["name"] == "cfrc_ext.torso.torque_x" and picked[0]["flat_index"] == 27
    assert picked[0]["clip"] == [-1.0, 1.0]
    one = run("obs", "Ant-v5", "27", "--format", "names")
    assert one.stdout == "cfrc_ext.torso.torque_x\n"
    _ = api  # the module is part of the public surface checked above
