"""DDPG benchmarks: training speed against stable-baselines3 and the sgemm floor, and a learning
check.

``speed`` measures, for each HIDDEN:BATCH setting on HalfCheetah-v5 (train_freq=1,
gradient_steps=1, ``--steps`` training steps after ``--learning-starts`` random ones), in one run:

* **the sgemm floor**: every matrix product one training step runs (5 forwards, 3 backwards), each
  timed alone in a loop on one thread; their sum is the time a step cannot go below with this BLAS,
  and their FLOPs over it the sgemm GFLOP/s of these shapes;
* **ours in process** (``ddpg.train``, the difference of a ``starts`` and a ``starts + steps`` run,
  so the random steps, setup and env creation cancel), **ours through ``mjinspect bench``** as a
  user runs it (a fresh process per budget, default options, the same difference of wall times),
  and **stable-baselines3's DDPG** with identical settings (clock started at its first gradient
  step) — each in its own process, first one at a time ("alone"), then ours and SB3 started
  together, pinned to one core each ("at once");
* **the per-part profile** of our training step (MLP forwards, backwards, the Adam steps with the
  soft target updates inside, buffer sampling, acting, env steps, the rest), from an instrumented
  run.

With ``--repeats N`` every figure is measured N times and the median printed, beside each try. The
machine's load average is printed at the start and the end: the ratios are measured side by side
and tolerate some load, the absolute figures do not. BLAS and torch run ``--threads`` threads
(default 1; the environment variables are set before numpy is imported, and
``torch.set_num_threads`` for torch); ``mjinspect bench`` trains on one BLAS thread by itself.

``learn`` trains a preset on a task for several seeds one after another and prints the evaluation
returns (the learning check: default preset, InvertedPendulum-v5, 30k steps, seeds 0, 1, 2).

``reproduce`` retrains the first steps of recorded runs with the installed agent and says whether
their episodes and evaluations come out the same, bit for bit (learning unchanged, without
retraining whole runs).

``sb3-run`` trains stable-baselines3's DDPG with a preset's settings (network sizes, noise, random
steps, batch, buffer, learning rates, τ, γ, update schedule) and evaluates it on the same schedule
as ours (``eval_interval`` steps, ``eval_episodes`` deterministic episodes on a separate env),
writing an external run record (schema ``mjinspect-external-run/1``) that the site shows beside
mjinspect's own records of the same task and preset. Where the env's last step of an episode has
a success flag (``info["is_success"]`` on Fetch and Hand, ``info["success"]`` on Maze;
``--success-key`` names another), each evaluation also keeps every episode's success. With
``--her`` it trains a goal env (Dict observation, ``compute_reward``) with
``DDPG("MultiInputPolicy", replay_buffer_class=HerReplayBuffer, n_sampled_goal=4,
goal_selection_strategy="future")`` and the ``her-sb3`` preset's settings. Run it while one of
ours trains on the other core, so both see the same machine::

    mjinspect bench --algo ddpg --env HalfCheetah-v5 --preset default --seeds 1 --steps 300000 &
    /tmp/sb3venv/bin/python benchmarks/bench_ddpg.py sb3-run --seed 0 --steps 100000 \
        --out results/external/sb3/HalfCheetah-v5-ddpg-default-seed0.json

Fetch builds only on mujoco 3.3.0 (``constraints-mujoco33.txt``); a scratch venv for ``--her``::

    python -m venv /tmp/sb3her
    /tmp/sb3her/bin/pip install torch==2.13.0 stable-baselines3 -e "/work/main[robotics]" \
        -c /work/main/constraints-mujoco33.txt
    /tmp/sb3her/bin/python benchmarks/bench_ddpg.py --threads 1 sb3-run --her --env FetchReach-v4 \
        --seed 0 --steps 20000 --out results/external/sb3/FetchReach-v4-ddpg-her-sb3-seed0.json

SB3 is not a dependency of mjinspect; run from a scratch venv that has it::

    python -m venv /tmp/sb3venv
    /tmp/sb3venv/bin/pip install torch==2.13.0 stable-baselines3 "gymnasium[mujoco]" \
        -e /work/main -c /work/main/constraints.txt
    /tmp/sb3venv/bin/python benchmarks/bench_ddpg.py speed --repeats 3
    python benchmarks/bench_ddpg.py learn --seeds 0,1,2 --steps 30000
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any


def _set_threads(n: int) -> None:
    # BLAS libraries read these once, when they are loaded: must run before numpy is imported.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(n)


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--threads", type=int, default=1, help="BLAS and torch threads (default 1)")
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("speed", help="steps/s of ours vs stable-baselines3, and the sgemm floor")
    s.add_argument("--env", default="HalfCheetah-v5")
    s.add_argument("--steps", type=int, default=2000, help="timed training steps")
    s.add_argument("--learning-starts", type=int, default=1000)
    s.add_argument(
        "--sizes",
        default="32-64-32-16:100,400-300:256",
        help="comma-separated HIDDEN:BATCH settings, hidden widths joined by '-'",
    )
    s.add_argument("--repeats", type=int, default=1, help="tries per figure (the median is kept)")
    s.add_argument("--no-sb3", action="store_true")
    s.add_argument(
        "--cli-steps",
        type=int,
        help="training steps of the `mjinspect bench` timing (default: --steps); small nets train "
        "so fast that the two processes' start-up times, which the difference cancels only on "
        "average, need a longer run; learning_starts + this at most eval_interval (5000) keeps "
        "both runs at one evaluation",
    )
    s.add_argument("--no-cli", action="store_true", help="skip the `mjinspect bench` timings")
    s.add_argument("--no-at-once", action="store_true", help="skip the side-by-side timings")
    s.add_argument(
        "--mjinspect",
        help="the `mjinspect` command to time (default: the one beside this python, else "
        "`python -m mjinspect`)",
    )
    t = sub.add_parser("_time", help="(internal) time one implementation in this process")
    t.add_argument("impl", choices=("ours", "sb3", "sb3-check", "floor", "profile"))
    t.add_argument("spec")
    t.add_argument("--env", default="HalfCheetah-v5")
    t.add_argument("--steps", type=int, default=2000)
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
    rep = sub.add_parser(
        "reproduce", help="retrain the start of recorded runs and compare with their records"
    )
    rep.add_argument("records", nargs="+", help="run record JSON files (DDPG)")
    rep.add_argument("--steps", type=int, required=True, help="env steps to retrain")
    r = sub.add_parser("sb3-run", help="train stable-baselines3's DDPG with a preset, record it")
    r.add_argument("--env", default="HalfCheetah-v5")
    r.add_argument("--preset", help="default: `default`, or `her-sb3` with --her")
    r.add_argument(
        "--her",
        action="store_true",
        help="a goal env (Dict observation, compute_reward): MultiInputPolicy with "
        "HerReplayBuffer(n_sampled_goal=4, goal_selection_strategy='future')",
    )
    r.add_argument(
        "--success-key",
        help="the info key of an episode's success, read at its last step (default: the first "
        "of is_success, success the env's info has; none: no successes recorded)",
    )
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="change a number of the preset SB3 reads (as `mjinspect bench --set`), e.g. "
        "learning_starts=300; recorded in the record's overrides",
    )
    r.add_argument("--steps", type=int, default=100_000)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--out", required=True, help="path of the JSON record to write")
    r.add_argument(
        "--beside",
        metavar="KEY",
        help="the key of our run record that trains at the same time, one core each, with "
        "nothing else running: the pair whose wall times the reference target compares",
    )
    r.add_argument(
        "--beside-note",
        default="trained at the same time as this mjinspect run, one core each, with nothing "
        "else running",
        help="how the pair was trained, kept in the record (say so when it was not at once)",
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


def _env_dims(env_id: str) -> tuple[int, int]:
    import gymnasium as gym

    env = gym.make(env_id)
    dims = env.observation_space.shape[0], env.action_space.shape[0]
    env.close()
    return dims


def _sgemm_shapes(
    obs_dim: int, act_dim: int, hidden: tuple[int, ...], batch: int
) -> list[tuple[str, int, int, int]]:
    """Every sgemm of one training step, in order, as ``(layout, m, k, n)``, following
    `mjinspect.agents.ddpg.mlp.MLP`: a layer's input carries a ones column, so a forward is
    ``(batch x fan_in+1) @ (fan_in+1 x fan_out)``; a backward takes ``input.T @ grad`` for the
    weights and bias together and ``grad @ block.T`` into the layer below, and into the critic's
    action columns only for the actor's dQ/da. Products over one column (the critic's single
    output) are broadcast multiplies, not sgemm, and are left out."""
    actor = (obs_dim, *hidden, act_dim)
    critic = (obs_dim + act_dim, *hidden, 1)
    out: list[tuple[str, int, int, int]] = []

    def forward(sizes: tuple[int, ...]) -> None:
        out.extend(("x @ W", batch, a + 1, b) for a, b in zip(sizes[:-1], sizes[1:], strict=True))

    def backward(sizes: tuple[int, ...], *, params: bool, input_cols: int = 0) -> None:
        for i in range(len(sizes) - 2, -1, -1):
            fan_in, fan_out = sizes[i], sizes[i + 1]
            if params:
                out.append(("x.T @ g", fan_in + 1, batch, fan_out))
            if fan_out > 1 and (i > 0 or input_cols):
                out.append(("g @ W.T", batch, fan_out, fan_in + 1 if i > 0 else input_cols))

    forward(actor)  # target actor on s'
    forward(critic)  # target critic on (s', mu'(s'))
    forward(critic)  # critic on (s, a)
    backward(critic, params=True)
    forward(actor)  # actor on s
    forward(critic)  # critic on (s, mu(s))
    backward(critic, params=False, input_cols=act_dim)  # dQ/da only
    backward(actor, params=True)
    return out


def _time_floor(env_id: str, spec: str) -> dict[str, float]:
    """Each sgemm of one training step timed alone (best of 5 loops), summed."""
    import time

    import numpy as np

    hidden_s, batch_s = spec.split(":")
    obs_dim, act_dim = _env_dims(env_id)
    shapes = _sgemm_shapes(
        obs_dim, act_dim, tuple(int(h) for h in hidden_s.split("-")), int(batch_s)
    )
    rng = np.random.default_rng(0)
    total_s = flops = 0.0
    for layout, m, k, n in shapes:
        # the same memory layout as the MLP's: a transposed view of a C-ordered input, or of a
        # C-ordered block
        a = rng.standard_normal((k, m) if layout == "x.T @ g" else (m, k)).astype(np.float32)
        b = rng.standard_normal((n, k) if layout == "g @ W.T" else (k, n)).astype(np.float32)
        a = a.T if layout == "x.T @ g" else a
        b = b.T if layout == "g @ W.T" else b
        c = np.empty((m, n), dtype=np.float32)
        reps = max(5, int(2e7 / (m * k * n)))
        best = math.inf
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(reps):
                np.matmul(a, b, out=c)
            best = min(best, (time.perf_counter() - t0) / reps)
        total_s += best
        flops += 2.0 * m * k * n
    return {"floor_ms": 1e3 * total_s, "mflop": flops / 1e6, "gflops": flops / total_s / 1e9,
            "matmuls": len(shapes)}  # fmt: skip


def _profile_ours(env_id: str, spec: str, starts: int, n: int) -> dict[str, float]:
    """Milliseconds per training step in each part of ours, from runs of ``starts`` and
    ``starts + n`` steps with every part's calls timed (the difference, so the random steps
    cancel)."""
    import time

    import gymnasium as gym

    from mjinspect.agents import ddpg
    from mjinspect.agents.ddpg import mlp
    from mjinspect.agents.ddpg.buffer import ReplayBuffer

    parts = {
        "forward": (mlp.MLP, "forward"),
        "backward": (mlp.MLP, "backward"),
        "adam + soft update": (mlp.Adam, "step"),
        "sampling": (ReplayBuffer, "sample"),
        "acting": (ddpg.DDPGAgent, "act"),
    }
    spent: dict[str, float] = dict.fromkeys([*parts, "env step", "total"], 0.0)
    calls: dict[str, int] = dict.fromkeys(spent, 0)

    def timed(name, fn):
        def call(*a, **k):
            t0 = time.perf_counter()
            out = fn(*a, **k)
            spent[name] += time.perf_counter() - t0
            calls[name] += 1
            return out

        return call

    for name, (cls, attr) in parts.items():
        setattr(cls, attr, timed(name, getattr(cls, attr)))
    cfg = _bench_config(spec, starts, n)
    env = gym.make(env_id)
    env.step = timed("env step", env.step)
    sign = {starts: -1.0, starts + n: 1.0}
    totals = dict.fromkeys(spent, 0.0)
    counts = dict.fromkeys(spent, 0)
    for budget in (starts, starts + n):
        for k in spent:
            spent[k], calls[k] = 0.0, 0
        t0 = time.perf_counter()
        ddpg.train(env, cfg, seed=0, steps=budget)
        spent["total"] = time.perf_counter() - t0
        for k in spent:
            totals[k] += sign[budget] * spent[k]
            counts[k] += int(sign[budget]) * calls[k]
    out = {k: 1e3 * v / n for k, v in totals.items()}
    out["other"] = out["total"] - sum(out[k] for k in (*parts, "env step"))
    out.update({f"calls {k}": counts[k] / n for k in parts})
    return out


def _mjinspect_cmd(args: argparse.Namespace) -> list[str]:
    import shlex
    from pathlib import Path

    if args.mjinspect:
        return shlex.split(args.mjinspect)
    beside = Path(sys.executable).with_name("mjinspect")
    return [str(beside)] if beside.exists() else [sys.executable, "-m", "mjinspect"]


def _cli_args(args: argparse.Namespace, spec: str, steps: int, results: str) -> list[str]:
    """``mjinspect bench`` as a user runs it: default options, the setting changed by --set."""
    from mjinspect.agents import ddpg

    hidden_s, batch_s = spec.split(":")
    hidden = tuple(int(h) for h in hidden_s.split("-"))
    default = ddpg.PRESETS["default"]
    sets = [f"learning_starts={args.learning_starts}"]
    if hidden != default.hidden:
        sets.append("hidden=" + "x".join(map(str, hidden)))
    if int(batch_s) != default.batch_size:
        sets.append(f"batch_size={batch_s}")
    cmd = [*_mjinspect_cmd(args), "bench", "--algo", "ddpg", "--env", args.env]
    for item in sets:
        cmd += ["--set", item]
    return cmd + ["--steps", str(steps), "--results", results]


def _median(values: list[float]) -> float:
    import statistics

    good = [v for v in values if v == v]
    return statistics.median(good) if good else math.nan


class _Runner:
    """Starts the timing processes of `_speed`, each pinned to a core or not."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args

    def timer(self, impl: str, spec: str, core: int | None = None) -> Any:
        a = self.args
        cmd = [
            sys.executable, __file__, "--threads", str(a.threads), "_time", impl, spec,
            "--env", a.env, "--steps", str(a.steps), "--learning-starts", str(a.learning_starts),
        ]  # fmt: skip
        return self._start(cmd, core)

    def cli(self, spec: str, steps: int, core: int | None = None) -> Any:
        """``mjinspect bench`` in a fresh results directory; its result is the process's wall
        time, as a user waits for it."""
        import tempfile

        cmd = _cli_args(self.args, spec, steps, tempfile.mkdtemp(prefix="bench-ddpg-"))
        wrapper = (
            "import json, subprocess, sys, time; t = time.perf_counter(); "
            "r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL); "
            "sys.exit(r.returncode) if r.returncode else print(json.dumps(time.perf_counter() - t))"
        )
        return self._start([sys.executable, "-c", wrapper, *cmd], core)

    @staticmethod
    def _start(cmd: list[str], core: int | None) -> Any:
        import subprocess

        pin = None if core is None else (lambda: os.sched_setaffinity(0, {core}))
        return subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=pin
        )

    @staticmethod
    def result(proc: Any, what: str) -> Any:
        import json

        out, err = proc.communicate()
        if proc.returncode != 0:
            print(f"{what} failed:\n{err[-2000:]}", file=sys.stderr)
            return None
        return json.loads(out.strip().splitlines()[-1])


