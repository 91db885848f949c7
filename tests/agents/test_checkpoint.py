"""DDPG checkpoints: a killed run resumes to the uninterrupted run; other runs' and torn files are
ignored; the file keeps its format."""

from __future__ import annotations

import dataclasses
import json
import pickle
import shutil

import gymnasium as gym
import make_old_checkpoint as old
import pytest

from mjinspect.agents import ddpg
from mjinspect.agents.common import checkpoint_summary_path
from mjinspect.agents.ddpg import training
from mjinspect.agents.ddpg.checkpoint import (
    CHECKPOINT_FORMAT,
    PICKLED_CLASSES,
    Checkpoint,
    fingerprint,
    load_state,
)

# Small nets, so that the runs are quick (the values of test_ddpg.SMALL).
SMALL = dataclasses.replace(
    ddpg.PRESETS["default"], hidden=(32, 32), batch_size=32, buffer_size=10_000, learning_starts=100
)


class _Killed(Exception):
    pass


def _kill_after(env_steps):
    def hook(_i, log):
        if log.env_steps > env_steps:
            raise _Killed

    return hook


@pytest.mark.parametrize("env_id", ["Hopper-v5", "HalfCheetah-v5"])
def test_a_run_resumed_from_its_checkpoint_is_the_uninterrupted_run(tmp_path, env_id):
    # OU noise (state across steps) and dropout (draws from the run's generator) included
    cfg = dataclasses.replace(SMALL, noise="ou", dropout=0.1, eval_interval=300, eval_episodes=1)
    kw = dict(seed=3, steps=2500)
    full = ddpg.train(gym.make(env_id, max_episode_steps=200), cfg, **kw)
    ckpt = Checkpoint(tmp_path / "run.ckpt", every=500)
    with pytest.raises(_Killed):
        ddpg.train(gym.make(env_id, max_episode_steps=200), cfg, **kw,
                   on_episode=_kill_after(1700), checkpoint=ckpt)  # fmt: skip
    assert ckpt.path.exists()
    summary = json.loads(checkpoint_summary_path(ckpt.path).read_text())
    resumed = ddpg.train(gym.make(env_id, max_episode_steps=200), cfg, **kw, checkpoint=ckpt)
    assert resumed.resumed_at_steps and 1000 <= resumed.resumed_at_steps[0] <= 1700
    assert summary["env_steps"] == resumed.resumed_at_steps[0]  # says how far the state got
    assert summary["elapsed_s"] == resumed.wall_offset_s and summary["episodes"] > 0
    assert resumed.wall_offset_s > 0
    assert resumed == full  # episodes, evaluations, notes (losses included), env steps
    times = [e.wall_time_s for e in resumed.evals]
    assert times == sorted(times)  # the evaluation clock continues across the resume


def test_a_checkpoint_of_another_run_or_a_torn_one_is_ignored(tmp_path):
    cfg = dataclasses.replace(SMALL, eval_interval=200, eval_episodes=0)
    env = lambda: gym.make("Hopper-v5")  # noqa: E731
    ckpt = Checkpoint(tmp_path / "run.ckpt", every=200)
    ddpg.train(env(), cfg, seed=1, steps=600, checkpoint=ckpt)  # leaves its last checkpoint
    assert ckpt.path.exists()
    other = ddpg.train(env(), cfg, seed=2, steps=600, checkpoint=ckpt)
    assert other.resumed_at_steps == []
    assert other == ddpg.train(env(), cfg, seed=2, steps=600)
    ckpt.path.write_bytes(ckpt.path.read_bytes()[:1000])  # torn
    torn = ddpg.train(env(), cfg, seed=2, steps=600, checkpoint=ckpt)
    assert torn.resumed_at_steps == [] and torn == other


def test_a_checkpoint_an_older_agent_wrote_is_not_carried_on(tmp_path, monkeypatch):
    # An agent version may compute a run differently (ddpg.AGENT_HISTORY): a run it began is
    # trained afresh, not finished by another version.
    cfg = dataclasses.replace(SMALL, eval_interval=200, eval_episodes=0)
    ckpt = Checkpoint(tmp_path / "run.ckpt", every=200)
    with monkeypatch.context() as m:
        m.setattr(training, "AGENT_VERSION", ddpg.AGENT_VERSION - 1)  # what train records
        ddpg.train(gym.make("Hopper-v5"), cfg, seed=1, steps=600, checkpoint=ckpt)
    assert ckpt.path.exists()
    fresh = ddpg.train(gym.make("Hopper-v5"), cfg, seed=1, steps=600, checkpoint=ckpt)
    assert fresh.resumed_at_steps == []
    ddpg.train(gym.make("Hopper-v5"), cfg, seed=1, steps=400, checkpoint=ckpt)
    assert ddpg.train(
        gym.make("Hopper-v5"), cfg, seed=1, steps=400, checkpoint=ckpt
    ).resumed_at_steps


