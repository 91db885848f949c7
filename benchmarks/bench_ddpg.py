"""DDPG benchmarks: training speed against stable-baselines3, and a learning check.

``speed`` times training env steps per second (after ``learning_starts``, train_freq=1,
gradient_steps=1) on HalfCheetah-v5 for ours and, if it can be imported, stable-baselines3's DDPG
with identical network sizes, batch size, buffer, learning rates, τ, γ, noise and update schedule,
in the same process, and prints the ratio. The BLAS/torch thread count is set once for both
(``--threads``, default 1: the machine is shared; the environment variables are set before numpy
is imported, and ``torch.set_num_threads`` for torch).

``learn`` trains a preset on a task for several seeds one after another and prints the evaluation
returns (the learning check: default preset, InvertedPendulum-v5, 30k steps, seeds 0, 1, 2).

``sb3-run`` trains stable-baselines3's DDPG with a preset's settings (network sizes, noise, random
steps, batch, buffer, learning rates, τ, γ, update schedule) and evaluates it on the same schedule
as ours (``eval_interval`` steps, ``eval_episodes`` deterministic episodes on a separate env),
writing an external run record (schema ``mjinspect-external-run/1``) that the site shows beside
mjinspect's own records of the same task and preset. Run it while one of ours trains on the other
core, so both see the same machine::

    mjinspect bench --algo ddpg --env HalfCheetah-v5 --preset default --seeds 1 --steps 300000 &
    /tmp/sb3venv/bin/python benchmarks/bench_ddpg.py sb3-run --seed 0 --steps 100000 \
        --out results/external/sb3/HalfCheetah-v5-ddpg-default-seed0.json

SB3 is not a dependency of mjinspect; run from a scratch venv that has it::

    python -m venv /tmp/sb3venv
    /tmp/sb3venv/bin/pip install torch==2.13.0 stable-baselines3 "gymnasium[mujoco]" \
        -e /work/main -c /work/main/constraints.txt
    /tmp/sb3venv/bin/python benchmarks/bench_ddpg.py speed
    python benchmarks/bench_ddpg.py learn --seeds 0,1,2 --steps 30000
"""

from __future__ import annotations

import argparse
import os
import sys


def _set_threads(n: int) -> None:
    # BLAS libraries read these once, when they are loaded: must run before numpy is imported.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(n)


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--threads", type=int, default=1, help="BLAS and torch threads (default 1)")
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("speed", help="steps/s of ours vs stable-baselines3")
    s.add_argument("--env", default="HalfCheetah-v5")
    s.add_argument("--steps", type=int, default=3000, help="timed training steps")
    s.add_argument("--learning-starts", type=int, default=1000)
    s.add_argument(
        "--sizes",
        default="32-64-32-16:100,400-300:256",
        help="comma-separated HIDDEN:BATCH settings, hidden widths joined by '-'",
    )
    s.add_argument("--repeats", type=int, default=1, help="timings per setting (best is kept)")
    s.add_argument("--no-sb3", action="store_true")
    t = sub.add_parser("_time", help="(internal) time one implementation in this process")
    t.add_argument("impl", choices=("ours", "sb3", "sb3-check"))
    t.add_argument("spec")
    t.add_argument("--env", default="HalfCheetah-v5")
    t.add_argument("--steps", type=int, default=3000)
    t.add_argument("--learning-starts", type=int, default=1000)
    lrn = sub.add_parser("learn", help="evaluation returns of a preset over seeds")
    lrn.add_argument("--env", default="InvertedPendulum-v5")
    lrn.add_argument("--preset", default="default")
    lrn.add_argument("--steps", type=int, default=30_000)
    lrn.add_argument("--seeds", default="0,1,2")
    lrn.add_argument("--eval-interval", type=int, default=1000)
    lrn.add_argument("--eval-episodes", type=int, default=5)
    lrn.add_argument("--target", type=float, default=1000.0, help="evaluation return to reach")
    c = sub.add_parser("checkpoint", help="cost of DDPG checkpoints: seconds per save, size")
    c.add_argument("--env", default="HalfCheetah-v5")
    c.add_argument("--steps", type=int, default=20_000)
    c.add_argument("--every", type=int, default=5_000)
    r = sub.add_parser("sb3-run", help="train stable-baselines3's DDPG with a preset, record it")
    r.add_argument("--env", default="HalfCheetah-v5")
    r.add_argument("--preset", default="default")
    r.add_argument("--steps", type=int, default=100_000)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--out", required=True, help="path of the JSON record to write")
    r.add_argument(
        "--beside",
        metavar="KEY",
        help="the key of our run record that trains at the same time, one core each, with "
        "nothing else running: the pair whose wall times the reference target compares",
    )
    return p.parse_args()


