"""Tests of mjinspect.introspect.state: an MjData's state saved and put back into the same object.

Run on every supported mujoco (the 4.x venv and the 3.3.0 one, which has no ``mj_copyData``).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjinspect.introspect.state import restore_state, save_state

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
    saved = save_state(model, data)
    _scramble(model, data)
    assert not np.array_equal(data.qpos, before["qpos"])
    restore_state(model, data, saved)
    assert data.time == time
    for name in STATE_FIELDS:
        np.testing.assert_array_equal(getattr(data, name), before[name], err_msg=name)
    for name in DERIVED_FIELDS:  # the solver restarts from the saved warm start: rounding only
        np.testing.assert_allclose(getattr(data, name), before[name], rtol=1e-9, atol=1e-9)


def test_the_same_object_steps_on_exactly_as_before(stepped):
    model, data = stepped
    saved = save_state(model, data)
    mujoco.mj_step(model, data, nstep=25)
    first = (data.qpos.copy(), data.qvel.copy(), data.act.copy())
    _scramble(model, data)
    restore_state(model, data, saved)
    mujoco.mj_step(model, data, nstep=25)
    for got, expected in zip((data.qpos, data.qvel, data.act), first, strict=True):
        np.testing.assert_array_equal(got, expected)


def test_without_forward_only_the_state_is_restored(stepped):
    model, data = stepped
    saved = save_state(model, data)
    xpos = data.xpos.copy()
    _scramble(model, data)
    scrambled_xpos = data.xpos.copy()
    restore_state(model, data, saved, forward=False)
    np.testing.assert_array_equal(data.xpos, scrambled_xpos)  # derived fields untouched
    mujoco.mj_forward(model, data)
    np.testing.assert_array_equal(data.xpos, xpos)


def test_a_state_of_another_model_is_refused(stepped):
    model, data = stepped
    other = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    saved = save_state(other, mujoco.MjData(other))
    with pytest.raises(ValueError, match=r"saved state has \d+ numbers; this model's state has"):
        restore_state(model, data, saved)
