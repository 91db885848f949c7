"""Time `mjinspect diff` of two envs after imports (target ≤ 1 s), and a 500-body describe (≤ 2 s).

Run: python benchmarks/bench_diff.py
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")

from mjinspect.api import describe as api_describe  # noqa: E402
from mjinspect.diff import diff  # noqa: E402
from mjinspect.render.jsonout import describe_json  # noqa: E402
from mjinspect.render.markdown import describe_markdown  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "introspect"))
from test_foreign import generated_model  # noqa: E402


def describe(target, kwargs=None, **options):
    """`mjinspect.describe` afresh: a timing never reads the report cache."""
    return api_describe(target, kwargs=kwargs, cache=False, **options)


def best_of(n: int, fn) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    diff("InvertedPendulum-v5", "InvertedPendulum-v4")  # warm-up: imports, first compile
    for a, b in [("Ant-v4", "Ant-v5"), ("Humanoid-v4", "Humanoid-v5"), ("Hopper-v4", "Hopper-v5")]:
        print(f"diff {a} {b}: {best_of(3, lambda a=a, b=b: diff(a, b)):.3f} s (target ≤ 1 s)")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.xml"
        path.write_text(generated_model(500))
        t = best_of(3, lambda: describe_markdown(describe(str(path))))
        tj = best_of(3, lambda: describe_json(describe(str(path))))
        tr = best_of(3, lambda: rich_text(describe(str(path))))
        print(
            f"describe 500-body model: markdown {t:.3f} s, json {tj:.3f} s, rich {tr:.3f} s "
            "(target ≤ 2 s)"
        )


def rich_text(report) -> str:
    from io import StringIO

    from rich.console import Console

    from mjinspect.render.terminal import render

    console = Console(file=StringIO(), width=160)
    render(report, console)
    return console.file.getvalue()


if __name__ == "__main__":
    main()