def _measure_once(run: _Runner, spec: str, *, sb3: bool, cli: bool, at_once: bool) -> dict:
    """One try of every figure of one setting."""
    a = run.args
    out: dict[str, Any] = {}
    floor = run.result(run.timer("floor", spec), "floor")
    out["floor"] = floor
    # alone: one process at a time
    out["ours alone"] = run.result(run.timer("ours", spec), "ours")
    if sb3:
        out["sb3 alone"] = run.result(run.timer("sb3", spec), "sb3")

    cli_steps = a.cli_steps or a.steps

    def cli_rate(core: int | None, beside: str | None) -> float | None:
        short = run.result(run.cli(spec, a.learning_starts, core), "mjinspect bench")
        long_p = run.cli(spec, a.learning_starts + cli_steps, core)
        sb3_p = run.timer("sb3", spec, 1) if beside else None
        long = run.result(long_p, "mjinspect bench")
        if beside:
            out[beside] = run.result(sb3_p, "sb3")
        return None if None in (short, long) else cli_steps / (long - short)

    if cli:
        out["cli alone"] = cli_rate(None, None)
    # at once: ours and SB3 started together, one core each
    if sb3 and at_once:
        ours_p, sb3_p = run.timer("ours", spec, 0), run.timer("sb3", spec, 1)
        out["ours at once"] = run.result(ours_p, "ours")
        out["sb3 at once"] = run.result(sb3_p, "sb3")
        if cli:
            out["cli at once"] = cli_rate(0, "sb3 beside the cli")
    return out