def _bench_config(spec: str, starts: int, n: int):  # -> ddpg.DDPGConfig
    """The config timed for one HIDDEN:BATCH setting, shared by both implementations."""
    import dataclasses

    from mjinspect.agents import ddpg

    hidden_s, batch_s = spec.split(":")
    # Identical settings on both sides: default preset values, these sizes, no dropout (SB3's
    # MlpPolicy has none), tanh actor output (SB3's actor always squashes), Gaussian noise.
    return dataclasses.replace(
        ddpg.PRESETS["default"],
        hidden=tuple(int(h) for h in hidden_s.split("-")),
        batch_size=int(batch_s),
        buffer_size=starts + n + 1,
        learning_starts=starts,
        eval_episodes=0,
    )


def _time_ours(env_id: str, spec: str, starts: int, n: int) -> float:
    import time

    import gymnasium as gym

    from mjinspect.agents import ddpg

    cfg = _bench_config(spec, starts, n)
    # Same seed, so both runs share their first `starts` steps exactly; the difference of the two
    # wall times is the cost of the `n` training steps (updates + acting + env steps).
    env = gym.make(env_id)
    t0 = time.perf_counter()
    ddpg.train(env, cfg, seed=0, steps=starts)
    t1 = time.perf_counter()
    result = ddpg.train(env, cfg, seed=0, steps=starts + n)
    t2 = time.perf_counter()
    assert result.notes["gradient_steps"] == n + 1
    return n / ((t2 - t1) - (t1 - t0))


def _time_sb3(env_id: str, spec: str, starts: int, n: int, threads: int) -> float:
    import time

    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import DDPG
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(threads)
    cfg = _bench_config(spec, starts, n)

    class Clock(BaseCallback):
        """Starts the clock after the first env step that is followed by a gradient step."""

        start = 0.0

        def _on_step(self) -> bool:
            if self.num_timesteps == starts + 1:
                self.start = time.perf_counter()
            return True

    env = gym.make(env_id)
    act_dim = env.action_space.shape[0]
    model = DDPG(
        "MlpPolicy",
        env,
        learning_rate=cfg.actor_lr,
        buffer_size=cfg.buffer_size,
        learning_starts=starts,
        batch_size=cfg.batch_size,
        tau=cfg.tau,
        gamma=cfg.gamma,
        train_freq=cfg.train_freq,
        gradient_steps=cfg.gradient_steps,
        action_noise=NormalActionNoise(np.zeros(act_dim), cfg.noise_sigma * np.ones(act_dim)),
        policy_kwargs={"net_arch": list(cfg.hidden)},
        device="cpu",
        seed=0,
    )
    clock = Clock()
    model.learn(total_timesteps=starts + 1 + n, callback=clock)
    return n / (time.perf_counter() - clock.start)


def _speed(args: argparse.Namespace) -> None:
    import subprocess

    # Each timing runs in its own process: torch's OpenMP pool and numpy's OpenBLAS pool in one
    # process spin against each other on a 2-core machine and slow both down.
    def run(impl: str, spec: str) -> float | None:
        cmd = [
            sys.executable,
            __file__,
            "--threads",
            str(args.threads),
            "_time",
            impl,
            spec,
            "--env",
            args.env,
            "--steps",
            str(args.steps),
            "--learning-starts",
            str(args.learning_starts),
        ]
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            print(f"{impl} failed:\n{out.stderr[-2000:]}", file=sys.stderr)
            return None
        return float(out.stdout.strip().splitlines()[-1])

    have_sb3 = not args.no_sb3 and run("sb3-check", "1:1") is not None
    if not args.no_sb3 and not have_sb3:
        print(
            "stable-baselines3 not importable with this python: timing ours only", file=sys.stderr
        )
    print(
        f"{args.env}, {args.steps} timed training steps after {args.learning_starts} random "
        f"steps, train_freq=1, gradient_steps=1, threads={args.threads}",
        flush=True,
    )
    for spec in args.sizes.split(","):
        cfg = _bench_config(spec, args.learning_starts, args.steps)
        ours = max((run("ours", spec) or 0.0) for _ in range(args.repeats))
        line = f"hidden={list(cfg.hidden)} batch={cfg.batch_size}: ours {ours:8.1f} steps/s"
        if have_sb3:
            theirs = max((run("sb3", spec) or float("nan")) for _ in range(args.repeats))
            line += f" | sb3 {theirs:8.1f} steps/s | ratio {ours / theirs:5.2f}x"
        print(line, flush=True)


