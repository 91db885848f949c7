"""Time `mjinspect list` with every installed package imported: cold (an empty cache: every id
is built) and warm (rows read back), and count its rows per family.

Run: python benchmarks/bench_list.py [--warm N] [--cache-dir DIR]

Target (issue 17): `list` with gymnasium_robotics, shimmy and metaworld imported ≤ 10 s. Each
run is a child process (`python -m mjinspect list --format json`), as a user runs it, with
``MJINSPECT_CACHE_DIR`` pointing at a fresh directory, so the first run is cold.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import time


def run_list(cache: str) -> tuple[float, list[dict]]:
    gl = os.environ.get("MUJOCO_GL", "egl")
    env = {**os.environ, "MJINSPECT_CACHE_DIR": cache, "MUJOCO_GL": gl}
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "mjinspect", "list", "--format", "json"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return time.perf_counter() - t0, json.loads(done.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--warm", type=int, default=3, help="warm runs after the cold one")
    parser.add_argument("--cache-dir", help="cache directory (default: a new temporary one)")
    args = parser.parse_args()
    cache = args.cache_dir or tempfile.mkdtemp(prefix="mjinspect-bench-list-")

    cold, rows = run_list(cache)
    print(f"cold: {cold:.1f} s (every id built; cache {cache})")
    warm = [run_list(cache)[0] for _ in range(args.warm)]
    if warm:
        print(f"warm: {', '.join(f'{t:.2f}' for t in warm)} s (target ≤ 10 s)")

    counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    for r in rows:
        counts[r["family"] or "(no family)"]["built" if r["buildable"] else "not built"] += 1
    print(f"{'family':36s} {'rows':>5s} {'built':>6s} {'not built':>10s}")
    for family, c in counts.items():
        total = c["built"] + c["not built"]
        print(f"{family:36s} {total:5d} {c['built']:6d} {c['not built']:10d}")
    print(f"{'all':36s} {len(rows):5d}")


if __name__ == "__main__":
    main()
