"""Cost of tabular training per env step, against the raw ``env.step`` loop, side by side.

Measured in one process, interleaved over ``--repeats`` rounds (the best round of each is kept,
which filters out other processes' load on a shared machine), as process CPU time per env step
(wall time is printed too):

* **raw, random**: ``env.step`` of pre-drawn uniform random actions (drawn before the clock
  starts, so the loop times the env alone), resetting at episode ends;
* **raw, replay**: ``env.step`` of exactly the actions the tabular run took, with its reset
  seeds (recorded in an untimed run; training is deterministic). The physics cost depends on the
  state the policy drives the env into (contacts), so this is the env cost of the same
  trajectories, the fair baseline for "what the agent adds". For the sweep the runs' envs are
  stepped round-robin, as the sweep does;
* **lone**: one tabular run (`mjinspect.agents.tabular.lockstep.Lockstep` of one run), evaluation
  off;
* **lone, batch path**: the same run forced through the batched path (why a lone run takes the
  scalar path);
* **sweep**: ``--alphas`` × ``--seeds`` runs in lockstep in one process
  (`mjinspect.agents.tabular.lockstep.train_lockstep`), 5 α × 2 seeds by default.

Prints µs per env step and the ratios lone / raw and sweep / raw (targets: ≤ 1.30 and ≤ 1.10).
The rollout statistics for the bounds are computed once, outside the clock, and so is building
each group (writing its Q tables, ~1 ms per MiB on fresh memory; printed separately): the ratios
are the per-step cost of training, which is what a 500-episode run is made of.

Run: ``python benchmarks/bench_tabular.py [--env HalfCheetah-v5] [--steps 20000] [--repeats 3]``
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from mjinspect.agents import tabular
from mjinspect.agents.tabular import lockstep
from mjinspect.introspect.rollout import rollout_stats


class Recorder(gym.Wrapper):
    """Records every reset seed and action (for the replay baseline; never timed)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.events: list[tuple[str, object]] = []

    def reset(self, *, seed=None, options=None):
        self.events.append(("reset", seed))
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self.events.append(("step", np.array(action, copy=True)))
        return self.env.step(action)


def clocked(fn: Callable[[], int]) -> tuple[float, float]:
    """(CPU seconds, wall seconds) per env step of ``fn``, which returns its env steps."""
    cpu, wall = time.process_time(), time.perf_counter()
    steps = fn()
    return (time.process_time() - cpu) / steps, (time.perf_counter() - wall) / steps


def raw_random(env_id: str, steps: int, seed: int) -> Callable[[], int]:
    env = gym.make(env_id)
    rng = np.random.default_rng(seed)
    low, high = env.action_space.low, env.action_space.high
    actions = rng.uniform(low, high, size=(steps, low.size)).astype(env.action_space.dtype)
    env.reset(seed=seed)

    def loop() -> int:
        step, reset = env.step, env.reset
        for t in range(steps):
            _, _, te, tr, _ = step(actions[t])
            if te or tr:
                reset()
        return steps

    return loop


def raw_replay(env_id: str, tapes: list[list[tuple[str, object]]]) -> Callable[[], int]:
    """Step one env per tape round-robin, each replaying its tape's resets and actions."""
    envs = [gym.make(env_id) for _ in tapes]
    cursors = [iter(tape) for tape in tapes]

    def loop() -> int:
        steps = 0
        live = list(range(len(envs)))
        while live:
            for i in list(live):
                for kind, value in cursors[i]:
                    if kind == "reset":
                        envs[i].reset(seed=value)
                        continue
                    envs[i].step(value)
                    steps += 1
                    break
                else:
                    live.remove(i)
        return steps

    return loop


def tabular_runs(
    env_id: str, steps: int, cfgs, seeds, stats, batch, *, record: bool = False
) -> tuple[Callable[[], int], list[Recorder]]:
    """The training loop of a lockstep group, built (tables allocated) outside the clock."""
    envs = [gym.make(env_id) for _ in cfgs]
    if record:
        envs = [Recorder(e) for e in envs]
    start = time.process_time()
    group = lockstep.Lockstep(envs, cfgs, seeds, stats=stats)
    SETUP[len(cfgs)] = min(SETUP.get(len(cfgs), float("inf")), time.process_time() - start)

    def loop() -> int:
        results = group.train(steps=steps, batch=batch)
        return sum(r.env_steps for r in results)

    return loop, envs  # type: ignore[return-value]


