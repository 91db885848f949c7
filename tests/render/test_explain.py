"""``mjinspect.render.explain``: the one line ``mjinspect obs`` prints per index, for rows derived
from stock and custom envs and for hand-made rows (it formats a row; it needs no model)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from observation_envs import body_id, make, probe_env, tiny_stats

from mjinspect.introspect.observation import derive_layout, observation_report
from mjinspect.introspect.report import Minus, ObsRow
from mjinspect.render.explain import explain

# --------------------------------------------------------------------------- derived rows


def test_ant_v5_contact_row():
    env = make("Ant-v5")
    model = env.unwrapped.model
    first = (model.nq - 2) + model.nv  # after qpos[2:] and qvel
    row = derive_layout(env)[first]
    assert row.entity == mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, 1)
    assert explain(row) == f"obs[{first}] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m"


@pytest.mark.parametrize("env_id", ["Reacher-v4", "Reacher-v5"])
def test_reacher_xpos_difference(env_id):
    env = make(env_id)
    diff = [r for r in derive_layout(env) if r.transform == "difference"]
    tip, target = body_id(env, "fingertip"), body_id(env, "target")
    assert explain(diff[0]) == (
        f"obs[{diff[0].index}] = xpos[{tip}].x − xpos[{target}].x — body fingertip − body target, m"
    )


def test_humanoid_v4_dead_world_row():
    env = make("Humanoid-v4")
    report = observation_report(env, stats=tiny_stats(env, steps=25, seed=0), states=10)
    world = [r for r in report.rows if r.entity_type == "body" and r.entity == "world"]
    assert world and all(r.dead and r.dead_rule == "world_body" for r in world)
    assert explain(world[0]) == "obs[45] = cinert[0].I_xx — body world, kg·m² [dead: world_body]"
    idle = next(r for r in report.rows if r.idle)
    assert explain(idle).endswith(" [idle]") and not idle.dead


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_custom_env_rows(tmp_path, dtype):
    report = observation_report(probe_env(tmp_path, dtype=dtype), states=20)
    assert explain(report.rows[12]) == "obs[12] = 1 (constant) [dead: constant]"
    assert explain(report.rows[13]) == (
        "obs[13] = unattributed (depends on 3 MjData elements at once)"
    )
    assert explain(report.rows[15]) == (
        "obs[15] = qpos[0] + 0.5 (slider position) — joint slider, m"
    )
    assert explain(report.rows[3]) == (
        "obs[3] = clip(qvel[0], -2, 3) (slider velocity) — joint slider, m/s"
    )
    assert explain(report.rows[4]) == (
        "obs[4] = 0.25 · qvel[1] (hinge angular velocity) — joint hinge, unitless (÷ 4 rad/s)"
    )


# --------------------------------------------------------------------------- hand-made rows


def _row(**changes) -> ObsRow:
    base = ObsRow(
        index=5,
        field="qvel",
        element=3,
        entity="hip_1",
        entity_type="joint",
        component="angular velocity",
        transform="identity",
        unit="rad/s",
        dead=True,
    )
    return ObsRow(**{**base.__dict__, **changes})


def test_explain_formats_hand_made_rows_without_a_model():
    row = _row()
    assert explain(row) == "obs[5] = qvel[3] (hip_1 angular velocity) — joint hip_1, rad/s [dead]"
    cos = _row(transform="cos", field="qpos", element=0, component="angle", unit="unitless",
               dead=False)  # fmt: skip
    assert explain(cos) == "obs[5] = cos(qpos[0]) (hip_1 angle) — joint hip_1, unitless"


def test_a_vector_field_is_named_by_entity_and_component():
    row = _row(field="cfrc_ext", element=11, entity="torso", entity_type="body",
               component="force_z", unit="N", dead=False)  # fmt: skip
    assert explain(row) == "obs[5] = cfrc_ext[1].force_z — body torso, N"


def test_clip_bounds_and_factors_read_back_exactly():
    clip = _row(transform="clip", clip=(-np.inf, 0.1), dead=False)
    assert (
        explain(clip)
        == "obs[5] = clip(qvel[3], -inf, 0.1) (hip_1 angular velocity) — joint hip_1, rad/s"
    )
    scale = _row(transform="scale", scale=-1.0000001, dead=False)
    assert (
        explain(scale)
        == "obs[5] = -1.0000001 · qvel[3] (hip_1 angular velocity) — joint hip_1, rad/s"
    )


def test_a_difference_across_two_fields_names_both_sides():
    row = _row(field="xpos", element=4, entity="cart", entity_type="body", component="y",
               transform="difference", unit="m", dead=False,
               minus=Minus(field="subtree_com", element=7, entity="torso"))  # fmt: skip
    assert explain(row) == "obs[5] = xpos[1].y − subtree_com[2].y — body cart − body torso, m"


def test_an_unnamed_entity_keeps_its_label_and_unattributed_stays_short():
    row = _row(field="xpos", element=14, entity="body 4 (child of aux_1)", entity_type="body",
               component="z", unit="m", dead=False)  # fmt: skip
    assert explain(row) == "obs[5] = xpos[4].z — body 4 (child of aux_1), m"
    lost = _row(field=None, element=None, entity=None, entity_type=None, component=None,
                transform="unattributed", unit="-")  # fmt: skip
    assert explain(lost) == "obs[5] = unattributed [dead]"


def test_a_row_without_an_entity_shows_only_its_unit():
    row = _row(field="userdata", element=2, entity=None, entity_type=None, component="value",
               unit="-", dead=False)  # fmt: skip
    assert explain(row) == "obs[5] = userdata[2] — -"


def test_a_difference_of_scalars_notes_both_entities():
    row = _row(field="qpos", element=1, entity="hinge", component="angle",
               transform="difference", unit="rad", dead=False,
               minus=Minus(field="qpos", element=0, entity="slider"))  # fmt: skip
    assert explain(row) == (
        "obs[5] = qpos[1] − qpos[0] (hinge angle − slider angle) — joint hinge − joint slider, rad"
    )