def _time(args: argparse.Namespace) -> None:
    if args.impl == "sb3-check":
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401

        print(0.0)
    elif args.impl == "ours":
        print(_time_ours(args.env, args.spec, args.learning_starts, args.steps))
    else:
        print(_time_sb3(args.env, args.spec, args.learning_starts, args.steps, args.threads))


def _learn(args: argparse.Namespace) -> None:
    import dataclasses
    import time

    import gymnasium as gym
    import numpy as np

    from mjinspect.agents import ddpg

    cfg = dataclasses.replace(
        ddpg.PRESETS[args.preset],
        eval_interval=args.eval_interval,
        eval_episodes=args.eval_episodes,
    )
    reached = 0
    seeds = [int(s) for s in args.seeds.split(",")]
    for seed in seeds:
        env = gym.make(args.env)
        t0 = time.perf_counter()
        result = ddpg.train(env, cfg, seed=seed, steps=args.steps)
        wall = time.perf_counter() - t0
        means = [float(np.mean(e.returns)) for e in result.evals]
        first = next(
            (e.env_steps for e, m in zip(result.evals, means, strict=True) if m >= args.target),
            None,
        )
        reached += first is not None
        curve = " ".join(
            f"{e.env_steps // 1000}k:{m:.0f}" for e, m in zip(result.evals, means, strict=True)
        )
        print(
            f"seed {seed}: {wall:.0f} s, best eval {max(means):.1f}, final eval {means[-1]:.1f}, "
            f"first >= {args.target:g} at {first} steps",
            flush=True,
        )
        print(f"  eval curve (steps:mean return): {curve}", flush=True)
    print(
        f"{args.preset} on {args.env}, {args.steps} steps: evaluation return reached "
        f"{args.target:g} on {reached} of {len(seeds)} seeds"
    )


def _checkpoint(args: argparse.Namespace) -> None:
    """Train the default preset's settings (small nets, so the run is quick) with and without
    checkpoints in one process, and time the saves themselves."""
    import dataclasses
    import tempfile
    import time
    from pathlib import Path

    import gymnasium as gym

    from mjinspect.agents import checkpoint, ddpg

    cfg = dataclasses.replace(
        ddpg.PRESETS["default"], hidden=(64, 64), learning_starts=1000, eval_episodes=0
    )
    saves: list[float] = []
    real = checkpoint.atomic_write_bytes

    def timed(path, data):  # the save as train does it, timed
        t = time.perf_counter()
        out = real(path, data)
        saves.append(time.perf_counter() - t)
        return out

    with tempfile.TemporaryDirectory() as tmp:
        ckpt = checkpoint.Checkpoint(Path(tmp) / "run.ckpt", every=args.every)
        t0 = time.perf_counter()
        plain = ddpg.train(gym.make(args.env), cfg, seed=0, steps=args.steps)
        t1 = time.perf_counter()
        checkpoint.atomic_write_bytes = timed
        try:
            with_ckpt = ddpg.train(
                gym.make(args.env), cfg, seed=0, steps=args.steps, checkpoint=ckpt
            )
        finally:
            checkpoint.atomic_write_bytes = real
        t2 = time.perf_counter()
        size = ckpt.path.stat().st_size
    assert plain == with_ckpt
    print(
        f"{args.env}, {args.steps} steps, checkpoint every {args.every}: {len(saves)} saves, "
        f"{1000 * max(saves):.0f} ms for the largest ({size / 2**20:.1f} MiB, a buffer of "
        f"{args.steps} transitions); run {t1 - t0:.1f} s without, {t2 - t1:.1f} s with "
        f"checkpoints; same result: yes"
    )
    per_step = size / args.steps
    big = per_step * 300_000
    save_s = max(saves) / size * big
    print(
        f"extrapolated to a 300k-step run: a {big / 2**20:.0f} MiB checkpoint saved in "
        f"≈ {1000 * save_s:.0f} ms every 25k steps; at ≈ 100 env steps/s with [400, 300] nets "
        f"those 25k steps take ≈ 250 s, an overhead of {100 * save_s / 250:.2f}%"
    )


