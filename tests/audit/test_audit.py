"""The audit of an env's documentation: the docstring parser on every Gymnasium v4/v5 and
documented Gymnasium-Robotics docstring, planted errors in copies of a real docstring, the
issue's known disagreements, the JSON schema and the command line.

Truths come from the committed site reports (``site/reports``), so no env is described here
except by the CLI tests (through mjinspect's report cache).
"""

from __future__ import annotations

import dataclasses
import json
from functools import cache
from pathlib import Path

import jsonschema
import pytest
from conftest import one_error_line, use_package
from gymnasium.envs.registration import load_env_creator, registry
from typer.testing import CliRunner

from mjinspect.audit import AuditStatus, FindingKind, audit_of, audit_report, documentation
from mjinspect.audit import docstring as ds
from mjinspect.cli import app
from mjinspect.introspect.report import EnvReport, from_jsonable, to_jsonable
from mjinspect.introspect.targets import stock_env_ids
from mjinspect.schema import audit_schema, shipped_schema

ROOT = Path(__file__).resolve().parents[2]
REPORTS = ROOT / "site" / "reports"
AUDITED_TABLES = ("observation", "action", "arguments")


@cache
def committed(env_id: str) -> EnvReport | None:
    slug = env_id.replace("/", "_")
    for path in REPORTS.glob(f"*/{slug}.json"):
        return from_jsonable(EnvReport, json.loads(path.read_text()))
    return None


def _robotics_documented() -> list[str]:
    """One id per Gymnasium-Robotics env class that has a docstring of its own."""
    use_package("gymnasium_robotics")
    seen, out = set(), []
    for env_id, spec in registry.items():
        ep = spec.entry_point
        if not isinstance(ep, str) or not ep.startswith("gymnasium_robotics") or ep in seen:
            continue
        seen.add(ep)
        cls = load_env_creator(ep)
        if isinstance(cls, type) and (vars(cls).get("__doc__") or "").strip():
            out.append(env_id)
    return out


def _rows_accounted(env_id: str) -> AuditStatus:
    """Every row of every audited table is read or listed as unparsed, with its text; a
    docstring with no Num/Parameter table is "no claims", never audited."""
    spec = registry[env_id]
    docs = documentation(spec.entry_point, env_id)
    assert docs.doc, f"{env_id}: no docstring found"
    parsed = ds.read_doc(docs.doc)
    audited = [t for t in parsed.tables if t.header[0].strip().lower() in ("num", "parameter")]
    report = committed(env_id)
    if report is None:  # Pusher-v4 does not build on mujoco >= 3: the parse alone
        assert audited
        return AuditStatus.AUDITED
    result = audit_report(report, docs)
    if not audited:  # the env ids it names may still be claims (the touch-sensor classes')
        assert all(f.kind is FindingKind.ENV_ID for f in result.findings)
        alone = audit_report(report, dataclasses.replace(docs, specs=None))
        assert alone.status is AuditStatus.NO_CLAIMS and "no table" in alone.note
        return alone.status
    assert result.status is AuditStatus.AUDITED
    unparsed_lines = {u.line for u in result.unparsed}
    for t in result.tables:
        if t.kind in AUDITED_TABLES:
            table = next(x for x in parsed.tables if x.line == t.line)
            unread = [r for r in table.rows if r.line in unparsed_lines]
            assert t.parsed + len(unread) >= t.rows, f"{env_id}: rows of line {t.line} lost"
    for u in result.unparsed:
        assert u.text.strip() and u.why, u
        assert u.text.strip("`").split()[0] in docs.doc  # quoted from the docstring
    return result.status


@pytest.mark.parametrize("env_id", stock_env_ids())
def test_every_gymnasium_docstring_parses(env_id):
    _rows_accounted(env_id)


def test_every_documented_robotics_docstring_parses():
    ids = _robotics_documented()
    statuses = {env_id: _rows_accounted(env_id) for env_id in ids if committed(env_id)}
    audited = [i for i, s in statuses.items() if s is AuditStatus.AUDITED]
    # Fetch, Hand, Maze, Adroit, Kitchen; the touch-sensor classes document only their sensors
    assert len(audited) >= 10, statuses
    assert {i.split("-")[0][:4] for i in audited} >= {"Fetc", "Hand", "Poin", "Adro", "Fran"}