SETUP: dict[int, float] = {}  # runs in the group -> CPU seconds to build it (tables written)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default="HalfCheetah-v5")
    parser.add_argument("--steps", type=int, default=30_000, help="env steps per run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--alphas", default="0.01,0.05,0.1,0.5,1")
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--algo", default="qlearning", choices=tabular.ALGOS)
    args = parser.parse_args()

    base = dataclasses.replace(tabular.PRESETS["paper"], algo=args.algo, eval_episodes=0)
    stats = rollout_stats(gym.make(args.env), steps=base.stats_steps, seed=base.stats_seed)
    alphas = [float(a) for a in args.alphas.split(",")]
    seeds = [int(s) for s in args.seeds.split(",")]
    grid = [(dataclasses.replace(base, alpha=a), s) for a in alphas for s in seeds]
    sweep_cfgs, sweep_seeds = [c for c, _ in grid], [s for _, s in grid]

    # Untimed: record what the lone run and the sweep do, for the replay baselines.
    lone_rec, lone_envs = tabular_runs(args.env, args.steps, [base], [0], stats, None, record=True)
    lone_rec()
    sweep_rec, sweep_envs = tabular_runs(
        args.env, args.steps, sweep_cfgs, sweep_seeds, stats, None, record=True
    )
    sweep_rec()

    best: dict[str, tuple[float, float]] = {}
    for rep in range(args.repeats):
        cases = {
            "raw, random": raw_random(args.env, args.steps, rep),
            "raw, replay lone": raw_replay(args.env, [lone_envs[0].events]),
            "lone": tabular_runs(args.env, args.steps, [base], [0], stats, None)[0],
            "lone, batch path": tabular_runs(args.env, args.steps, [base], [0], stats, True)[0],
            f"raw, replay sweep of {len(grid)}": raw_replay(
                args.env, [e.events for e in sweep_envs]
            ),
            f"sweep of {len(grid)}": tabular_runs(
                args.env, args.steps, sweep_cfgs, sweep_seeds, stats, None
            )[0],
        }
        for name, fn in cases.items():
            cpu, wall = clocked(fn)
            old = best.get(name, (float("inf"), float("inf")))
            best[name] = (min(old[0], cpu), min(old[1], wall))
        print(f"round {rep + 1}: " + ", ".join(f"{k} {v[0] * 1e6:.1f}" for k, v in best.items()))

    print(f"\n{args.env}, {args.algo}, {args.steps} steps per run, best of {args.repeats}:")
    print(f"  {'':26s} {'CPU µs/step':>12s} {'wall µs/step':>13s}")
    for name, (cpu, wall) in best.items():
        print(f"  {name:26s} {cpu * 1e6:12.1f} {wall * 1e6:13.1f}")
    sweep = f"sweep of {len(grid)}"
    pairs = [
        ("lone / raw, replay lone", "lone", "raw, replay lone", 1.30),
        ("lone / raw, random", "lone", "raw, random", 1.30),
        (f"{sweep} / raw, replay sweep", sweep, f"raw, replay {sweep}", 1.10),
        (f"{sweep} / raw, random", sweep, "raw, random", 1.10),
        ("lone batch path / raw, replay", "lone, batch path", "raw, replay lone", None),
    ]
    for runs, seconds in sorted(SETUP.items()):
        print(f"  building a group of {runs} (tables written once): {seconds:.3f} s CPU, excluded")
    print("\nratios (CPU time; wall time in brackets):")
    for label, num, den, target in pairs:
        cpu = best[num][0] / best[den][0]
        wall = best[num][1] / best[den][1]
        goal = f"  target ≤ {target:.2f}" if target else ""
        print(f"  {label:36s} ×{cpu:.3f} (×{wall:.3f}){goal}")


if __name__ == "__main__":
    main()
