"""Time and weigh the atlas: a clean build of every family, a rebuild with nothing changed, the
check, `mkdocs build` and `zensical build` of the result, and the size of each task page with its
assets.

Run: python benchmarks/bench_site.py [--out DIR] [--venv33 PYTHON] [--jobs N] [--no-pictures]
     [--keep]

Targets (issue 18): a clean build of every family (no training) ≤ 10 min on these 2 cores; a
rebuild with nothing changed ≤ 20 s; `mkdocs build` of the result ≤ 60 s; each task page with its
assets ≤ 2 MB; the whole built site ≤ 250 MB.

A clean build is what `scripts/build-site` runs, from an empty project: this Python describes the
families that build on its MuJoCo (`site build --reports-only`), the mujoco 3.3 venv
(``--venv33``, default ``.venv-mujoco33/bin/python``; skipped with a note when missing) those that
need it, then this Python renders the pages. Each step is its own process, as a user runs it, so
imports are included. The run records are the repository's ``results/``.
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

ROOT = Path(__file__).resolve().parents[1]
BUDGET_CLEAN = 600.0
BUDGET_REBUILD = 20.0
BUDGET_MKDOCS = 60.0
BUDGET_PAGE = 2 * 2**20
BUDGET_SITE = 250 * 2**20


def _timed(command: list[str], **kwargs) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, **kwargs)
    return time.perf_counter() - start


def _size(paths) -> int:
    return sum(p.stat().st_size for p in paths if p.is_file())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=None, help="project dir (default: a tempdir)")
    parser.add_argument("--venv33", default=None, help="python of the mujoco 3.3 venv")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes per step")
    parser.add_argument("--no-pictures", action="store_true", help="build without pictures")
    parser.add_argument("--keep", action="store_true", help="keep an existing --out (no clean)")
    args = parser.parse_args()

    out = args.out or Path(tempfile.mkdtemp(prefix="mjinspect-site-")) / "site"
    if out.exists() and not args.keep:
        shutil.rmtree(out)  # a clean project: no report, picture or page to reuse
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    venv33 = args.venv33 or str(ROOT / ".venv-mujoco33" / "bin" / "python")
    flags = ["--out", str(out), "--results", str(ROOT / "results")]
    flags += ["--sweeps", str(ROOT / "benchmarks" / "reference.toml")]
    if args.jobs is not None:
        flags += ["--jobs", str(args.jobs)]
    if args.no_pictures:
        flags += ["--no-pictures"]
    steps = [
        (
            "this venv, --reports-only",
            [sys.executable, "-m", "mjinspect", "site", "build", "--reports-only", *flags],
        )
    ]
    if Path(venv33).exists():
        steps.append(
            (
                "mujoco 3.3 venv, --reports-only",
                [venv33, "-m", "mjinspect", "site", "build", "--reports-only", *flags],
            )
        )
    else:
        print(f"note: no {venv33}: Fetch, Shadow Hand, Kitchen and Meta-World are left out")
    pages = ("pages", [sys.executable, "-m", "mjinspect", "site", "build", *flags])

    clean = 0.0
    for label, command in [*steps, pages]:
        t = _timed(command, env=env, cwd=ROOT)
        clean += t
        print(f"clean build, {label}: {t:7.1f} s")
    print(f"clean build, total:      {clean:7.1f} s (target ≤ {BUDGET_CLEAN:.0f} s)")
    rebuild = _timed(pages[1], env=env, cwd=ROOT)
    print(f"rebuild, nothing changed: {rebuild:6.1f} s (target ≤ {BUDGET_REBUILD:.0f} s)")
    whole = sum(_timed(c, env=env, cwd=ROOT) for _, c in [*steps, pages])
    print(f"every step again, nothing changed: {whole:6.1f} s")
    check = _timed([*pages[1], "--check"], env=env, cwd=ROOT)
    print(f"site build --check:      {check:7.1f} s")

    quiet = dict(env, NO_MKDOCS_2_WARNING="1")
    t = _timed(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", str(out / "mkdocs.yml")],
        env=quiet,
    )
    print(f"mkdocs build --strict:   {t:7.1f} s (target ≤ {BUDGET_MKDOCS:.0f} s)")
    zensical = shutil.which("zensical")
    if zensical is not None:
        z = _timed([zensical, "build", "--strict"], cwd=out, env=env)
        print(f"zensical build --strict: {z:7.1f} s")
    build = out / "_build"
    docs = out / "docs"
    tasks = sorted((docs / "tasks").glob("*.md"))
    weights = []
    for page in tasks:
        slug = page.stem
        assets = list((docs / "assets" / "tasks" / slug).glob("*"))
        weights.append((_size([build / "tasks" / f"{slug}.html", *assets]), slug))
    weights.sort(reverse=True)
    total = _size(build.rglob("*"))
    print(f"{len(tasks)} task pages; the heaviest with their assets:")
    for size, slug in weights[:5]:
        print(f"  {slug}: {size / 2**20:.2f} MiB")
    over = [s for s in weights if s[0] > BUDGET_PAGE]
    print(f"pages over {BUDGET_PAGE / 2**20:.0f} MiB: {len(over)}")
    print(f"built site: {total / 2**20:.1f} MiB (target ≤ {BUDGET_SITE / 2**20:.0f} MiB)")
    print(f"project: {out}")
    failed = (
        clean > BUDGET_CLEAN
        or rebuild > BUDGET_REBUILD
        or t > BUDGET_MKDOCS
        or over
        or total > BUDGET_SITE
    )
    if failed:
        sys.exit(1)


if __name__ == "__main__":
    main()