def _report(spec: str, tries: list[dict], profile: dict | None, starts: int, n: int) -> None:
    cfg = _bench_config(spec, starts, n)

    def values(name: str) -> list[float]:
        return [math.nan if t.get(name) is None else t[name] for t in tries if name in t]

    def fig(vals: list[float], digits: int = 1, unit: str = "") -> str:
        each = ", ".join(f"{v:.{digits}f}" for v in vals)
        return f"{_median(vals):.{digits}f}{unit} [{each}]"

    floors = [t["floor"] for t in tries if t.get("floor")]
    floor_ms = _median([f["floor_ms"] for f in floors])
    print(f"\nhidden={list(cfg.hidden)} batch={cfg.batch_size}:")
    if floors:
        print(
            f"  sgemm floor: {fig([f['gflops'] for f in floors])} GFLOP/s over the step's "
            f"{floors[0]['matmuls']} matmuls ({floors[0]['mflop']:.0f} MFLOP): "
            f"{fig([f['floor_ms'] for f in floors], 2)} ms per training step, "
            f"{1e3 / floor_ms:.0f} steps/s at most"
        )
    names = {
        "ours alone": "ours in process, alone",
        "cli alone": "ours through mjinspect bench, alone",
        "sb3 alone": "sb3, alone",
        "ours at once": "ours in process, at once",
        "sb3 at once": "sb3, at once (beside ours in process)",
        "cli at once": "ours through mjinspect bench, at once",
        "sb3 beside the cli": "sb3, at once (beside mjinspect bench)",
    }
    for key, label in names.items():
        vals = values(key)
        if vals:
            ms = 1e3 / _median(vals)
            print(f"  {label:40s} {fig(vals)} steps/s: {ms:.2f} ms per step, "
                  f"floor / step {floor_ms / ms:.0%}")  # fmt: skip
    ratios = {
        "ours / sb3, in process, alone": ("ours alone", "sb3 alone"),
        "ours / sb3, in process, at once": ("ours at once", "sb3 at once"),
        "mjinspect bench / sb3, alone": ("cli alone", "sb3 alone"),
        "mjinspect bench / sb3, at once": ("cli at once", "sb3 beside the cli"),
    }
    for label, (ours, theirs) in ratios.items():
        pairs = [x / y for x, y in zip(values(ours), values(theirs), strict=True)]
        if pairs:
            print(f"  ratio {label:34s} {fig(pairs, 2, 'x')}")
    if profile:
        parts = ("forward", "backward", "adam + soft update", "sampling", "acting", "env step")
        text = ", ".join(
            f"{k} {profile[k]:.2f}"
            + (f" ({profile['calls ' + k]:.0f} calls)" if f"calls {k}" in profile else "")
            for k in parts
        )
        print(f"  per training step, ms (instrumented run): {text}, other "
              f"{profile['other']:.2f}; total {profile['total']:.2f}")  # fmt: skip


