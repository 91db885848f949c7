"""Time `mjinspect audit`: one env once its report is cached (target ≤ 1 s), all 21 buildable
v4/v5 ids in total (≤ 15 s), and the site's step (every committed report, no env built).

Run: python benchmarks/bench_audit.py
"""

from __future__ import annotations

import subprocess
import sys
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")

from mjinspect.audit import audit  # noqa: E402
from mjinspect.audit.stored import refresh_audits  # noqa: E402
from mjinspect.introspect.targets import buildable_env_ids  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_diff import best_of  # noqa: E402 - one best-of timer for the benchmarks

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ids = [i for i in buildable_env_ids() if i.endswith(("-v4", "-v5"))]
    t0 = time.perf_counter()
    for env_id in ids:  # the reports: described once, then read from mjinspect's cache
        audit(env_id)
    print(
        f"first audit of {len(ids)} ids (describes what is not cached): "
        f"{time.perf_counter() - t0:.1f} s"
    )
    for env_id in ("Ant-v5", "Humanoid-v5", "Hopper-v4"):
        t = best_of(3, lambda env_id=env_id: audit(env_id))
        print(f"audit {env_id}, report cached: {t:.3f} s (target ≤ 1 s)")
    t = best_of(3, lambda: [audit(i) for i in ids])
    print(f"audit of all {len(ids)} v4/v5 ids, reports cached: {t:.2f} s (target ≤ 15 s)")
    cli = [sys.executable, "-m", "mjinspect", "audit", "Ant-v5", "--format", "json"]
    t = best_of(3, lambda: subprocess.run(cli, check=True, capture_output=True))
    print(f"`mjinspect audit Ant-v5 --format json` as a process, imports included: {t:.2f} s")
    t = best_of(3, lambda: refresh_audits(ROOT / "site"))
    print(f"`mjinspect site audit` step, every committed report (unchanged): {t:.2f} s")


if __name__ == "__main__":
    main()
