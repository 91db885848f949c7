"""How much of each observation mjinspect attributes, per env id and per family, with timings.

    python benchmarks/attribution.py [--import PKG …] [--family PREFIX …] [--ids ID …] [--json OUT]

For every id it builds the env, derives and verifies the observation layout
(``observation_report``) and prints the size, the unattributed count, the largest rebuild error
and the wall time; then the attributed share per family (the id's prefix up to the first
``_``/``-``/digit run, or the ``Meta-World/MT1`` task). Envs that fail to build are listed with
their one-line reason. Run it in each venv (mujoco 4.0.1 and 3.3.0) to cover every family.
"""

from __future__ import annotations

import argparse
import collections
import importlib
import json
import re
import sys
import time

import gymnasium as gym

from mjinspect.errors import LayoutError, UserError
from mjinspect.introspect.observation import observation_report
from mjinspect.introspect.targets import load


def family(env_id: str, kwargs: dict) -> str:
    if "env_name" in kwargs:
        return env_id.split("/")[0]
    if env_id.startswith("dm_control/"):
        return "dm_control"
    head = re.split(r"[-_]|(?<=[a-z])(?=[A-Z])", env_id.split("/")[-1])[0]
    return head


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--import", dest="imports", action="append", default=[])
    p.add_argument("--family", action="append", default=[])
    p.add_argument("--ids", nargs="*", default=[])
    p.add_argument("--metaworld", action="store_true", help="the 50 Meta-World/MT1 tasks")
    p.add_argument("--tasks", nargs="*", default=[], help="Meta-World/MT1 tasks by env_name")
    p.add_argument("--limit", type=int, default=0)
    p.add_argument("--show", action="store_true", help="print the unattributed rows")
    p.add_argument("--json")
    a = p.parse_args()
    for name in a.imports:
        importlib.import_module(name)
    targets: list[tuple[str, dict]] = [(i, {}) for i in a.ids]
    if a.family:
        targets += [(i, {}) for i in gym.registry if i.startswith(tuple(a.family))]
    if a.metaworld:
        import metaworld

        names = sorted(metaworld.ALL_V3_ENVIRONMENTS)
        targets += [("Meta-World/MT1", {"env_name": n}) for n in names]
    targets += [("Meta-World/MT1", {"env_name": n}) for n in a.tasks]
    if a.limit:
        targets = targets[: a.limit]
    results = []
    per_family: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])
    for env_id, kwargs in targets:
        label = env_id + (f" {kwargs['env_name']}" if kwargs else "")
        t0 = time.perf_counter()
        try:
            loaded = load(env_id, kwargs)
        except UserError as exc:
            print(f"{label:55s} does not build: {exc}"[:200])
            results.append({"id": label, "error": str(exc)})
            continue
        try:
            loaded.reset(0)
            rep = observation_report(loaded.env)
        except (LayoutError, Exception) as exc:  # noqa: BLE001 - a survey: report and go on
            print(f"{label:55s} FAILED {type(exc).__name__}: {exc}"[:300])
            results.append({"id": label, "failed": f"{type(exc).__name__}: {exc}"})
            loaded.close()
            continue
        dt = time.perf_counter() - t0
        loaded.close()
        fam = family(env_id, kwargs)
        per_family[fam][0] += rep.size
        per_family[fam][1] += rep.unattributed
        print(
            f"{label:55s} {rep.size:4d} obs  {rep.unattributed:3d} unattributed  "
            f"err {rep.verification.max_abs_error:.2g}  {dt:5.2f} s  {rep.not_probed or ''}"
        )
        if a.show:
            for r in rep.rows:
                if r.transform == "unattributed":
                    print(f"      {r.key}[{r.index}]: {r.note}")
        results.append(
            {"id": label, "size": rep.size, "unattributed": rep.unattributed, "seconds": dt}
        )
    print()
    for fam, (n, u) in sorted(per_family.items()):
        print(f"{fam:20s} {n:6d} indices  {u:5d} unattributed  {100 * (n - u) / max(n, 1):6.2f} %")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"results": results, "families": per_family}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
