"""Write ``tests/data/ddpg-checkpoint-v1.ckpt``: a DDPG checkpoint as the agent wrote it before
``mjinspect.agents.ddpg`` became a package (commit fa76d42, where ``mjinspect.agents.ddpg`` was
one module and the checkpoint code ``mjinspect.agents.checkpoint``).

``test_checkpoint.py`` loads and resumes it with the installed agent: the checkpoints of runs in
progress (``results/.partial/``) must resume after the agent's modules move. The committed file
was written by that old commit (``PYTHONPATH=<a checkout of fa76d42> python
tests/agents/make_old_checkpoint.py``); rewriting it with newer code would make the test check only
that code's own files. A tiny run: 8 x 8 nets and the 151 transitions of its first checkpoint
(14 KB).
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import gymnasium as gym

from mjinspect.agents import ddpg

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "ddpg-checkpoint-v1.ckpt"
ENV_ID = "InvertedPendulum-v5"
SEED = 7
STEPS = 400
EVERY = 150  # the first checkpoint comes at the first episode end from env step 150
STOP_AFTER = 250  # stopped at the first episode end past this, before the second checkpoint
SAVED_AT = 151  # the env step of the checkpoint in the committed file
# OU noise (its state is saved), dropout (draws from the run's generator) and evaluations (the
# evaluation env's generator is saved): every part of the state is in the file.
CONFIG = ddpg.DDPGConfig(
    hidden=(8, 8),
    batch_size=16,
    buffer_size=1000,
    learning_starts=50,
    noise="ou",
    dropout=0.1,
    eval_interval=100,
    eval_episodes=1,
    note="the checkpoint fixture's tiny run",
)


class _Stopped(Exception):
    pass


def _stop(_episode: int, log) -> None:
    if log.env_steps > STOP_AFTER:
        raise _Stopped


def main(path: Path = FIXTURE) -> None:
    # ddpg.Checkpoint: the name the module had before the move too
    ckpt = ddpg.Checkpoint(path, every=EVERY)
    with contextlib.suppress(_Stopped):
        ddpg.train(
            gym.make(ENV_ID), CONFIG, seed=SEED, steps=STEPS, on_episode=_stop, checkpoint=ckpt
        )
    print(f"wrote {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else FIXTURE)