def test_v4_is_audited_against_the_newest_documented_version():
    docs = documentation(registry["Ant-v4"].entry_point, "Ant-v4")
    assert docs.owner == "gymnasium.envs.mujoco.ant_v5.AntEnv"
    assert "Ant-v5" in docs.note and "ant_v4.AntEnv has no docstring" in docs.note
    result = audit_of(committed("Ant-v4"))
    # v5's sizes are not Ant-v4's: its Version History says v5 changed the observation
    # (tests/audit/test_audit_versions.py); "(`v4` only)" rows are judged for v4
    assert not [f for f in result.findings if f.kind is FindingKind.OBSERVATION_SIZE]
    unknown = {f.docs for f in result.findings if f.kind is FindingKind.ARGUMENT_UNKNOWN}
    assert not unknown
    assert any(j.docs == "main_body" for j in result.not_judged)


# --------------------------------------------------------------------------- the issue's facts


def _kinds(result, kind, indices=None):
    return [
        f for f in result.findings if f.kind is kind and (indices is None or f.indices == indices)
    ]


def test_the_issue_s_examples_are_found():
    ant = audit_of(committed("Ant-v5"))
    (angle4,) = _kinds(ant, FindingKind.NAME, (1,))
    assert angle4.docs == "angle_4" and "ankle_4" in angle4.truth and angle4.space == "action"
    assert angle4.line == 19 and angle4.section == "Action Space"
    (angle,) = [f for f in _kinds(ant, FindingKind.UNIT) if f.docs == "angle (rad)"]
    (quat,) = [p for p in angle.parts if p.indices == (1, 2, 3, 4)]  # one claim, many rows
    assert quat.truth.startswith("unitless") and set(quat.indices) < set(angle.indices)
    (order,) = _kinds(ant, FindingKind.COMPONENT_ORDER)
    assert "force x, y, z and torque" in order.docs and "torque_x" in order.truth
    (clip,) = [f for f in _kinds(ant, FindingKind.TRANSFORM) if f.indices == tuple(range(27, 105))]
    assert "[-1, 1]" in clip.truth
    (units,) = _kinds(ant, FindingKind.ACTION_UNIT)
    assert units.indices == tuple(range(8)) and "150 × action" in units.truth
    for env_id, velocities in (("Hopper-v5", range(5, 11)), ("Walker2d-v5", range(8, 17))):
        result = audit_of(committed(env_id))
        (c,) = _kinds(result, FindingKind.TRANSFORM, tuple(velocities))
        assert c.truth == "clipped to [-10, 10]", env_id
        (y,) = _kinds(result, FindingKind.INFO_MISSING)
        assert "'y_position'" in y.truth and "x_position" in y.truth
    # the table rows obs[0–44]; the prose's parts (cinert, cvel, qfrc_actuator, cfrc_ext, lines
    # 43–52, 130 + 78 + 17 + 78 elements, all true) document obs[45–347]: none is undocumented
    humanoid = audit_of(committed("Humanoid-v5"))
    assert not _kinds(humanoid, FindingKind.MISSING_ROWS)
    assert not _kinds(humanoid, FindingKind.PART_SIZE)


# --------------------------------------------------------------------------- planted errors

HOPPER = "Hopper-v5"


def _hopper_doc() -> str:
    return documentation(registry[HOPPER].entry_point, HOPPER).doc


def _audit_text(text: str):
    docs = documentation(registry[HOPPER].entry_point, HOPPER)
    return audit_report(committed(HOPPER), type(docs)(text, docs.owner, None, docs.defaults, "v5"))


def _replace_in_row(text: str, num: int, old: str, new: str) -> str:
    lines = text.splitlines()
    table = next(i for i, ln in enumerate(lines) if "| Observation " in ln)
    for i in range(table, len(lines)):
        cells = ds.split_cells(lines[i]) if lines[i].strip().startswith("|") else ()
        if cells and cells[0] == str(num):
            assert old in lines[i], (old, lines[i])
            lines[i] = lines[i].replace(old, new, 1)
            return "\n".join(lines)
    raise AssertionError(f"no row {num}")


