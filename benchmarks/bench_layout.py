"""Time `mjinspect.introspect.observation.derive_layout` on every buildable Gymnasium MuJoCo v4/v5
id.

Each env is made and reset first (not timed); then ``derive_layout`` runs once to warm up and
``--repeats`` more times, and the table shows the median and the slowest of those runs. The
target is ≤ 0.2 s per env, Humanoid's 376 indices included.

    python benchmarks/bench_layout.py [--repeats 5] [--check]

``--check`` exits with status 1 when any env's median is over the target.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings

import gymnasium as gym

from mjinspect.introspect.observation import derive_layout
from mjinspect.introspect.targets import stock_env_ids

TARGET_SECONDS = 0.2


def time_layout(env: gym.Env, *, repeats: int) -> tuple[int, list[float]]:
    """Observation size and the wall time (s) of each of ``repeats`` derivations after a warm-up."""
    size = len(derive_layout(env))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        derive_layout(env)
        times.append(time.perf_counter() - start)
    return size, times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per env")
    parser.add_argument("--check", action="store_true", help="fail when a median exceeds 0.2 s")
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore")

    print(f"{'env':28s} {'obs':>5s} {'median ms':>10s} {'max ms':>8s}")
    medians: dict[str, float] = {}
    for env_id in stock_env_ids():
        try:
            env = gym.make(env_id)
        except ImportError as exc:  # Pusher-v4 on mujoco >= 3
            print(f"{env_id:28s} skipped: {str(exc).splitlines()[0][:60]}")
            continue
        env.reset(seed=0)
        size, times = time_layout(env, repeats=args.repeats)
        env.close()
        medians[env_id] = statistics.median(times)
        print(f"{env_id:28s} {size:5d} {medians[env_id] * 1e3:10.1f} {max(times) * 1e3:8.1f}")
    worst = max(medians, key=medians.__getitem__)
    print(
        f"max median: {medians[worst] * 1e3:.1f} ms ({worst}); target {TARGET_SECONDS * 1e3:.0f} ms"
    )
    return 1 if args.check and medians[worst] > TARGET_SECONDS else 0


if __name__ == "__main__":
    sys.exit(main())