def test_the_file_keeps_its_format_and_the_summary_says_how_far_it_got(tmp_path):
    """Checkpoints of runs in progress (under ``results/.partial/``) must load after an upgrade."""
    assert CHECKPOINT_FORMAT == "mjinspect-ddpg-checkpoint/1"
    cfg = dataclasses.replace(SMALL, noise="ou", eval_interval=200, eval_episodes=1)
    env = gym.make("Hopper-v5")
    ckpt = Checkpoint(tmp_path / "run.ckpt", every=200)
    result = ddpg.train(env, cfg, seed=1, steps=600, checkpoint=ckpt)
    state = pickle.loads(ckpt.path.read_bytes())
    assert list(state) == [
        "format", "fingerprint", "n_steps", "n_updates", "critic_loss", "mean_q", "eval_seeded",
        "elapsed_s", "rng", "env_rng", "eval_env_rng", "nets", "adam", "buffer", "noise", "result",
    ]  # fmt: skip
    assert state["format"] == CHECKPOINT_FORMAT
    assert state["fingerprint"] == fingerprint(
        env, cfg, seed=1, steps=600, episodes=None, agent_version=ddpg.AGENT_VERSION
    )
    assert state["fingerprint"]["env"][0] == "Hopper-v5" and state["fingerprint"]["seed"] == 1
    assert len(state["nets"]) == 4 and len(state["adam"]) == 2
    rows, _pos, size = state["buffer"]
    assert size == state["n_steps"] == len(rows) and state["noise"] is not None
    summary = json.loads(checkpoint_summary_path(ckpt.path).read_text())
    assert summary == {
        "env_steps": state["n_steps"],
        "episodes": len(state["result"].episodes),
        "elapsed_s": state["elapsed_s"],
    }
    # the last checkpoint came at an episode end: its logs are the finished run's up to there
    assert state["result"].episodes == result.episodes[: summary["episodes"]]
    assert state["n_steps"] == state["result"].episodes[-1].env_steps


def test_checkpoints_are_due_at_the_first_episode_end_past_each_multiple():
    ckpt = Checkpoint("unused", every=500)
    assert [ckpt.due_after(n) for n in (0, 499, 500, 1021, 1500)] == [500, 500, 1000, 1500, 2000]


def test_a_checkpoint_written_before_the_agent_became_a_package_loads_and_resumes(tmp_path):
    """The agent's modules moved (``mjinspect.agents.ddpg`` became a package); a checkpoint the
    agent wrote before (tests/agents/make_old_checkpoint.py) still loads, and its run resumes to
    the uninterrupted run."""
    ckpt = Checkpoint(tmp_path / "run.ckpt", every=old.EVERY)
    shutil.copyfile(old.FIXTURE, ckpt.path)
    run = dict(seed=old.SEED, steps=old.STEPS)
    env = gym.make(old.ENV_ID)
    # written by agent version 3: it loads whatever the installed version is
    saved = load_state(ckpt, fingerprint(env, old.CONFIG, **run, episodes=None, agent_version=3))
    assert saved is not None and saved["n_steps"] == old.SAVED_AT
    assert {type(saved["result"]), type(saved["result"].episodes[0])} <= set(
        PICKLED_CLASSES.values()
    )
    if ddpg.AGENT_VERSION != 3:  # a later version starts the run afresh (the test above)
        return
    resumed = ddpg.train(env, old.CONFIG, **run, checkpoint=ckpt)
    assert resumed.resumed_at_steps == [old.SAVED_AT]
    assert resumed == ddpg.train(gym.make(old.ENV_ID), old.CONFIG, **run)


def test_a_checkpoint_naming_a_class_it_cannot_hold_is_ignored(tmp_path):
    ckpt = Checkpoint(tmp_path / "run.ckpt", every=200)
    cfg = dataclasses.replace(SMALL, eval_episodes=0)
    env = gym.make("Hopper-v5")
    fp = fingerprint(env, cfg, seed=1, steps=600, episodes=None, agent_version=ddpg.AGENT_VERSION)
    ckpt.path.write_bytes(pickle.dumps({"format": CHECKPOINT_FORMAT, "fingerprint": fp,
                                        "result": dataclasses.replace(cfg)}))  # fmt: skip
    assert load_state(ckpt, fp) is None
    assert ddpg.train(env, cfg, seed=1, steps=600, checkpoint=ckpt).resumed_at_steps == []
