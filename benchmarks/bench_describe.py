"""Time `describe` (model section, and everything) and `list`, after imports.

Run: python benchmarks/bench_describe.py [--full]

Targets (issue 2/3): the model section of one env ≤ 0.3 s after imports; `list` of Gymnasium's
own registry, every id built, ≤ 5 s (other packages' ids: bench_list.py);
`describe --format json` of all 21 buildable v4/v5 ids, everything included, ≤ 10 s in total.
"""

from __future__ import annotations

import argparse
import time
import warnings

warnings.filterwarnings("ignore")

from mjinspect.api import describe as api_describe  # noqa: E402
from mjinspect.catalog import env_catalog  # noqa: E402
from mjinspect.introspect.describe import SECTIONS  # noqa: E402
from mjinspect.introspect.targets import buildable_env_ids  # noqa: E402
from mjinspect.render.jsonout import describe_json  # noqa: E402


def describe(target, kwargs=None, **options):
    """`mjinspect.describe` afresh: a timing never reads the report cache."""
    return api_describe(target, kwargs=kwargs, cache=False, **options)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--full", action="store_true", help="also time every section")
    args = parser.parse_args()

    t0 = time.perf_counter()
    # first: it pays for importing and compiling every env; Gymnasium's own ids, built (no cache)
    env_catalog(auto_import=False, use_cache=False)
    t_list = time.perf_counter() - t0
    ids = buildable_env_ids()
    print(f"list: {t_list:.3f} s for Gymnasium's registry, uncached (target ≤ 5 s)")

    print(f"{'env id':28s} {'model (s)':>10s}" + (f" {'all, json (s)':>14s}" if args.full else ""))
    worst = total = 0.0
    for env_id in ids:
        t0 = time.perf_counter()
        describe_json(describe(env_id, sections=("model",)))
        t_model = time.perf_counter() - t0
        worst = max(worst, t_model)
        line = f"{env_id:28s} {t_model:10.4f}"
        if args.full:
            t0 = time.perf_counter()
            describe_json(describe(env_id, sections=SECTIONS))
            t_all = time.perf_counter() - t0
            total += t_all
            line += f" {t_all:14.3f}"
        print(line)
    print(f"model section: worst {worst:.4f} s per env (target ≤ 0.3 s)")
    if args.full:
        print(f"everything, json, all {len(ids)} ids: {total:.2f} s in total (target ≤ 10 s)")


if __name__ == "__main__":
    main()
