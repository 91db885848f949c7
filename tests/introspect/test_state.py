"""Tests of mjinspect.introspect.state: an MjData's state saved and put back into the same object,
at both depths (the integration state, and a whole copy of every array).

Run on every supported mujoco (the 4.x venv and the 3.3.0 one, which has no ``mj_copyData``; the
field-by-field copy is also run on 4.x with ``mj_copyData`` hidden).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjinspect.introspect.observation.fields import catalogue
from mjinspect.introspect.state import restore, save

# A free body, a hinge with a filtered (stateful) actuator, a mocap body welded to the free body.
XML = """
<mujoco>
  <option timestep="0.005"/>
  <worldbody>
    <geom type="plane" size="2 2 .1"/>
    <body name="box" pos="0 0 .3"><freejoint/><geom type="box" size=".1 .1 .1"/>
      <body name="arm" pos=".1 0 0"><joint name="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 .2 0 0" size=".02"/></body></body>
    <body name="target" mocap="true" pos=".3 0 .5"><geom size=".02" contype="0" conaffinity="0"/></body>
  </worldbody>
  <equality><weld body1="target" body2="box" solref=".05 1"/></equality>
  <actuator><general joint="hinge" dyntype="filter" dynprm=".1" gainprm="5"/></actuator>
</mujoco>
"""

STATE_FIELDS = ("qpos", "qvel", "act", "ctrl", "qfrc_applied", "xfrc_applied", "mocap_pos")
STATE_FIELDS += ("mocap_quat", "qacc_warmstart")
DERIVED_FIELDS = ("xpos", "xquat", "qacc", "qfrc_constraint", "cfrc_ext", "sensordata")


@pytest.fixture
def stepped():
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    data.ctrl[:] = 0.7
    data.mocap_pos[0] = (0.4, 0.1, 0.6)
    mujoco.mj_step(model, data, nstep=40)
    mujoco.mj_forward(model, data)  # derived fields of the current state, as after a reset
    return model, data


def _scramble(model, data):
    rng = np.random.default_rng(1)
    for name in STATE_FIELDS:
        getattr(data, name)[...] = rng.normal(size=getattr(data, name).shape)
    data.time = 123.0
    mujoco.mj_forward(model, data)


def test_restore_puts_every_state_field_and_the_derived_ones_back(stepped):
    model, data = stepped
    before = {name: getattr(data, name).copy() for name in STATE_FIELDS + DERIVED_FIELDS}
    time = data.time
    saved = save(model, data, whole=False)
    _scramble(model, data)
    assert not np.array_equal(data.qpos, before["qpos"])
    restore(model, data, saved)
    assert data.time == time
    for name in STATE_FIELDS:
        np.testing.assert_array_equal(getattr(data, name), before[name], err_msg=name)
    for name in DERIVED_FIELDS:  # the solver restarts from the saved warm start: rounding only
        np.testing.assert_allclose(getattr(data, name), before[name], rtol=1e-9, atol=1e-9)


def test_the_same_object_steps_on_exactly_as_before(stepped):
    model, data = stepped
    saved = save(model, data, whole=False)
    mujoco.mj_step(model, data, nstep=25)
    first = (data.qpos.copy(), data.qvel.copy(), data.act.copy())
    _scramble(model, data)
    restore(model, data, saved)
    mujoco.mj_step(model, data, nstep=25)
    for got, expected in zip((data.qpos, data.qvel, data.act), first, strict=True):
        np.testing.assert_array_equal(got, expected)


def test_without_forward_only_the_state_is_restored(stepped):
    model, data = stepped
    saved = save(model, data, whole=False)
    xpos = data.xpos.copy()
    _scramble(model, data)
    scrambled_xpos = data.xpos.copy()
    restore(model, data, saved, forward=False)
    np.testing.assert_array_equal(data.xpos, scrambled_xpos)  # derived fields untouched
    mujoco.mj_forward(model, data)
    np.testing.assert_array_equal(data.xpos, xpos)


def test_a_state_of_another_model_is_refused(stepped):
    model, data = stepped
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    saved = save(other, mujoco.MjData(other), whole=False)
    with pytest.raises(ValueError, match=r"saved state has \d+ numbers; this model's state has"):
        restore(model, data, saved)


# --------------------------------------------------------------------------- whole copies


def _arrays(data):
    out = {}
    for name in dir(data):
        if name.startswith("_"):
            continue
        try:
            value = getattr(data, name)
        except Exception:  # noqa: BLE001 - a property MjData cannot give here
            continue
        if isinstance(value, np.ndarray):
            out[name] = value.copy()
    return out


@pytest.fixture(params=["mj_copyData", "field by field"])
def copy_path(request, monkeypatch):
    if request.param == "mj_copyData":
        if not hasattr(mujoco, "mj_copyData"):
            pytest.skip(f"mujoco {mujoco.__version__} has no mj_copyData")
    else:
        monkeypatch.delattr(mujoco, "mj_copyData", raising=False)
    return request.param


def test_a_whole_copy_puts_every_array_back_bit_for_bit(stepped, copy_path):
    model, data = stepped
    before, time = _arrays(data), data.time
    saved = save(model, data, whole=True)
    assert saved.whole and saved.values is None
    _scramble(model, data)
    data.xpos[:] = 7.0  # derived fields written directly, as the observation probe does
    data.sensordata[:] = -3.0
    restore(model, data, saved)
    assert data.time == time
    after = _arrays(data)
    # the state, the derived fields and every field the observation probe writes, on both paths
    probed = [f.name for f in catalogue(model, data)]
    for name in dict.fromkeys([*STATE_FIELDS, *DERIVED_FIELDS, *probed]):
        np.testing.assert_array_equal(after[name], before[name], err_msg=name)
    if copy_path == "mj_copyData":  # the arena too (constraint and island arrays)
        for name, value in before.items():
            np.testing.assert_array_equal(after[name], value, err_msg=name)


def test_a_whole_copy_is_independent_of_the_data_it_was_taken_from(stepped, copy_path):
    model, data = stepped
    saved = save(model, data, whole=True)
    qpos = data.qpos.copy()
    data.qpos[:] += 1.0
    assert saved.copy is not data
    np.testing.assert_array_equal(saved.copy.qpos, qpos)


def test_the_integration_state_is_not_a_whole_copy(stepped):
    model, data = stepped
    saved = save(model, data, whole=False)
    assert not saved.whole and saved.copy is None
    assert saved.values.size == mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION)


def test_a_whole_copy_of_another_model_is_refused(stepped):
    model, data = stepped
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    saved = save(other, mujoco.MjData(other), whole=True)
    with pytest.raises(ValueError, match=r"the saved MjData has \d+ qpos numbers; this model's"):
        restore(model, data, saved)
