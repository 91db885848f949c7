"""The CLI through typer's CliRunner: every error path is one line and exit code 2."""

from __future__ import annotations

import json
import os

import pytest
from typer.testing import CliRunner

from mjinspect.cli import app

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, list(args))


def one_error_line(result) -> str:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    return lines[0]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["describe", "Antt-v5"], "Did you mean Ant-v5"),
        (["describe", "Ant-v2"], "needs mujoco-py"),
        (["describe", "HalfCheetah-v3"], "use HalfCheetah-v4 or HalfCheetah-v5"),
        (["describe", "CartPole-v1"], "is not a MuJoCo env"),
        (["describe", "Pusher-v4"], "mujoco<3"),
        (["describe", "Ant-v5", "--kw", "ctrl_cost_weigt=1"], "Did you mean 'ctrl_cost_weight'"),
        (["describe", "Ant-v5", "--kw", "ctrl_cost_weight=abc"], "expects float, got str"),
        (["describe", "Ant-v5", "--kw", "healthy_z_range=0.5"], "expects tuple[float, float]"),
        (["describe", "Ant-v5", "--kw", "terminate_when_unhealthy=1"], "expects bool"),
        (["describe", "Ant-v5", "--kw", "novalue"], "write name=value"),
        (["describe", "missing/model.xml"], "no such file"),
        (["describe", "Ant-v5", "--import", "no_such_module_xyz"], "could not import"),
        (["obs", "Ant-v4", "27"], "out of range"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, expected):
    line = one_error_line(run(*args))
    assert expected in line


def test_malformed_mjcf_reports_mujoco_message_with_line(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco>\n<worldbody>\n<geom size='x'/>\n</worldbody>\n</mujoco>\n")
    line = one_error_line(run("describe", str(bad)))
    assert "bad format in attribute 'size'" in line and "line 3" in line
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body>")
    assert "XML" in one_error_line(run("describe", str(broken)))


def test_unwritable_output(tmp_path):
    line = one_error_line(
        run("describe", "Ant-v4", "--model-only", "-o", str(tmp_path / "no" / "x.json"))
    )
    assert "does not exist" in line
    assert "is a directory" in one_error_line(
        run("describe", "Ant-v4", "--model-only", "-o", str(tmp_path))
    )
    if os.geteuid() != 0:  # root can write anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        assert "not writable" in one_error_line(run("describe", "Ant-v4", "-o", str(ro / "x.md")))


def test_kwargs_for_a_file_are_refused(sink_path):
    assert "env ids only" in one_error_line(run("describe", str(sink_path), "--kw", "a=1"))


def test_list_shows_every_mujoco_id_and_why_some_do_not_build():
    result = run("list", "--format", "json")
    assert result.exit_code == 0, result.output
    rows = {r["id"]: r for r in json.loads(result.stdout)}
    assert rows["Ant-v5"]["obs_dim"] == 105 and rows["Ant-v4"]["obs_dim"] == 27
    assert rows["Humanoid-v4"]["action_dim"] == 17 and rows["Hopper-v5"]["dt"] == pytest.approx(
        0.008
    )
    assert not rows["Ant-v3"]["buildable"] and "mujoco-py" in rows["Ant-v3"]["reason"]
    assert not rows["Pusher-v4"]["buildable"]
    assert sum(r["buildable"] for r in rows.values()) == 21
    assert "CartPole-v1" not in rows
    text = run("list").stdout
    assert "Ant-v5" in text and "not buildable" in text


def test_describe_file_all_formats(sink_path, tmp_path):
    out = tmp_path / "sink.json"
    result = run("describe", str(sink_path), "--format", "json", "--output", str(out))
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["target"]["kind"] == "file" and data["observation"] is None
    assert [j["type"] for j in data["model"]["joints"]] == ["free", "ball", "slide", "hinge"]
    md = run("describe", str(sink_path), "--format", "markdown")
    assert md.exit_code == 0 and "| 3 | elbow |" in md.stdout and "## Tendons" in md.stdout
    rich = run("describe", str(sink_path))
    assert rich.exit_code == 0 and "slide_x" in rich.stdout and "Body tree" in rich.stdout


def test_names_with_markup_render_inert(tmp_path):
    xml = tmp_path / "evil.xml"
    xml.write_text(
        '<mujoco><worldbody><body name="&lt;script&gt;alert(1)&lt;/script&gt;">'
        '<joint name="a|b*c*_d_[x](y)"/><geom size=".1"/></body></worldbody></mujoco>'
    )
    md = run("describe", str(xml), "--format", "markdown").stdout
    assert "<script>" not in md and "&lt;script&gt;" in md
    assert r"a\|b\*c\*\_d\_\[x\](y)" in md
    rich = run("describe", str(xml)).stdout
    assert "<script>alert(1)</script>" in rich  # shown literally, not swallowed as markup
    assert "[x](y)" in rich


def test_help_for_every_command():
    for command in ("list", "describe", "obs", "schema"):
        result = run(command, "--help")
        assert result.exit_code == 0 and "Usage" in result.stdout
    assert run("--version").stdout.startswith("mjinspect ")
