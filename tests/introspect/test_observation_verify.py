"""``mjinspect.introspect.observation.verify``: every v4/v5 env and kwarg set rebuilt from MjData on random
states, a tampered layout refused, dead indices marked, a time-dependent observation refused."""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import load_env_creator
from observation_envs import ProbeEnv, by, make, probe_env, tiny_stats

from mjinspect.introspect.observation import (
    derive_layout,
    observation_report,
    rebuild,
    verify_layout,
)
from mjinspect.introspect.report import ObsRow
from mjinspect.introspect.targets import stock_env_ids

# --------------------------------------------------------------------------- env cases


def _constructor(env_id: str) -> inspect.Signature:
    return inspect.signature(load_env_creator(gym.registry[env_id].entry_point).__init__)


def _obs_flags(env_id: str) -> dict[str, bool]:
    """Boolean constructor kwargs that shape the observation, with their defaults."""
    return {
        name: p.default
        for name, p in _constructor(env_id).parameters.items()
        if isinstance(p.default, bool) and ("observation" in name or name == "use_contact_forces")
    }


def _other_kwargs(env_id: str) -> list[dict]:
    """Non-default kwarg sets that do not name the observation: frame skip, noise, a weight."""
    params = _constructor(env_id).parameters
    out = [{"frame_skip": 1}] if "frame_skip" in params else []
    if "reset_noise_scale" in params:
        out.append({"reset_noise_scale": 1.0})
    weights = [n for n, p in params.items() if n.endswith("_weight") and p.default is not None]
    out += [{weights[0]: 2.0 * params[weights[0]].default}] if weights else []
    return out


def _cases() -> list[tuple[str, dict]]:
    cases: list[tuple[str, dict]] = []
    for env_id in stock_env_ids():
        cases.append((env_id, {}))
        flags = _obs_flags(env_id)
        flipped = {name: not default for name, default in flags.items()}
        cases += [(env_id, {name: value}) for name, value in flipped.items()]
        if len(flags) > 1:
            cases.append((env_id, flipped))
        elif flags and "reset_noise_scale" in _constructor(env_id).parameters:
            cases.append((env_id, {**flipped, "reset_noise_scale": 1.0}))
        elif not flags:  # no observation kwargs: layout must not move under other kwargs
            cases += [(env_id, kwargs) for kwargs in _other_kwargs(env_id)[:2]]
    cases.append(("Ant-v4", {"use_contact_forces": True, "contact_force_range": (-0.5, 2.0)}))
    cases.append(("Ant-v5", {"contact_force_range": (-0.5, 2.0)}))
    return cases


def _case_id(case: tuple[str, dict]) -> str:
    env_id, kwargs = case
    return env_id + "".join(f"-{k}={v}" for k, v in kwargs.items())


@pytest.mark.parametrize("case", _cases(), ids=_case_id)
def test_layout_rebuilds_observation(case):
    env_id, kwargs = case
    env = make(env_id, **kwargs)
    rows = derive_layout(env)
    obs = env.unwrapped._get_obs()
    assert [r.index for r in rows] == list(range(obs.size))
    assert [r for r in rows if r.transform == "unattributed"] == []
    assert not any(r.dead for r in rows)
    np.testing.assert_array_equal(rebuild(rows, env.unwrapped.data), obs)
    check = verify_layout(env, rows, states=30, seed=1)
    assert check.ok and check.states == 30 and check.max_abs_error <= 1e-9


def test_every_buildable_id_is_covered():
    tested = {env_id for env_id, _ in _cases()}
    for env_id in stock_env_ids():
        assert env_id in tested
    assert {"Ant-v4", "Humanoid-v5", "Reacher-v5", "Pusher-v5"} <= tested


def test_pusher_v4_is_skipped_for_the_stated_reason():
    with pytest.raises(ImportError, match=r"mujoco<3"):
        gym.make("Pusher-v4")


# --------------------------------------------------------------------------- checking a layout


def test_humanoid_v4_world_rows_and_free_joint_actuator_forces_are_dead():
    env = make("Humanoid-v4")
    model = env.unwrapped.model
    report = observation_report(env, stats=tiny_stats(env, steps=25, seed=0), states=10)
    rows = report.rows
    assert report.size == 376 and report.unattributed == 0 and report.verification.ok
    world = [r for r in rows if r.entity_type == "body" and r.entity == "world"]
    assert {r.field for r in world} == {"cinert", "cvel", "cfrc_ext"}
    assert len(world) == 10 + 6 + 6 and all(r.dead for r in world)
    free = [r for r in by(rows, "qfrc_actuator") if r.element < 6]
    assert [r.component for r in free] == [
        "force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z",
    ]  # fmt: skip
    assert [r.unit for r in free] == ["N"] * 3 + ["N·m"] * 3 and all(r.dead for r in free)
    torso_velocity = [r for r in by(rows, "cvel") if r.element // 6 == 1]
    assert not any(r.dead for r in torso_velocity)
    assert report.dead == sum(r.dead for r in rows) >= len(world) + len(free)
    assert len(by(rows, "cinert")) == 10 * model.nbody


def test_a_tampered_layout_fails_verification():
    env = make("Hopper-v5")
    rows = list(derive_layout(env))
    k = next(i for i, r in enumerate(rows) if r.transform == "clip")
    rows[k] = ObsRow(**{**rows[k].__dict__, "clip": (-9.0, 10.0)})
    check = verify_layout(env, rows, states=20)
    assert not check.ok and check.max_abs_error > 0.5


class ClockEnv(ProbeEnv):
    """Reads ``data.time``, which the probes do not vary but random states do."""

    def _get_obs(self) -> np.ndarray:
        return np.array([self.data.qpos[0] * (1.0 + self.data.time)])


def test_a_fit_random_states_refute_is_reported_unattributed_with_why(tmp_path):
    env = probe_env(tmp_path, kind=ClockEnv)
    rows = derive_layout(env)
    assert rows[0].transform == "identity"  # all the probes can see at time 0
    report = observation_report(env, states=4)
    (row,) = report.rows
    assert row.transform == "unattributed" and row.field is None
    assert row.note.startswith("the probes fit it (identity) but random states miss it by")
    assert report.unattributed == 1 and report.verification.ok
