"""Time `mjinspect.introspect.action.action_report` (probing the action layout) per env.

Each env is made and reset first (not timed); then ``action_report`` runs once to warm up and
``--repeats`` more times (each with its two seeded resets), and the table shows the median, the
slowest run, the ``env.step`` calls it made and how the indices map. The target is well under
1 s for one Fetch or Meta-World env (the whole describe has 3 s).

    python benchmarks/bench_action.py [--repeats 5] [--import MODULE]… [ID]…

With no ids: the buildable Gymnasium v4/v5 ids. ``mw:NAME`` is Meta-World's
``gym.make("Meta-World/MT1", env_name=NAME)``; other packages register their ids when imported
(``--import gymnasium_robotics``, ``--import shimmy``).
"""

from __future__ import annotations

import argparse
import collections
import importlib
import logging
import statistics
import time
import warnings

import gymnasium as gym

from mjinspect.introspect.action import action_report
from mjinspect.introspect.model import model_report
from mjinspect.introspect.physics import find_physics
from mjinspect.introspect.targets import stock_env_ids


def _make(env_id: str) -> gym.Env:
    if env_id.startswith("mw:"):
        importlib.import_module("metaworld")
        return gym.make("Meta-World/MT1", env_name=env_id[3:])
    return gym.make(env_id)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ids", nargs="*", help="env ids (default: the Gymnasium v4/v5 ids)")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per env")
    parser.add_argument("--import", dest="modules", action="append", default=[])
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore")
    logging.disable(logging.WARNING)  # dm_control's compiler warnings
    for name in args.modules:
        module = importlib.import_module(name)
        if hasattr(gym, "register_envs"):
            gym.register_envs(module)

    print(f"{'env':28s} {'median ms':>10s} {'max ms':>8s} {'probes':>7s}  mapping")
    for env_id in args.ids or stock_env_ids():
        try:
            env = _make(env_id)
        except Exception as exc:  # noqa: BLE001 - Pusher-v4 on mujoco >= 3, Fetch on mujoco 4 …
            print(f"{env_id:28s} skipped: {str(exc).splitlines()[0][:60] if str(exc) else exc!r}")
            continue
        env.reset(seed=0)
        physics = find_physics(env)
        model = model_report(physics.model)
        report = action_report(env, model, seed=0, physics=physics)
        times = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            action_report(env, model, seed=0, physics=physics)
            times.append(time.perf_counter() - start)
        env.close()
        mapping = collections.Counter(r.mapping for r in report.rows)
        shown = ", ".join(f"{k} {v}" for k, v in mapping.items())
        print(
            f"{env_id:28s} {statistics.median(times) * 1e3:10.1f} {max(times) * 1e3:8.1f} "
            f"{report.probes:7d}  {shown}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
