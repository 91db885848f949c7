"""Time `describe` (every section, 1000 rollout steps) of one env of each ecosystem family.

Run in the venv whose MuJoCo the family builds on, e.g.

    python benchmarks/bench_families.py --import gymnasium_robotics FetchPush-v4
    python benchmarks/bench_families.py --import metaworld Meta-World/MT1:reach-v3

Prints, per id, the wall time of each section and of the whole report after imports and the
first build (issue 17's target: ≤ 3 s for one Fetch or Meta-World env, everything included).
"""

from __future__ import annotations

import argparse
import importlib
import time
import warnings

warnings.filterwarnings("ignore")

from mjinspect.api import describe as api_describe  # noqa: E402
from mjinspect.introspect.describe import SECTIONS  # noqa: E402
from mjinspect.render.jsonout import describe_json  # noqa: E402


def describe(target, kwargs=None, **options):
    """`mjinspect.describe` afresh: a timing never reads the report cache."""
    return api_describe(target, kwargs=kwargs, cache=False, **options)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ids", nargs="+", help="env ids; Meta-World/MT1:TASK for an MT1 task")
    p.add_argument("--import", dest="imports", action="append", default=[])
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=2)
    a = p.parse_args()
    for name in a.imports:
        importlib.import_module(name)
    for target in a.ids:
        env_id, _, task = target.partition(":")
        kwargs = {"env_name": task} if task else {}
        describe(env_id, kwargs, steps=10, sections=("model",))  # builds once: imports, caches
        best: dict[str, float] = {}
        for _ in range(a.repeats):
            for section in ("model", "observation", "action", "reward"):
                t0 = time.perf_counter()
                describe(env_id, kwargs, steps=a.steps, sections=(section,))
                best[section] = min(best.get(section, 1e9), time.perf_counter() - t0)
            t0 = time.perf_counter()
            describe_json(describe(env_id, kwargs, steps=a.steps, sections=SECTIONS))
            best["all"] = min(best.get("all", 1e9), time.perf_counter() - t0)
        cells = "  ".join(f"{k} {v:5.2f} s" for k, v in best.items())
        print(f"{target:32s} {cells}   (best of {a.repeats}, {a.steps} steps)")


if __name__ == "__main__":
    main()