def _sb3_run(args: argparse.Namespace) -> None:
    import importlib.metadata as md
    import json
    import platform
    import time
    from datetime import UTC, datetime

    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3 import DDPG
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    from mjinspect.agents import ddpg
    from mjinspect.atomic import atomic_write_text
    from mjinspect.versions import machine

    torch.set_num_threads(args.threads)
    cfg = ddpg.PRESETS[args.preset]
    if cfg.noise != "gaussian" or cfg.dropout or not cfg.tanh_output or cfg.critic_hidden:
        raise SystemExit(
            f"preset {args.preset}: SB3's DDPG cannot express it (noise, dropout, ...)"
        )
    env, eval_env = gym.make(args.env), gym.make(args.env)
    act_dim = env.action_space.shape[0]
    evaluations: list[dict] = []
    started = time.perf_counter()

    class Evaluate(BaseCallback):
        """Every eval_interval env steps, eval_episodes deterministic episodes on eval_env."""

        def _on_step(self) -> bool:
            if self.num_timesteps % cfg.eval_interval == 0 or self.num_timesteps == args.steps:
                reached = time.perf_counter() - started
                returns, lengths = [], []
                for k in range(cfg.eval_episodes):
                    obs, _ = eval_env.reset(
                        seed=args.seed + 10_000 if not evaluations and k == 0 else None
                    )
                    ret, n, done = 0.0, 0, False
                    while not done:
                        action, _ = self.model.predict(obs, deterministic=True)
                        obs, reward, term, trunc, _ = eval_env.step(action)
                        ret, n, done = ret + float(reward), n + 1, term or trunc
                    returns.append(ret)
                    lengths.append(n)
                evaluations.append(
                    {
                        "env_steps": self.num_timesteps,
                        "returns": returns,
                        "lengths": lengths,
                        "wall_time_s": reached,
                    }
                )
                print(
                    f"{self.num_timesteps} steps, {reached:.0f} s: eval {np.mean(returns):.1f}",
                    flush=True,
                )
            return True

    model = DDPG(
        "MlpPolicy",
        env,
        learning_rate=cfg.actor_lr,
        buffer_size=cfg.buffer_size,
        learning_starts=cfg.learning_starts,
        batch_size=cfg.batch_size,
        tau=cfg.tau,
        gamma=cfg.gamma,
        train_freq=cfg.train_freq,
        gradient_steps=cfg.gradient_steps,
        action_noise=NormalActionNoise(
            cfg.noise_mu * np.ones(act_dim), cfg.noise_sigma * np.ones(act_dim)
        ),
        policy_kwargs={"net_arch": list(cfg.hidden)},
        device="cpu",
        seed=args.seed,
    )
    model.learn(total_timesteps=args.steps, callback=Evaluate())
    wall = time.perf_counter() - started
    record = {
        "schema": "mjinspect-external-run/1",
        "library": "stable-baselines3",
        "algo": "ddpg",
        "env_id": args.env,
        "preset": args.preset,
        "seed": args.seed,
        "env_steps": args.steps,
        "settings": {
            "net_arch": list(cfg.hidden),
            "learning_rate": cfg.actor_lr,
            "buffer_size": cfg.buffer_size,
            "learning_starts": cfg.learning_starts,
            "batch_size": cfg.batch_size,
            "tau": cfg.tau,
            "gamma": cfg.gamma,
            "train_freq": cfg.train_freq,
            "gradient_steps": cfg.gradient_steps,
            "action_noise": f"NormalActionNoise(mean={cfg.noise_mu}, sigma={cfg.noise_sigma})",
            "eval_interval": cfg.eval_interval,
            "eval_episodes": cfg.eval_episodes,
            "torch_threads": args.threads,
        },
        "command": "python " + " ".join(sys.argv),
        "beside": None
        if args.beside is None
        else {
            "key": args.beside,
            "note": "trained at the same time as this mjinspect run, one core each, with "
            "nothing else running",
        },
        "machine": machine(),
        "versions": {
            "python": platform.python_version(),
            **{
                pkg: md.version(pkg)
                for pkg in ("stable-baselines3", "torch", "gymnasium", "mujoco")
            },
        },
        "evaluations": evaluations,
        "timing": {
            "wall_time_s": wall,
            "env_steps_per_s": args.steps / wall,
            "finished_at": datetime.now(UTC).isoformat(timespec="seconds"),
        },
    }
    atomic_write_text(args.out, json.dumps(record, indent=1) + "\n")
    print(f"wrote {args.out}: {wall:.0f} s, final eval {np.mean(evaluations[-1]['returns']):.1f}")


def main() -> None:
    args = _parse()
    _set_threads(args.threads)
    {
        "speed": _speed,
        "_time": _time,
        "learn": _learn,
        "sb3-run": _sb3_run,
        "checkpoint": _checkpoint,
    }[args.cmd](args)


if __name__ == "__main__":
    main()