def _speed(args: argparse.Namespace) -> None:
    # Every timing runs in its own process: torch's OpenMP pool and numpy's OpenBLAS pool in one
    # process spin against each other on a 2-core machine and slow both down.
    run = _Runner(args)
    have_sb3 = False
    if not args.no_sb3:
        have_sb3 = run.result(run.timer("sb3-check", "1:1"), "sb3-check") is not None
        if not have_sb3:
            print("stable-baselines3 not importable with this python: ours only", file=sys.stderr)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(
        f"{args.env}, {args.steps} timed training steps after {args.learning_starts} random "
        f"steps, train_freq=1, gradient_steps=1, threads={args.threads}; {args.repeats} tries "
        f"per figure: the median, then each try in brackets; load average at the start {load}"
    )
    for spec in args.sizes.split(","):
        tries = [
            _measure_once(run, spec, sb3=have_sb3, cli=not args.no_cli, at_once=not args.no_at_once)
            for _ in range(args.repeats)
        ]
        profile = run.result(run.timer("profile", spec), "profile")
        _report(spec, tries, profile, args.learning_starts, args.steps)
        if not args.no_cli:
            cmd = _cli_args(args, spec, args.learning_starts, "TMPDIR")
            print(f"  (mjinspect bench timed as `{' '.join(cmd)}` and with --steps "
                  f"{args.learning_starts + (args.cli_steps or args.steps)})")  # fmt: skip
        sys.stdout.flush()
    print(f"\nload average at the end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


def _time(args: argparse.Namespace) -> None:
    import json

    if args.impl == "sb3-check":
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401

        out: Any = 0.0
    elif args.impl == "ours":
        out = _time_ours(args.env, args.spec, args.learning_starts, args.steps)
    elif args.impl == "floor":
        out = _time_floor(args.env, args.spec)
    elif args.impl == "profile":
        out = _profile_ours(args.env, args.spec, args.learning_starts, args.steps)
    else:
        out = _time_sb3(args.env, args.spec, args.learning_starts, args.steps, args.threads)
    print(json.dumps(out))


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

    from mjinspect.agents import ddpg
    from mjinspect.agents.ddpg import checkpoint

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


def _reproduce(args: argparse.Namespace) -> None:
    """Train the first ``--steps`` env steps of each record's run (its env, config and seed) with
    the installed agent, and compare the training episodes and evaluations with the record's.

    A shorter budget changes nothing before it ends: the replay buffer holds every step either way
    (its capacity is the budget, but nothing is overwritten before it), the generator draws the
    same numbers in the same order, and evaluations fall at the same steps. So the installed agent
    computes a record's start bit for bit if, and only if, it learns what the recorded agent did.
    """
    import time
    from pathlib import Path

    import numpy as np
    from threadpoolctl import threadpool_limits

    from mjinspect.agents import ddpg
    from mjinspect.bench.plan import make_env
    from mjinspect.bench.record import read_record

    for path in args.records:
        rec = read_record(Path(path))
        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in rec.config.items()}
        cfg = ddpg.DDPGConfig(**fields)
        with threadpool_limits(limits=1, user_api="blas"):  # as `mjinspect bench` trains
            t0 = time.perf_counter()
            res = ddpg.train(
                make_env(rec.env_id, rec.env_kwargs), cfg, seed=rec.seed, steps=args.steps
            )
            wall = time.perf_counter() - t0
        # the episodes the shorter run finished as the recorded run did (its last may be cut)
        ep = rec.episodes
        done = [
            i for i, e in enumerate(res.episodes)
            if e.terminated or e.length == ep.lengths[i]
        ]  # fmt: skip
        same_episodes = all(
            (res.episodes[i].ret, res.episodes[i].length) == (ep.returns[i], ep.lengths[i])
            for i in done
        )
        recorded = {e.env_steps: e.returns for e in rec.evaluations}
        evals = [p for p in res.evals if p.env_steps in recorded]
        same_evals = all(tuple(p.returns) == recorded[p.env_steps] for p in evals)
        curve = ", ".join(f"{p.env_steps // 1000}k: {np.mean(p.returns):.1f}" for p in evals)
        print(f"{path} (recorded by agent version {rec.agent}):", flush=True)
        print(
            f"  {rec.env_id} seed {rec.seed}, first {args.steps} steps retrained in {wall:.0f} s "
            f"by agent {ddpg.AGENT_VERSION}: {len(done)} episodes "
            f"{'identical' if same_episodes else 'DIFFERENT'}; evaluations at {len(evals)} "
            f"points {'identical' if same_evals else 'DIFFERENT'} (mean returns {curve})",
            flush=True,
        )


