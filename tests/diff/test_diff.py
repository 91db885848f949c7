"""`mjinspect diff`: changes by meaning, empty for identical targets, documented JSON.

`mjinspect.diff.diff` compares (data); `mjinspect.render.diff.diff_report` is the document the
command prints, with each entry's transform in words."""

from __future__ import annotations

import json

import jsonschema
from typer.testing import CliRunner

from mjinspect.cli import app
from mjinspect.diff import Status, diff
from mjinspect.render.diff import DiffReport, diff_report
from mjinspect.schema import diff_schema, shipped_schema

runner = CliRunner()


def report(target_a: str, target_b: str, **kwargs) -> DiffReport:
    return diff_report(diff(target_a, target_b, **kwargs))


def test_identical_targets_give_an_empty_diff_and_exit_0():
    result = runner.invoke(app, ["diff", "Hopper-v5", "Hopper-v5", "--exit-code"])
    assert result.exit_code == 0 and "No differences" in result.stdout
    c = diff("Hopper-v5", "Hopper-v5")
    assert c.identical and c.observation == () and c.changes == ()
    assert {p.status for p in c.pairs} == {Status.SAME} and len(c.pairs) == 11


def test_ant_v4_to_v5_adds_the_clipped_contact_forces():
    d = report("Ant-v4", "Ant-v5")
    assert d.obs_size == (27, 105) and not d.identical
    added = [o for o in d.observation if o.status == "added"]
    assert len(added) == 78 and {o.field for o in added} == {"cfrc_ext"}
    assert (
        added[0].b_index == 27 and added[0].entity == "torso" and added[0].component == "torque_x"
    )
    assert added[0].b_how == "clip [-1, 1], N·m"
    # the 27 shared entries keep their index: nothing else is reported for them
    assert all(o.status == "added" for o in d.observation)
    kw = {c.item: c for c in d.changes if c.section == "kwarg"}
    assert kw["use_contact_forces"].b is None and kw["include_cfrc_ext_in_observation"].a is None
    assert any(c.section == "reward" and c.item == "reward_contact" for c in d.changes)


def test_kwarg_moves_indices_old_to_new():
    c = diff(
        "HalfCheetah-v5",
        "HalfCheetah-v5",
        kwargs_b={"exclude_current_positions_from_observation": False},
    )
    moved = c.observation[1]
    assert moved.status is Status.MOVED and moved.a is not None and moved.b is not None
    assert (moved.a.entity, moved.a.index, moved.b.index) == ("rootz", 0, 1)
    d = diff_report(c)
    assert d.obs_size == (17, 18)
    assert [(o.status, o.a_index, o.b_index, o.entity) for o in d.observation[:2]] == [
        ("added", None, 0, "rootx"),
        ("moved", 0, 1, "rootz"),
    ]
    assert sum(o.status == "moved" for o in d.observation) == 17


def test_transform_and_parameter_changes(tmp_path):
    d = report(
        "Ant-v5",
        "Ant-v5",
        kwargs_b={"contact_force_range": (-0.5, 2.0), "ctrl_cost_weight": 0.1, "frame_skip": 10},
    )
    changed = [o for o in d.observation if o.status == "changed"]
    assert len(changed) == 78 and changed[0].a_how == "clip [-1, 1], N·m"
    assert changed[0].b_how == "clip [-0.5, 2], N·m"
    items = {(c.section, c.item, c.attribute): c for c in d.changes}
    assert items[("option", "options", "frame_skip")].b == 10
    assert items[("option", "options", "dt")].b == 0.1
    assert items[("kwarg", "ctrl_cost_weight", "value")].b == 0.1
    assert items[("reward", "reward_ctrl", "changed")].b["weight"] == 0.1


def test_env_against_its_own_model_file():
    import gymnasium as gym

    env = gym.make("Hopper-v5")
    path = env.unwrapped.fullpath
    env.close()
    d = report("Hopper-v5", path)
    assert d.obs_size == (11, None)
    items = {(c.section, c.item, c.attribute) for c in d.changes}
    assert ("option", "options", "frame_skip") in items  # the file has no env around it
    assert not any(c.section == "joint" for c in d.changes)  # same joints, same parameters
    assert not any(c.section == "body" for c in d.changes)


def test_json_form_follows_the_shipped_schema():
    assert shipped_schema("diff") == diff_schema()
    result = runner.invoke(app, ["diff", "Ant-v4", "Ant-v5", "-f", "json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    jsonschema.validate(data, shipped_schema("diff"))
    assert data["obs_size"] == [27, 105]
    assert runner.invoke(app, ["diff", "Ant-v4", "Ant-v5", "--exit-code"]).exit_code == 1
    md = runner.invoke(app, ["diff", "Ant-v4", "Ant-v5", "-f", "markdown"]).stdout
    assert "| added | - | 27 | cfrc\\_ext | torso | torque\\_x |" in md


def test_bad_targets_are_one_line_errors():
    result = runner.invoke(app, ["diff", "Ant-v5", "Antt-v5"])
    assert result.exit_code == 2 and result.stderr.startswith("error: unknown env id 'Antt-v5'")
    result = runner.invoke(app, ["diff", "Ant-v5", "Ant-v5", "--kw-b", "nope=1"])
    assert result.exit_code == 2 and "has no kwarg 'nope'" in result.stderr
