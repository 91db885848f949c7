"""Time `mjinspect site build` for every v5 task: from a clean project, then with nothing changed.

Run: python benchmarks/bench_site.py [--out DIR] [--results DIR] [--jobs N] [--mkdocs]

Targets (issue 5): a full build — reports, v4-vs-v5 family pages, pictures, animations and GLB
files, no training — ≤ 60 s on these 2 cores; a rebuild with nothing changed ≤ 10 s. Each build
runs as its own `mjinspect site build` process, so imports are included, as a user sees it.
`--mkdocs` also times `mkdocs build --strict` and `zensical build` of the result.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BUDGET_CLEAN = 60.0
BUDGET_REBUILD = 10.0


def _timed(command: list[str], **kwargs) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, **kwargs)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=None, help="project dir (default: a tempdir)")
    parser.add_argument("--results", type=Path, default=Path("results"), help="run records")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes")
    parser.add_argument("--mkdocs", action="store_true", help="also time mkdocs and zensical")
    args = parser.parse_args()

    out = args.out or Path(tempfile.mkdtemp(prefix="mjinspect-site-")) / "site"
    if out.exists():
        shutil.rmtree(out)  # a clean cache: nothing to reuse
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    # the sub-app itself, so the script does not depend on how `mjinspect` mounts it
    build = [sys.executable, "-m", "mjinspect.cli.site", "build", "--out", str(out)]
    build += ["--results", str(args.results)]
    if args.jobs is not None:
        build += ["--jobs", str(args.jobs)]

    clean = _timed(build, env=env)
    print(f"site build, clean:     {clean:6.1f} s (target ≤ {BUDGET_CLEAN:.0f} s)")
    rebuild = _timed(build, env=env)
    print(f"site build, unchanged: {rebuild:6.1f} s (target ≤ {BUDGET_REBUILD:.0f} s)")
    check = _timed([*build, "--check"], env=env)
    print(f"site build --check:    {check:6.1f} s (reports cached)")
    pages = len(list((out / "docs" / "tasks").glob("*.md")))
    size = sum(p.stat().st_size for p in (out / "docs").rglob("*") if p.is_file())
    print(f"{pages} task pages, {size / 2**20:.1f} MiB under {out / 'docs'}")
    if args.mkdocs:
        quiet = dict(env, NO_MKDOCS_2_WARNING="1")
        mkdocs = [sys.executable, "-m", "mkdocs", "build", "--strict", "-q"]
        t = _timed([*mkdocs, "-f", str(out / "mkdocs.yml")], env=quiet)
        print(f"mkdocs build --strict: {t:6.1f} s")
        zensical = shutil.which("zensical")
        if zensical is not None:
            t = _timed([zensical, "build", "--strict", "--clean"], cwd=out, env=env)
            print(f"zensical build --strict: {t:4.1f} s")
    if clean > BUDGET_CLEAN or rebuild > BUDGET_REBUILD:
        sys.exit(1)


if __name__ == "__main__":
    main()
