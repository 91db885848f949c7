"""The audit's live probes (`mjinspect.introspect.probes`): what each measures, as plain data.

Checked against the envs' code: adroit_door.step (dense) adds ``0.1 * norm(palm_pos -
handle_pos)`` (sites ``S_grasp`` and ``S_handle``) and ``-1e-5 * sum(qvel**2)``; Hopper's
reset_model adds ``uniform(-0.005, 0.005)`` to ``init_qpos`` and ``init_qvel``."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import use_package

from mjinspect.introspect.probes.resets import make_reset_probe, make_state_probe
from mjinspect.introspect.probes.variant import make_variants


@pytest.fixture
def door():
    use_package("gymnasium_robotics")
    v = make_variants("AdroitHandDoorSparse-v1")("dense")
    assert v is not None and v.why is None
    yield v
    v.close()


def test_the_variant_s_roots_and_the_names_under_them(door):
    roots = door.root_bodies()
    assert {"forearm", "frame"} <= set(roots)
    names = door.root_names()
    assert set(names) <= set(roots)
    assert "grasp" in names["forearm"] and "handle" not in names["forearm"]
    assert {"s", "handle", "latch"} <= names["frame"]


def test_the_variant_s_distance_and_velocity_responses(door):
    r = door.distance("forearm")
    assert r.weight == pytest.approx(0.1, rel=1e-6)  # + 0.1·‖palm − handle‖: grows with it
    assert ("site S_grasp", "site S_handle") in r.pairs
    assert door.distance("frame_not_a_body").weight is None
    vel = door.velocity()
    assert vel.linear == 0.0 and vel.quadratic == pytest.approx(-1e-5, rel=1e-6)


def test_the_reset_probe_measures_hopper_s_noise():
    sample = make_reset_probe("Hopper-v5", n=20)()
    assert sample is not None and sample.n == 20
    for field in ("qpos", "qvel"):
        lo, hi = np.array(sample.lo[field]), np.array(sample.hi[field])
        assert np.all(lo >= -0.005) and np.all(hi <= 0.005) and hi.max() > 0.003


def test_the_state_probe_records_every_body_per_reset():
    sample = make_state_probe("Hopper-v5", n=3)()
    assert sample is not None
    assert sample.bodies[0] == "world" and "torso" in sample.bodies
    assert sample.xpos.shape == (3, len(sample.bodies), 3) and sample.goal is None