def _document_clip(text: str) -> str:
    """The Hopper docstring with its velocities' clip written into their Min/Max cells."""
    for num in range(5, 11):
        text = _replace_in_row(text, num, "| -Inf | Inf |", "| -10  | 10  |")
    return text


def test_unchanged_copy_has_no_finding_on_right_rows():
    result = _audit_text(_hopper_doc())
    obs = [f for f in result.findings if f.space == "observation"]
    # the only observation finding is the real one: the undocumented clip of obs[5–10]
    assert [(f.kind, f.indices) for f in obs] == [(FindingKind.TRANSFORM, tuple(range(5, 11)))]
    assert not result.unparsed
    assert not _kinds(result, FindingKind.NAME) and not _kinds(result, FindingKind.ENTITY)
    assert not _kinds(result, FindingKind.OBSERVATION_SIZE)
    # with the clip documented, no observation finding at all
    fixed = _audit_text(_document_clip(_hopper_doc()))
    assert not [f for f in fixed.findings if f.space == "observation"]


@pytest.mark.parametrize(
    ("plant", "kind", "indices", "docs"),
    [
        (
            lambda t: _replace_in_row(t, 2, "thigh_joint", "thigh_jont "),
            FindingKind.NAME,
            (2,),
            "thigh_jont",
        ),
        (
            lambda t: _replace_in_row(t, 3, "leg_joint      ", "foot_joint     "),
            FindingKind.ENTITY,
            (3,),
            "foot_joint",
        ),
        (
            lambda t: _replace_in_row(t, 3, "angle (rad) ", "position (m)"),
            FindingKind.UNIT,
            (3,),
            "position (m)",
        ),
        (
            lambda t: _replace_in_row(t, 8, "| -10  | 10  |", "| -Inf | Inf |"),
            FindingKind.TRANSFORM,
            (8,),
            "Min -Inf, Max Inf; no clipping said",
        ),
        (
            lambda t: t.replace(
                "`Box(-Inf, Inf, (11,), float64)`", "`Box(-Inf, Inf, (12,), float64)`"
            ),
            FindingKind.OBSERVATION_SIZE,
            (),
            "Box(-Inf, Inf, (12,), float64)",
        ),
        (
            lambda t: "\n".join(
                ln for ln in t.splitlines() if ds.split_cells(ln)[0] not in ("7", "8", "9")
            ),
            FindingKind.MISSING_ROWS,
            (7, 8, 9),
            "the table describes 8 of 11 indices",
        ),
        (
            lambda t: _replace_in_row(t, 6, "velocity (m/s)", "position      "),
            FindingKind.QUANTITY,
            (6,),
            "position",
        ),
        (
            lambda t: _replace_in_row(t, 0, "| slide |", "| hinge |"),
            FindingKind.JOINT_TYPE,
            (0,),
            "hinge",
        ),
    ],
    ids=[
        "joint-name",
        "other-joint",
        "unit",
        "clip",
        "size",
        "row-range",
        "quantity",
        "joint-type",
    ],
)
def test_planted_error_is_found(plant, kind, indices, docs):
    base = _document_clip(_hopper_doc())
    before = {(f.kind, f.indices, f.docs) for f in _audit_text(base).findings}
    after = _audit_text(plant(base))
    new = [f for f in after.findings if (f.kind, f.indices, f.docs) not in before]
    assert (kind, indices, docs) in [(f.kind, f.indices, f.docs) for f in new]
    # nothing else is new but what follows from the planted error on the same indices (rows
    # removed: their clip is then said nowhere)
    assert all(f.indices == indices for f in new), new
    assert all(f.line > 0 and f.truth for f in new)


def test_an_unreadable_row_is_unparsed_not_guessed():
    text = _replace_in_row(_hopper_doc(), 4, "| 4   |", "| four |")
    result = _audit_text(text)
    (u,) = result.unparsed
    assert u.text.startswith("| four |") and "not an index" in u.why
    # the row's index is then described by no row: reported, not guessed
    (missing,) = _kinds(result, FindingKind.MISSING_ROWS)
    assert missing.indices == (4,)


