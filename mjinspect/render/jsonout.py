"""JSON output: one object per report, following ``mjinspect/schema/describe.schema.json``."""

from __future__ import annotations

import json

from mjinspect.introspect.report import EnvReport, to_jsonable


def describe_json(report: EnvReport) -> str:
    return json.dumps(to_jsonable(report), indent=2, ensure_ascii=False) + "\n"