# The settings of the `her-sb3` preset (issue 32), used while this mjinspect has no such preset:
# stable-baselines3 2.x DDPG defaults (its `DDPG.__init__`, `TD3Policy` net_arch [400, 300] ReLU)
# with Gaussian action noise σ = 0.1, and evaluation of 10 deterministic episodes.
_HER_SB3_FALLBACK = {
    "hidden": (400, 300),
    "activation": "relu",
    "actor_lr": 1e-3,
    "critic_lr": 1e-3,
    "gamma": 0.99,
    "tau": 0.005,
    "batch_size": 256,
    "buffer_size": 1_000_000,
    "learning_starts": 100,
    "train_freq": 1,
    "gradient_steps": 1,
    "noise": "gaussian",
    "noise_mu": 0.0,
    "noise_sigma": 0.1,
    "eval_interval": 2000,
    "eval_episodes": 10,
}
# HerReplayBuffer's settings of the `her-sb3` preset: its defaults (stable_baselines3/her/
# her_replay_buffer.py: n_sampled_goal=4, goal_selection_strategy="future").
_HER_KWARGS = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
# The DDPGConfig fields SB3's DDPG expresses (the rest must keep their defaults, or it differs).
_SB3_FIELDS = frozenset(_HER_SB3_FALLBACK) | {"tanh_output", "note"}


