"""Every buildable v4/v5 id describes in every format; the JSON validates against the shipped schema."""

from __future__ import annotations

import json

import gymnasium as gym
import jsonschema
import pytest
from conftest import BUILDABLE, describe
from typer.testing import CliRunner

from mjinspect.cli import app
from mjinspect.introspect.versions import versions
from mjinspect.render.jsonout import describe_json
from mjinspect.render.markdown import describe_markdown
from mjinspect.render.terminal import render
from mjinspect.schema import shipped_schema

SCHEMA = shipped_schema()


@pytest.mark.parametrize("env_id", BUILDABLE)
def test_describe_every_env_every_format(env_id):
    report = describe(env_id, steps=300)
    data = json.loads(describe_json(report))
    jsonschema.validate(data, SCHEMA)
    assert data["target"] == {
        "kind": "env",
        "id": env_id,
        "kwargs": {},
        "entry_point": report.target.entry_point,
        "warnings": list(report.target.warnings),
        "physics": "env.unwrapped.model",
        # MuJoCo steps per env.step, counted: the env's own frame_skip
        "substeps": gym.make(env_id).unwrapped.frame_skip,
    }
    assert data["versions"] == versions()  # which keys: test_describe.py
    obs, act = data["observation"], data["action"]
    assert obs["size"] == len(obs["rows"]) and obs["verification"]["ok"]
    assert act["size"] == len(act["rows"]) == len(data["model"]["actuators"])
    md = describe_markdown(report)
    assert f"# {env_id}" in md and "## Observation layout" in md and "## Reward" in md
    from io import StringIO

    from rich.console import Console

    console = Console(file=StringIO(), width=160)
    render(report, console)
    assert "Observation layout" in console.file.getvalue()


def test_describe_cli_json_with_kwargs_validates():
    result = CliRunner().invoke(
        app,
        ["describe", "Ant-v4", "--kw", "use_contact_forces=True", "-f", "json", "--steps", "200"],
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    jsonschema.validate(data, SCHEMA)
    assert data["target"]["kwargs"] == {"use_contact_forces": True}
    assert data["observation"]["size"] == 111  # the paper's 111
