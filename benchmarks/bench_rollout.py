"""Time `rollout_stats` and `reward_report` with their defaults on every buildable v4/v5 MuJoCo id.

Run: ``python benchmarks/bench_rollout.py`` (optionally ``--ids Hopper-v5 Humanoid-v5``).
Prints one row per env id: wall time of ``rollout_stats`` (default 10 000 steps) and the env
steps per second it measured, wall time of ``reward_report`` (default 1 000 steps plus the weight
replays), and of ``reward_report_and_stats`` (both from one 1 000-step rollout, what ``describe``
needs), then totals.
"""

from __future__ import annotations

import argparse
import time
import warnings

import gymnasium as gym

from mjinspect.introspect.reward import reward_report, reward_report_and_stats
from mjinspect.introspect.rollout import rollout_stats
from mjinspect.introspect.targets import stock_env_ids


def _timed(func, *args, **kwargs) -> tuple[object, float]:
    start = time.perf_counter()
    result = func(*args, **kwargs)
    return result, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", nargs="*", help="env ids (default: every v4/v5 MuJoCo id)")
    args = parser.parse_args()
    warnings.filterwarnings("ignore")

    header = (
        f"{'env id':<27} {'rollout_stats s':>15} {'steps/s':>8} {'reward_report s':>15} "
        f"{'combined s':>10}  sum check"
    )
    print(header)
    print("-" * len(header))
    totals = [0.0, 0.0, 0.0]
    for env_id in args.ids or stock_env_ids():
        try:
            env = gym.make(env_id)
        except Exception as exc:  # Pusher-v4 needs mujoco < 3, v2/v3 need mujoco-py
            print(f"{env_id:<27} skipped: {str(exc).splitlines()[0][:70]}")
            continue
        stats, t_stats = _timed(rollout_stats, env)
        report, t_reward = _timed(reward_report, env)
        _, t_both = _timed(reward_report_and_stats, env)
        env.close()
        totals = [totals[0] + t_stats, totals[1] + t_reward, totals[2] + t_both]
        check = report.sum_check
        verdict = "ok" if check.ok else "does not sum"
        if check.constant:
            verdict += f" (+{check.constant:g})"
        print(
            f"{env_id:<27} {t_stats:>15.3f} {stats.steps_per_second:>8.0f} {t_reward:>15.3f} "
            f"{t_both:>10.3f}  {verdict}"
        )
    print("-" * len(header))
    print(f"{'total':<27} {totals[0]:>15.3f} {'':>8} {totals[1]:>15.3f} {totals[2]:>10.3f}")


if __name__ == "__main__":
    main()