def _sb3_preset(args: argparse.Namespace):  # -> (name, ddpg.DDPGConfig, overrides)
    """The preset ``sb3-run`` trains with (``her-sb3`` by default with ``--her``), refusing what
    SB3's DDPG cannot express, and saying which of its fields SB3 does not read."""
    import dataclasses

    from mjinspect.agents import ddpg

    name = args.preset or ("her-sb3" if args.her else "default")
    if name in ddpg.PRESETS:
        cfg = ddpg.PRESETS[name]
    elif name == "her-sb3":
        print("preset her-sb3 is not in this mjinspect: using issue 32's values", flush=True)
        cfg = ddpg.DDPGConfig(**_HER_SB3_FALLBACK, note="her-sb3 (issue 32), sb3-run fallback")
    else:
        raise SystemExit(f"unknown preset {name!r}; known: {', '.join(ddpg.PRESETS)}")
    overrides = preset_overrides(args.set, cfg)
    cfg = dataclasses.replace(cfg, **overrides)
    if cfg.noise != "gaussian" or cfg.dropout or not cfg.tanh_output or cfg.critic_hidden:
        raise SystemExit(f"preset {name}: SB3's DDPG cannot express it (noise, dropout, ...)")
    if cfg.actor_lr != cfg.critic_lr:
        raise SystemExit(f"preset {name}: SB3's DDPG has one learning rate for both networks")
    default = ddpg.DDPGConfig()
    unread = [
        f"{f.name}={getattr(cfg, f.name)!r}"
        for f in dataclasses.fields(cfg)
        if f.name not in _SB3_FIELDS and getattr(cfg, f.name) != getattr(default, f.name, None)
    ]
    if unread:  # e.g. the HER fields of ours, which SB3 sets through HerReplayBuffer instead
        print(f"preset {name}: fields SB3's DDPG does not read: {', '.join(unread)}", flush=True)
    return name, cfg, overrides


