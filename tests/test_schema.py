"""The shipped JSON Schema is the generated one, and describe's JSON validates against it."""

from __future__ import annotations

import json

import jsonschema
import pytest
from typer.testing import CliRunner

from mjinspect.cli import app
from mjinspect.schema import describe_schema, shipped_schema


def test_shipped_schema_is_current():
    assert shipped_schema() == describe_schema(), (
        "regenerate: python -m mjinspect.schema describe > mjinspect/schema/describe.schema.json"
    )


def test_schema_is_valid_and_documents_the_keys():
    schema = shipped_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    assert {"target", "versions", "model", "observation", "action", "reward"} <= set(
        schema["properties"]
    )
    model = schema["$defs"]["ModelReport"]["properties"]
    assert {"bodies", "joints", "actuators", "tendons", "sensors", "options"} <= set(model)
    row = schema["$defs"]["ObsRow"]["properties"]
    assert {
        "index",
        "field",
        "element",
        "entity",
        "entity_type",
        "component",
        "transform",
        "unit",
        "dead",
        "clip",
        "minus",
    } <= set(row)
    assert "description" in row["element"]


def test_file_report_validates(sink_path):
    out = CliRunner().invoke(app, ["describe", str(sink_path), "--format", "json"])
    assert out.exit_code == 0
    jsonschema.validate(json.loads(out.stdout), shipped_schema())


def test_schema_rejects_a_wrong_report(sink_path):
    out = CliRunner().invoke(app, ["describe", str(sink_path), "--format", "json"])
    data = json.loads(out.stdout)
    data["model"]["joints"][0]["qpos_adr"] = "zero"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, shipped_schema())
