"""Draw the stratified random samples of committed audit findings that
``benchmarks/audit/precision-<seed>.md`` check by hand.

Strata are family × kind over ``site/reports/*/*.audit.json``. Two allocation schemes:

* ``surplus`` (the 2031 sample, main at 0d3475c, n=30): every stratum gets one finding; the
  rest go in proportion to each stratum's size beyond that one (largest remainder); within a
  stratum the findings are sorted by (target, line).
* ``cut`` (the 2032 sample, main at 92cd946, n=48; the 2033 sample, main at 1f6754c, n=48):
  each stratum gets its proportional share ``round(n × size / total)``, at least one; while
  the total exceeds n the stratum with the largest allocation (then the largest size) gives one
  back, while it falls short the stratum with the largest rounding loss gets one. The
  population is sorted by (family, target, line, kind).

Within each stratum (in sorted order) the findings are drawn with ``random.Random(seed)``.
Run: ``python benchmarks/audit/precision_sample.py --seed 2032 --n 48`` (the default; ``--seed
2033`` for the 2033 sample) or ``--seed 2031 --n 30 --scheme surplus``. Prints one JSON line
per sampled finding.
"""

from __future__ import annotations

import argparse
import json
import random
from collections import defaultdict
from pathlib import Path


def load(root: Path) -> dict[tuple[str, str], list[dict]]:
    """Return the committed findings under ``root``, grouped by (family, kind)."""
    strata: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for path in sorted(root.glob("*/*.audit.json")):
        audit = json.loads(path.read_text())["audit"]
        for f in audit["findings"]:
            strata[(path.parent.name, f["kind"])].append({"target": audit["target"], **f})
    return strata


def allocate_surplus(sizes: dict[tuple[str, str], int], n: int) -> dict[tuple[str, str], int]:
    """Return one per stratum plus the rest in proportion to size beyond one (2031 scheme)."""
    keys = sorted(sizes)
    total = sum(sizes.values())
    take = dict.fromkeys(keys, 1)
    extra = n - len(keys)
    surplus = {k: max(n * sizes[k] / total - 1, 0.0) for k in keys}
    scale = extra / sum(surplus.values())
    shares = {k: surplus[k] * scale for k in keys}
    for k in keys:
        take[k] += int(shares[k])
    rest = extra - sum(int(s) for s in shares.values())
    for k in sorted(keys, key=lambda k: shares[k] - int(shares[k]), reverse=True)[:rest]:
        take[k] += 1
    return take


def allocate_cut(sizes: dict[tuple[str, str], int], n: int) -> dict[tuple[str, str], int]:
    """Return the proportional allocation, at least one each, cut from the largest to reach n."""
    keys = sorted(sizes)
    total = sum(sizes.values())
    share = {k: n * sizes[k] / total for k in keys}
    take = {k: min(sizes[k], max(1, round(share[k]))) for k in keys}
    while sum(take.values()) > n:
        k = max(keys, key=lambda k: (take[k], sizes[k]))
        take[k] -= 1
    while sum(take.values()) < n:
        k = max((k for k in keys if take[k] < sizes[k]), key=lambda k: share[k] - take[k])
        take[k] += 1
    return take


def draw(root: Path, n: int, seed: int, scheme: str) -> list[dict]:
    """Return the sampled findings, numbered, each with its family and allocation."""
    strata = load(root)
    sizes = {k: len(v) for k, v in strata.items()}
    take = (allocate_cut if scheme == "cut" else allocate_surplus)(sizes, n)
    rng = random.Random(seed)
    out: list[dict] = []
    for k in sorted(strata):
        if scheme == "cut":
            found = sorted(strata[k], key=lambda f: (k[0], f["target"], f["line"], f["kind"]))
        else:
            found = sorted(strata[k], key=lambda f: (f["target"], f["line"]))
        for f in rng.sample(found, min(take[k], len(found))):
            out.append(
                {
                    "n": len(out) + 1,
                    "family": k[0],
                    "stratum_size": sizes[k],
                    "stratum_take": take[k],
                    **f,
                }
            )
    return out


def main() -> None:
    """Print the sample as JSON lines (and the population per stratum with ``--strata``)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("root", nargs="?", default="site/reports", type=Path)
    p.add_argument("--seed", type=int, default=2032)
    p.add_argument("--n", type=int, default=48)
    p.add_argument("--scheme", choices=("cut", "surplus"), default="cut")
    p.add_argument("--strata", action="store_true", help="print the strata table instead")
    args = p.parse_args()
    if args.strata:
        sizes = {k: len(v) for k, v in load(args.root).items()}
        take = (allocate_cut if args.scheme == "cut" else allocate_surplus)(sizes, args.n)
        for k in sorted(sizes):
            print(f"{k[0]}\t{k[1]}\t{sizes[k]}\t{take[k]}")
        return
    for f in draw(args.root, args.n, args.seed, args.scheme):
        print(json.dumps(f, ensure_ascii=False))


if __name__ == "__main__":
    main()
