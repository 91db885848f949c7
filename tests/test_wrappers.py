"""mjinspect.wrappers: SelectObservation and NamedObservation against the unwrapped env."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import BUILDABLE, use_package
from gymnasium.utils.env_checker import check_env

import mjinspect
from mjinspect.wrappers import NamedObservation, SelectObservation

V5 = [i for i in BUILDABLE if i.endswith("-v5")]


def make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs)


def rollout(env: gym.Env, *, steps: int = 80, seed: int = 11) -> list:
    """Observations of a seeded random-action rollout (actions from their own generator)."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        a = rng.uniform(env.action_space.low, env.action_space.high).astype(env.action_space.dtype)
        obs, _, term, trunc, _ = env.step(a)
        out.append(obs)
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return out


def flat(space: gym.Space, obs) -> np.ndarray:
    return np.asarray(gym.spaces.flatten(space, obs))


@pytest.mark.parametrize(
    ("env_id", "how"),
    [
        ("Ant-v5", {"drop": "cfrc_ext"}),
        ("Ant-v5", {"keep": ["qvel", "cfrc_ext.torso"]}),
        ("Ant-v5", {"drop": {"idle": True}}),
        ("Humanoid-v4", {"drop": {"dead": True}}),
        ("Humanoid-v5", {"keep": {"field": ["cinert", "cvel"], "entity": "torso"}}),
        ("Humanoid-v5", {"keep": "*.torque_x"}),
        ("Hopper-v5", {"keep": [10, 0, 5]}),
        ("Reacher-v5", {"drop": ["qpos.target_x", "qpos.target_y"]}),
    ],
)
def test_selected_observation_equals_those_columns_of_the_unwrapped_one(env_id, how):
    base = mjinspect.layout(env_id)
    wrapped = SelectObservation(make(env_id), **how)
    idx = wrapped.indices
    assert idx.tolist() == sorted(set(idx.tolist())) and len(idx) < base.size
    assert wrapped.observation_space.shape == (len(idx),)
    lay = mjinspect.layout(wrapped)
    assert lay.names == tuple(base.names[i] for i in idx) == wrapped.layout.names
    got, want = rollout(wrapped), rollout(make(env_id))
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.dtype == w.dtype and np.array_equal(g, w[idx])
        assert wrapped.observation_space.contains(g) or not np.isfinite(g).all()


def test_selection_picks_by_prefix_pattern_criteria_and_deadness():
    env = make("Ant-v5")
    lay = mjinspect.layout(env)
    assert SelectObservation(env, keep="cfrc_ext.torso").indices.tolist() == list(range(27, 33))
    assert SelectObservation(env, keep="qpos.root").indices.tolist() == list(range(5))
    # every Ant body can touch the floor: nothing is proved dead, 30 cfrc_ext columns are idle
    assert SelectObservation(env, drop={"dead": True}).indices.tolist() == list(range(105))
    idle = SelectObservation(env, keep={"idle": True}).indices
    assert idle.tolist() == lay.select(idle=True).tolist() and len(idle) == 30
    alive = SelectObservation(env, drop={"idle": True})
    assert sorted(alive.indices.tolist() + idle.tolist()) == list(range(105))
    nested = SelectObservation(alive, keep="qvel")
    assert mjinspect.layout(nested).names == tuple(n for n in lay.names if n.startswith("qvel."))


@pytest.mark.parametrize(
    ("how", "message"),
    [
        ({}, "exactly one of keep= and drop="),
        ({"keep": "qpos", "drop": "qvel"}, "exactly one of keep= and drop="),
        ({"keep": "cfrc_extt"}, r"no column 'cfrc_extt'.*did you mean"),
        ({"keep": 105}, r"index 105 is out of range.*0\.\.104"),
        ({"keep": []}, "no columns given"),
        ({"drop": "*"}, "leaves no column"),
        ({"keep": {"field": "qpos", "entity": "torso"}}, "matches no column"),
        ({"keep": {"key": "observation"}}, "is a Box, not a Dict"),
    ],
)
def test_bad_selections_are_one_value_error(how, message):
    with pytest.raises(ValueError, match=message) as err:
        SelectObservation(make("Ant-v5"), **how)
    assert "\n" not in str(err.value)