# --------------------------------------------------------------------------- cells


def test_cells():
    assert ds.split_cells(r"| a | b \| c | `x` |") == ("a", "b | c", "`x`")
    assert ds.parse_index("22 - 35") == tuple(range(22, 36))
    assert ds.parse_index("excluded") == "excluded" and ds.parse_index("n/a") is None
    assert ds.parse_name("cos(joint0)") == ds.NameCell("joint0", None, "cos")
    assert ds.parse_name("hip_4 (right_back_leg)") == ds.NameCell("hip_4", "right_back_leg", None)
    assert ds.parse_name("robot0:grip") == ds.NameCell("robot0:grip", None, None)
    assert ds.parse_name("NA") == ds.NameCell(None, None, None)
    assert ds.parse_name("S_handle,S_grasp") is None
    assert ds.parse_unit("torque (N m)") == ds.UnitCell("torque", "N·m", "torque (N m)")
    assert ds.parse_unit("angular velocity (rad/s)").unit == "rad/s"
    assert ds.parse_unit("bool") is None
    assert ds.parse_default('`(0.7, float("inf"))`') == (True, (0.7, float("inf")))
    assert ds.parse_default('`1`("torso")') == (True, 1)
    assert ds.parse_default("`DEFAULT_CAMERA_CONFIG`") == (False, None)
    assert ds.parse_argument("`use_contact_forces` (`v4` only)") == ("use_contact_forces", ("v4",))


# --------------------------------------------------------------------------- schema, CLI

runner = CliRunner()


def test_shipped_schema_is_current_and_validates():
    assert shipped_schema("audit") == audit_schema(), (
        "regenerate: python -m mjinspect.schema audit > mjinspect/schema/audit.schema.json"
    )
    jsonschema.Draft202012Validator.check_schema(shipped_schema("audit"))
    for env_id in ("Ant-v5", "Reacher-v4", "FetchReach-v4"):
        report = committed(env_id)
        data = json.loads(json.dumps(to_jsonable(audit_of(report))))
        jsonschema.validate(data, shipped_schema("audit"))


def test_cli_json_validates_and_exit_code():
    out = runner.invoke(app, ["audit", "Hopper-v5", "--format", "json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.stdout)
    jsonschema.validate(data, shipped_schema("audit"))
    assert data["counts"]["transform"] == 1
    assert runner.invoke(app, ["audit", "Hopper-v5", "--exit-code"]).exit_code == 1
    md = runner.invoke(app, ["audit", "Hopper-v5", "--format", "markdown"])
    assert (
        "| kind | where in the docstring |" in md.stdout and "clipped to \\[-10, 10\\]" in md.stdout
    )
    assert runner.invoke(app, ["schema", "audit"]).exit_code == 0


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["audit", "Antt-v5"], "Did you mean Ant-v5"),
        (["audit", "Ant-v5", "--kw", "nope=1"], "no kwarg 'nope'"),
        (["audit", "missing/model.xml"], "model file"),
        (["audit", "dm_control/cartpole-balance-v0", "--import", "shimmy"], "no class docstring"),
    ],
)
def test_cli_bad_input_is_one_line(args, expected):
    if "shimmy" in args:
        use_package("shimmy")
    out = runner.invoke(app, args)
    assert out.exit_code == 2
    assert expected in one_error_line(out)


def test_framework_classes_are_the_constructor_s():
    from mjinspect.audit import FRAMEWORK_MODULES
    from mjinspect.introspect.constructor import task_classes

    def env_class(module: str) -> type:
        return type("Env", (), {"__init__": lambda self: None, "__module__": module})

    # what the audit leaves out of a class's arguments, the constructor leaves out of an env's
    for module in FRAMEWORK_MODULES:
        assert task_classes(env_class(module)()) == []
    for module in ("gymnasium.envs.mujoco.ant_v5", "gymnasium_robotics.envs.maze.maze"):
        own = env_class(module)
        assert task_classes(own()) == [own] and not module.startswith(FRAMEWORK_MODULES)
