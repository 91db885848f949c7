"""Weigh the pictures of task pages: every file of a task's picture set, and the budget verdict.

Run in the venv whose MuJoCo the family builds on (Fetch, Hand, Kitchen and Meta-World on 3.3.0):

    MUJOCO_GL=egl python benchmarks/bench_site_weight.py Ant-v5 AdroitHandDoor-v1
    MUJOCO_GL=egl python benchmarks/bench_site_weight.py Meta-World/MT1:reach-v3
    MUJOCO_GL=egl python benchmarks/bench_site_weight.py --family maze --family dm_control -n 2

``ID:TASK`` passes ``env_name=TASK`` (Meta-World's MT1 tasks). ``--family`` takes the family
names of ``mjinspect/data/families.toml`` (gymnasium, fetch, hand, kitchen, adroit, maze,
metaworld, dm_control) and picks ``-n`` ids of it spread over its registry order (v5 ids only for
Gymnasium's; dm_control's suite tasks and its manipulation tasks' state variants, alternating).

Prints per task: each file's bytes, the total, the GLB's triangles before and after simplification,
and the seconds to plan (GLB export included) and render; then whether every task's assets fit the
page budget (issue 18: ≤ 1.5 MB of assets, the page ≤ 2 MB with its HTML) and whether ~200 tasks
of the measured mean weight fit the site budget (≤ 250 MB).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
warnings.filterwarnings("ignore")

PAGE_BUDGET = 1_500_000  # bytes of pictures, animation and GLB per task page
SITE_BUDGET = 250_000_000  # bytes for the whole site
SITE_TASKS = 200


def _family_ids(name: str, count: int) -> list[str]:
    import gymnasium as gym

    from mjinspect.introspect.families import family_of, variants
    from mjinspect.introspect.targets import needs_mujoco_py, required_kwargs

    tasks = {v.id: v for v in variants()}
    ids: list[str] = []
    for env_id, spec in gym.registry.items():
        family = family_of(spec)
        if family is None or family.name != name or needs_mujoco_py(spec):
            continue
        if name == "gymnasium" and not env_id.endswith("-v5"):
            continue
        if env_id in tasks:
            ids += [f"{env_id}:{value}" for value in tasks[env_id].values()]
        elif not required_kwargs(spec) and "Dense" not in env_id:  # Dense: the same scene
            ids.append(env_id)
    if name == "dm_control":
        # the suite's tasks and the manipulation tasks' state variants (not their camera ones)
        suite = [i for i in ids if "_features" not in i and i.count("-") >= 2]
        features = [i for i in ids if i.endswith("_features-v0")]
        ids = [i for pair in zip(suite, features, strict=False) for i in pair]
        ids += suite[len(features) :] + features[len(suite) :]
    if len(ids) <= count:
        return ids
    step = len(ids) / count
    return [ids[int(i * step)] for i in range(count)]


def _weigh(target: str, docs: Path) -> dict | None:
    from mjinspect.introspect.targets import load
    from mjinspect.render.images import ImageSettings
    from mjinspect.site.cache import write_file
    from mjinspect.site.pictures import plan_pictures, render_pictures
    from mjinspect.site.tasks import task_for

    env_id, _, task_name = target.partition(":")
    kwargs = {"env_name": task_name} if task_name else {}
    try:
        loaded = load(env_id, kwargs)
    except Exception as exc:  # noqa: BLE001 - an id that does not build here: say so, go on
        print(f"{target}: does not build here: {str(exc).splitlines()[0][:160]}")
        return None
    settings = ImageSettings()
    task = task_for(target.replace(":", "-"))
    try:
        t0 = time.perf_counter()
        pictures, glb = plan_pictures(loaded, task, settings, "bench")
        planned = time.perf_counter() - t0
        write_file(docs / pictures.glb.path, glb)
        t0 = time.perf_counter()
        render_pictures(loaded, pictures, docs, settings)
        rendered = time.perf_counter() - t0
    finally:
        loaded.close()
    sizes = {Path(f).name: (docs / f).stat().st_size for f in pictures.files()}
    return {
        "target": target,
        "sizes": sizes,
        "total": sum(sizes.values()),
        "glb": pictures.glb,
        "plan": planned,
        "render": rendered,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ids", nargs="*", help="env ids; ID:TASK passes env_name=TASK")
    p.add_argument("--family", action="append", default=[], help="a family name (repeatable)")
    p.add_argument("-n", "--count", type=int, default=2, help="ids per --family")
    p.add_argument("--out", type=Path, default=None, help="keep the files here (docs/ layout)")
    a = p.parse_args()

    from mjinspect.introspect.targets import import_installed_packages

    import_installed_packages()
    targets = list(a.ids)
    for name in a.family:
        targets += _family_ids(name, a.count)
    if not targets:
        p.error("name ids or --family")
    docs = a.out or Path(tempfile.mkdtemp(prefix="mjinspect-weight-"))
    rows = [r for t in targets if (r := _weigh(t, docs)) is not None]
    for r in rows:
        glb = r["glb"]
        files = "  ".join(f"{name} {size / 1000:.0f}k" for name, size in r["sizes"].items())
        verdict = "ok" if r["total"] <= PAGE_BUDGET else "OVER"
        print(
            f"{r['target']:40s} total {r['total'] / 1e6:5.2f} MB {verdict:4s} | "
            f"faces {glb.faces_before:>7,} -> {glb.faces_after:>6,} "
            f"({glb.simplified} meshes simplified, {glb.shapes} shapes for {glb.exported} geoms) | "
            f"plan {r['plan']:4.1f} s render {r['render']:5.1f} s"
        )
        print(f"    {files}")
    if not rows:
        return
    mean = sum(r["total"] for r in rows) / len(rows)
    worst = max(rows, key=lambda r: r["total"])
    over = [r["target"] for r in rows if r["total"] > PAGE_BUDGET]
    print(
        f"page budget {PAGE_BUDGET / 1e6:.1f} MB of assets: "
        + ("every task fits" if not over else f"OVER for {', '.join(over)}")
        + f" (largest {worst['target']} {worst['total'] / 1e6:.2f} MB)"
    )
    site = SITE_TASKS * mean
    print(
        f"site budget {SITE_BUDGET / 1e6:.0f} MB: {SITE_TASKS} tasks at the mean "
        f"{mean / 1e6:.2f} MB are {site / 1e6:.0f} MB of assets "
        + ("(fits)" if site <= SITE_BUDGET else "(OVER)")
    )
    print(f"files under {docs}")


if __name__ == "__main__":
    main()