def preset_overrides(items: list[str], cfg: Any) -> dict[str, int | float]:
    """``FIELD=VALUE`` items as preset fields, each a number SB3's DDPG reads, typed as the
    field is."""
    out: dict[str, int | float] = {}
    for item in items:
        key, _, value = item.partition("=")
        current = getattr(cfg, key, None)
        if (
            key not in _SB3_FIELDS
            or isinstance(current, bool)
            or not isinstance(current, int | float)
        ):
            raise SystemExit(f"--set {item}: not a number of the preset that SB3's DDPG reads")
        kind = "an int" if isinstance(current, int) else "a number"
        try:
            out[key] = type(current)(value)
        except ValueError:
            raise SystemExit(f"--set {item}: {value!r} is not {kind}") from None
    return out


def episode_success(info: dict, key: str | None) -> float | None:
    """1.0 or 0.0: the success flag ``info[key]`` of an episode's last step (the first of
    ``is_success`` (Gymnasium-Robotics Fetch, Hand) and ``success`` (Maze, Adroit) in ``info``
    when ``key`` is None); None when the info has no such key."""
    key = key or next((k for k in ("is_success", "success") if k in info), None)
    return None if key is None or key not in info else float(bool(info[key]))


def sb3_evaluate(model: Any, eval_env: Any, episodes: int, seed: int | None, key: str | None):
    """``episodes`` deterministic episodes of ``model`` on ``eval_env``: their returns, lengths
    and successes (None unless every episode's last info had the success flag)."""
    returns, lengths, successes = [], [], []
    for k in range(episodes):
        obs, _ = eval_env.reset(seed=seed if k == 0 else None)
        ret, n, done, info = 0.0, 0, False, {}
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, term, trunc, info = eval_env.step(action)
            ret, n, done = ret + float(reward), n + 1, term or trunc
        returns.append(ret)
        lengths.append(n)
        successes.append(episode_success(info, key))
    return returns, lengths, None if None in successes else successes


def _sb3_model(args: argparse.Namespace, cfg: Any, env: Any) -> tuple[Any, dict[str, Any]]:
    """SB3's DDPG with ``cfg``'s settings (``MultiInputPolicy`` and ``HerReplayBuffer`` with
    ``--her``), and those settings as the record keeps them."""
    import numpy as np
    from stable_baselines3 import DDPG, HerReplayBuffer
    from stable_baselines3.common.noise import NormalActionNoise

    act_dim = env.action_space.shape[0]
    her = {"replay_buffer_class": HerReplayBuffer, "replay_buffer_kwargs": _HER_KWARGS}
    model = DDPG(
        "MultiInputPolicy" if args.her else "MlpPolicy",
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
        **(her if args.her else {}),
    )
    settings = {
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
    }
    if args.her:
        settings |= {"policy": "MultiInputPolicy", "replay_buffer_class": "HerReplayBuffer"}
        settings |= {"replay_buffer_kwargs": dict(_HER_KWARGS)}
    return model, settings