def test_named_observation_groups_flatten_back_to_the_observation():
    env = NamedObservation(make("Ant-v5"))
    assert list(env.observation_space) == ["qpos", "qvel", "cfrc_ext"]
    assert [s.shape for s in env.observation_space.values()] == [(13,), (14,), (78,)]
    for g, w in zip(rollout(env), rollout(make("Ant-v5")), strict=True):
        assert list(g) == ["qpos", "qvel", "cfrc_ext"]
        assert np.array_equal(flat(env.observation_space, g), w)
    assert mjinspect.layout(env).names == mjinspect.layout("Ant-v5").names
    by_entity = NamedObservation(make("Ant-v5"), by="entity")
    assert list(by_entity.observation_space)[:3] == ["qpos.root", "qpos.hip_1", "qpos.ankle_1"]
    with pytest.raises(ValueError, match="choose 'field', 'entity' or 'key'"):
        NamedObservation(make("Ant-v5"), by="joint")


def test_named_observation_can_leave_it_flat_with_the_names_in_info():
    env = NamedObservation(make("Hopper-v5"), as_dict=False)
    names = mjinspect.layout("Hopper-v5").names
    obs, info = env.reset(seed=0)
    assert obs.shape == (11,) and info["observation_names"] == names
    _, _, _, _, info = env.step(env.action_space.sample())
    assert info["observation_names"] == names


def test_wrappers_of_a_dict_observation():
    use_package("gymnasium_robotics")
    base = mjinspect.layout("PointMaze_UMaze-v3")
    env = SelectObservation(make("PointMaze_UMaze-v3"), keep=["observation", "desired_goal"])
    assert env.indices.tolist() == [2, 3, 4, 5, 6, 7]
    assert mjinspect.layout(env).names == base.names[2:]
    named = NamedObservation(make("PointMaze_UMaze-v3"), by="key")
    assert list(named.observation_space) == ["achieved_goal", "desired_goal", "observation"]
    got, want, raw = rollout(env), rollout(named), rollout(make("PointMaze_UMaze-v3"))
    inner = make("PointMaze_UMaze-v3").observation_space
    for g, n, r in zip(got, want, raw, strict=True):
        assert np.array_equal(g, flat(inner, r)[2:])
        assert np.array_equal(flat(named.observation_space, n), flat(inner, r))
    with pytest.raises(ValueError, match=r"no column 'goal'"):
        SelectObservation(make("PointMaze_UMaze-v3"), keep="goal")
    for wrapped in (env, named):
        check_env(wrapped, skip_render_check=True)


def checker_warnings(env: gym.Env) -> set[str]:
    """What ``check_env`` warns of (render checks need a display and say nothing about
    observations: skipped), less its note that a wrapped env is not the unwrapped one."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    return {str(w.message) for w in caught} - {
        str(w.message) for w in caught if "different from the unwrapped" in str(w.message)
    }


@pytest.mark.parametrize("env_id", V5)
def test_every_wrapper_passes_check_env_on_every_v5_id(env_id):
    # check_env raises on any error; a wrapper may not add a warning the env itself has not
    lay = mjinspect.layout(env_id)
    first = lay.slices()[0].name
    own = checker_warnings(make(env_id))
    wrappers = [
        SelectObservation(make(env_id), keep=first),
        SelectObservation(make(env_id), drop=first) if len(lay.slices()) > 1 else None,
        NamedObservation(make(env_id)),
        NamedObservation(make(env_id), as_dict=False),
    ]
    for env in filter(None, wrappers):
        assert checker_warnings(env) <= own, (env_id, type(env).__name__)


def test_wrappers_work_in_vector_envs():
    def one():
        return SelectObservation(make("Ant-v5"), drop="cfrc_ext")

    sync = gym.vector.SyncVectorEnv([one, one])
    assert sync.observation_space.shape == (2, 27)
    assert mjinspect.layout(sync).names == mjinspect.layout(one()).names
    asyn = gym.vector.AsyncVectorEnv([one, one])
    try:
        a, _ = sync.reset(seed=[1, 2])
        b, _ = asyn.reset(seed=[1, 2])
        assert np.array_equal(a, b)
        actions = np.zeros((2, 8), dtype=np.float32)
        for _ in range(5):
            a, *_ = sync.step(actions)
            b, *_ = asyn.step(actions)
            assert a.shape == (2, 27) and np.array_equal(a, b)
        with pytest.raises(ValueError, match="keeps its envs in other processes"):
            mjinspect.layout(asyn)
    finally:
        asyn.close()
        sync.close()
    made = gym.make_vec(
        "Hopper-v5",
        num_envs=2,
        vectorization_mode="sync",
        wrappers=[lambda e: NamedObservation(e, as_dict=False)],
    )
    obs, info = made.reset(seed=0)
    assert obs.shape == (2, 11)
    assert tuple(info["observation_names"][0]) == mjinspect.layout("Hopper-v5").names
    made.close()
