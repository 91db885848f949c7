"""The cost of mjinspect in training code: wrapper overhead per step, and ``layout(env)``.

Run: python benchmarks/bench_api.py [--rounds 15] [--steps 2000]

- **Wrapper overhead** (targets: ≤ 3 % of ``env.step`` on HalfCheetah-v5, ≤ 5 % on Humanoid-v5):
  the same pre-drawn actions are stepped through one ``gymnasium.make(id)`` env and through each
  wrapper around that same env (one ``MjData``: no difference of memory placement), in rounds
  that alternate which goes first; each round times ``--steps`` steps of every variant back to
  back, so a ratio compares steps measured seconds apart. The overhead is the median over rounds
  of (wrapped − plain) / plain. Beside it, each wrapper's own work per step, timed around a stub
  env that returns a recorded step at once (no physics noise), as a share of the plain step.
- **layout(env)** (targets: ≤ 0.2 s on a live env, ≤ 20 ms when that model and kwargs were laid
  out before): a live ``gymnasium.make`` env, laid out with no cache (median of 5), then with a
  warm cache directory (median of 20); the first call of a process, which also imports
  mjinspect's modules, is timed in a fresh interpreter. The idle-column rollout, which runs only
  when ``layout.idle`` or ``select(idle=…)`` is used, is timed apart (``layout.dead`` is proved
  without one).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np

warnings.filterwarnings("ignore")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mjinspect  # noqa: E402
from mjinspect.wrappers import NamedObservation, SelectObservation  # noqa: E402

WRAPPERS = {
    "SelectObservation(drop=first field)": lambda env, lay: SelectObservation(
        env, drop=lay.slices()[0].name, layout=lay
    ),
    "SelectObservation(keep=every 2nd column)": lambda env, lay: SelectObservation(
        env, keep=list(range(0, lay.size, 2)), layout=lay
    ),
    "NamedObservation(as_dict=True)": lambda env, lay: NamedObservation(env, layout=lay),
    "NamedObservation(as_dict=False)": lambda env, lay: NamedObservation(
        env, as_dict=False, layout=lay
    ),
}


def make(env_id: str) -> gym.Env:
    return gym.make(env_id)


def time_steps(env: gym.Env, actions: np.ndarray, seed: int) -> float:
    """Seconds per step over ``actions`` (resets on episode end are outside the timing)."""
    env.reset(seed=seed)
    total = 0.0
    i = 0
    n = len(actions)
    step = env.step
    while i < n:
        t0 = time.perf_counter()
        while i < n:
            _, _, term, trunc, _ = step(actions[i])
            i += 1
            if term or trunc:
                break
        total += time.perf_counter() - t0
        if i < n:
            env.reset()
    return total / n


class Stub(gym.Env):
    """An env whose step returns one recorded step at once: timing a wrapper around it measures
    the wrapper's own work, free of the physics' run-to-run noise."""

    def __init__(self, env: gym.Env) -> None:
        self.observation_space = env.observation_space
        self.action_space = env.action_space
        obs, _ = env.reset(seed=0)
        self._reset = (obs, {})
        self._step = env.step(env.action_space.sample())

    def reset(self, *, seed=None, options=None):
        return self._reset

    def step(self, action):
        obs, reward, terminated, truncated, info = self._step
        return obs, reward, terminated, truncated, dict(info)


def own_cost(env_id: str, lay, repeats: int = 9, number: int = 20_000) -> dict[str, float]:
    """Seconds per step each wrapper adds around `Stub` (median of ``repeats``), less the
    stub's own step."""
    import timeit

    stub = Stub(make(env_id))
    action = stub.action_space.sample()
    variants = {"stub": stub} | {name: build(stub, lay) for name, build in WRAPPERS.items()}
    times: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(repeats):
        for name, env in variants.items():
            step = env.step
            times[name].append(
                timeit.timeit(lambda step=step: step(action), number=number) / number
            )
    base = statistics.median(times["stub"])
    return {name: statistics.median(v) - base for name, v in times.items() if name != "stub"}


def overhead(env_id: str, rounds: int, steps: int) -> None:
    lay = mjinspect.layout(env_id)
    plain = make(env_id)
    # every wrapper wraps this one env: the same MjData, so only the wrapper's work differs
    variants = {"gymnasium.make": plain}
    variants |= {name: build(plain, lay) for name, build in WRAPPERS.items()}
    rng = np.random.default_rng(0)
    space = plain.action_space
    actions = rng.uniform(space.low, space.high, size=(steps, *space.shape)).astype(space.dtype)
    for env in variants.values():  # warm up
        time_steps(env, actions[:200], seed=0)
    per: dict[str, list[float]] = {name: [] for name in variants}
    ratios: dict[str, list[float]] = {name: [] for name in variants if name != "gymnasium.make"}
    names = list(variants)
    for r in range(rounds):
        order = names if r % 2 == 0 else names[::-1]
        t = {name: time_steps(variants[name], actions, seed=r) for name in order}
        for name in names:
            per[name].append(t[name])
        for name in ratios:
            ratios[name].append(t[name] / t["gymnasium.make"] - 1.0)
    base = statistics.median(per["gymnasium.make"])
    own = own_cost(env_id, lay)
    print(f"\n{env_id}: {rounds} rounds × {steps} steps; gymnasium.make step {base * 1e6:.1f} µs")
    print(f"  {'wrapper':42s} {'in the rollout':>22s}   {'its own work (stub env)':>28s}")
    for name, values in ratios.items():
        med = statistics.median(values)
        print(
            f"  {name:42s} {med * 100:+7.2f} % (median)   {own[name] * 1e6:6.2f} µs/step = "
            f"{own[name] / base * 100:5.2f} % of a step"
        )


_FIRST_CALL = """
import time, warnings, gymnasium as gym
warnings.filterwarnings("ignore")
env = gym.make({env_id!r})
t = time.perf_counter()
import mjinspect
mjinspect.layout(env, cache=False)
print(time.perf_counter() - t)
"""


def layout_times(env_id: str) -> None:
    env = make(env_id)
    env.reset(seed=0)
    live = []
    for _ in range(5):
        t = time.perf_counter()
        mjinspect.layout(env, cache=False)
        live.append(time.perf_counter() - t)
    with tempfile.TemporaryDirectory() as cache:
        mjinspect.layout(env, cache=cache).idle  # noqa: B018 - fills the entry, idle mask too
        warm = []
        for _ in range(20):
            t = time.perf_counter()
            lay = mjinspect.layout(env, cache=cache)
            lay.names  # noqa: B018
            warm.append(time.perf_counter() - t)
        t = time.perf_counter()
        mjinspect.layout(env, cache=False).idle  # noqa: B018
        idle = time.perf_counter() - t - statistics.median(live)
    first = float(
        subprocess.run(
            [sys.executable, "-c", _FIRST_CALL.format(env_id=env_id)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.split()[-1]
    )
    print(
        f"  {env_id:16s} live {statistics.median(live) * 1e3:7.1f} ms   cached "
        f"{statistics.median(warm) * 1e3:6.1f} ms   first call of a process {first * 1e3:7.1f} ms"
        f"   idle-column rollout (1000 steps, on first use) {idle * 1e3:7.1f} ms"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    print(f"mjinspect {mjinspect.__version__}, gymnasium {gym.__version__}")
    for env_id in ("HalfCheetah-v5", "Humanoid-v5"):
        overhead(env_id, args.rounds, args.steps)
    print("\nlayout(env):")
    for env_id in ("HalfCheetah-v5", "Ant-v5", "Humanoid-v5"):
        layout_times(env_id)


if __name__ == "__main__":
    main()
