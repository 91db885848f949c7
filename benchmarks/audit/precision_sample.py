"""Draw the stratified random sample of committed audit findings that
``benchmarks/audit/precision-2031.md`` checks by hand.

Strata are family × kind over ``site/reports/*/*.audit.json`` as committed on ``main`` at
0d3475c. Every stratum gets one finding; the rest of the 30 go to the strata in proportion to
their size beyond that one (largest remainder). Within a stratum, findings (sorted by target,
line) are drawn with ``random.Random(2031)``. Run: ``python benchmarks/audit/precision_sample.py``.
"""

from __future__ import annotations

import json
import random
import sys
from collections import defaultdict
from pathlib import Path

SIZE, SEED = 30, 2031


def main(root: Path) -> None:
    strata: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for path in sorted(root.glob("*/*.audit.json")):
        audit = json.loads(path.read_text())["audit"]
        for f in audit["findings"]:
            strata[(path.parent.name, f["kind"])].append({"target": audit["target"], **f})
    keys = sorted(strata)
    total = sum(len(v) for v in strata.values())
    take = dict.fromkeys(keys, 1)
    extra = SIZE - len(keys)
    surplus = {k: max(SIZE * len(strata[k]) / total - 1, 0.0) for k in keys}
    scale = extra / sum(surplus.values())
    shares = {k: surplus[k] * scale for k in keys}
    for k in keys:
        take[k] += int(shares[k])
    rest = extra - sum(int(s) for s in shares.values())
    for k in sorted(keys, key=lambda k: shares[k] - int(shares[k]), reverse=True)[:rest]:
        take[k] += 1
    rng = random.Random(SEED)
    n = 0
    for k in keys:
        found = sorted(strata[k], key=lambda f: (f["target"], f["line"]))
        for f in rng.sample(found, min(take[k], len(found))):
            n += 1
            print(json.dumps({"n": n, "family": k[0], **f}, ensure_ascii=False))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "site/reports"))