def _versions(her: bool) -> dict[str, str]:
    import importlib.metadata as md
    import platform

    pkgs = ("stable-baselines3", "torch", "gymnasium", "mujoco")
    return {
        "python": platform.python_version(),
        **{pkg: md.version(pkg) for pkg in (*pkgs, *(("gymnasium-robotics",) if her else ()))},
    }


def _sb3_run(args: argparse.Namespace) -> None:
    import json
    import time
    from datetime import UTC, datetime

    import gymnasium as gym
    import numpy as np
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    from mjinspect.atomic import atomic_write_text
    from mjinspect.introspect.versions import machine

    torch.set_num_threads(args.threads)
    preset, cfg, overrides = _sb3_preset(args)
    if args.env not in gym.registry:  # Fetch, Hand, Maze: registered by their package
        import gymnasium_robotics

        gym.register_envs(gymnasium_robotics)
    env, eval_env = gym.make(args.env), gym.make(args.env)
    horizon = env.spec.max_episode_steps if env.spec is not None else None
    if args.her and horizon and cfg.learning_starts < horizon:
        raise SystemExit(
            f"learning_starts {cfg.learning_starts} < {args.env}'s episode length {horizon}: "
            "SB3's HerReplayBuffer cannot sample before the first episode ends; "
            f"--set learning_starts={horizon} (and the same for ours)"
        )
    evaluations: list[dict] = []
    started = time.perf_counter()

    class Evaluate(BaseCallback):
        """Every eval_interval env steps and at the end, eval_episodes deterministic episodes on
        eval_env (its first reset seeded with seed + 10000, as ours)."""

        def _on_step(self) -> bool:
            steps = self.num_timesteps
            if (cfg.eval_interval and steps % cfg.eval_interval == 0) or steps == args.steps:
                reached = time.perf_counter() - started
                seed = args.seed + 10_000 if not evaluations else None
                returns, lengths, successes = sb3_evaluate(
                    self.model, eval_env, cfg.eval_episodes, seed, args.success_key
                )
                point = {"env_steps": steps, "returns": returns, "lengths": lengths}
                point |= {"wall_time_s": reached}
                if successes is not None:
                    point["successes"] = successes
                evaluations.append(point)
                rate = "" if successes is None else f", success {np.mean(successes):.2f}"
                print(
                    f"{steps} steps, {reached:.0f} s: eval {np.mean(returns):.2f}{rate}", flush=True
                )
            return True

    model, settings = _sb3_model(args, cfg, env)
    model.learn(total_timesteps=args.steps, callback=Evaluate())
    wall = time.perf_counter() - started
    note = args.beside_note
    record = {
        "schema": "mjinspect-external-run/1",
        "library": "stable-baselines3",
        "algo": "ddpg",
        "env_id": args.env,
        "preset": preset,
        "overrides": overrides,
        "seed": args.seed,
        "env_steps": args.steps,
        "settings": settings,
        "command": "python " + " ".join(sys.argv),
        "beside": None if args.beside is None else {"key": args.beside, "note": note},
        "machine": machine(),
        "versions": _versions(args.her),
        "evaluations": evaluations,
        "timing": {
            "wall_time_s": wall,
            "env_steps_per_s": args.steps / wall,
            "finished_at": datetime.now(UTC).isoformat(timespec="seconds"),
        },
    }
    atomic_write_text(args.out, json.dumps(record, indent=1) + "\n")
    last = evaluations[-1]
    rate = f", success {np.mean(last['successes']):.2f}" if "successes" in last else ""
    print(f"wrote {args.out}: {wall:.0f} s, final eval {np.mean(last['returns']):.2f}{rate}")


def main() -> None:
    args = _parse()
    _set_threads(args.threads)
    {
        "speed": _speed,
        "_time": _time,
        "learn": _learn,
        "sb3-run": _sb3_run,
        "reproduce": _reproduce,
        "checkpoint": _checkpoint,
    }[args.cmd](args)


if __name__ == "__main__":
    main()
