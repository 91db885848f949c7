"""Measure which MuJoCo versions each env family builds on, in the venv that runs this script.

Run with the venv's own interpreter (mjinspect installed in it, e.g. ``pip install -e .``):

    VENV/bin/python benchmarks/compat.py [--family NAME]… [--write mjinspect/data/compat.toml]

Every known package that is installed is imported (``mjinspect/data/families.toml``), then every
registered id of each family (a task variant once per task: Meta-World's MT1 per ``env_name``) is
built as a user would: ``gymnasium.make``, ``reset(seed=0)``, one step of a seeded random action,
``close``. Ids that need mujoco-py, vector-only ids and ids with required kwargs nobody gives are
not measured. One line per family is printed; ``--write`` replaces this MuJoCo version's checks of
the measured families in the TOML file and keeps every other check, so running it in one venv per
MuJoCo version builds up the table that `describe` and `list` quote
(`mjinspect.introspect.families`).
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import importlib.metadata
import io
import json
import logging
import platform
import time
import tomllib
import warnings
from pathlib import Path

import gymnasium as gym

from mjinspect.catalog import entries
from mjinspect.introspect.families import Check, families, family_of, mujoco_version
from mjinspect.introspect.targets import (
    error_line,
    import_installed_packages,
    needs_mujoco_py,
    raised_at,
    required_kwargs,
)

HEADER = """\
# Which MuJoCo versions each env family builds on: measured by benchmarks/compat.py, one run per
# venv (one MuJoCo version each), merged here. Do not edit by hand; rerun the script instead.
# Each [[check]]: a family's registered ids (a task variant once per task) built with gym.make,
# reset(seed=0) and one seeded random step on one MuJoCo version; `failed` lists the ids that did
# not, `failure` is the first one's error. mjinspect quotes these in `describe` and `list` when an
# env of a family does not build on the installed MuJoCo.
"""


def _label(env_id: str, kwargs: dict[str, object]) -> str:
    return " ".join([env_id, *(f"{k}={v}" for k, v in kwargs.items())])


def _builds(env_id: str, kwargs: dict[str, object]) -> str | None:
    """None when the id builds, resets and steps; else its error in one line."""
    try:
        with (
            warnings.catch_warnings(),
            contextlib.redirect_stdout(io.StringIO()),
            contextlib.redirect_stderr(io.StringIO()),
        ):
            warnings.simplefilter("ignore")
            env = gym.make(env_id, **kwargs)
            try:
                env.reset(seed=0)
                env.action_space.seed(0)
                env.step(env.action_space.sample())
            finally:
                env.close()
    except Exception as exc:  # noqa: BLE001 - the failure is what is measured
        return f"{error_line(exc)[:300]} ({raised_at(exc)})"
    return None


def measure(names: set[str] | None) -> list[Check]:
    """Build every measurable id of the chosen families (all when ``names`` is None)."""
    logging.disable(logging.WARNING)  # dm_control's absl deprecation notices
    import_installed_packages()
    by_family: dict[str, list[tuple[str, dict[str, object]]]] = {}
    for entry in entries():
        family = family_of(entry.spec)
        if family is None or (names is not None and family.name not in names):
            continue
        if entry.spec.entry_point is None or needs_mujoco_py(entry.spec):
            continue
        if any(k not in entry.kwargs for k in required_kwargs(entry.spec)):
            continue
        by_family.setdefault(family.name, []).append((entry.id, dict(entry.kwargs)))
    date = datetime.date.today().isoformat()
    checks = []
    for family in families():
        ids = by_family.get(family.name)
        if not ids:
            continue
        t0 = time.perf_counter()
        failed, first = [], ""
        for env_id, kwargs in ids:
            error = _builds(env_id, kwargs)
            if error is not None:
                failed.append(_label(env_id, kwargs))
                first = first or f"{_label(env_id, kwargs)}: {error}"
        checks.append(
            Check(
                family=family.name,
                mujoco=mujoco_version(),
                ids=len(ids),
                built=len(ids) - len(failed),
                failed=tuple(failed),
                failure=first,
                package=f"{family.package} {importlib.metadata.version(family.package)}",
                gymnasium=importlib.metadata.version("gymnasium"),
                python=platform.python_version(),
                date=date,
            )
        )
        print(
            f"{family.name:12s} mujoco {mujoco_version():8s} {len(ids) - len(failed):4d}/"
            f"{len(ids):<4d} built  ({time.perf_counter() - t0:.1f} s)  {first[:100]}",
            flush=True,
        )
    return checks


def _toml_value(value: object) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, int):
        return str(value)
    return json.dumps(str(value), ensure_ascii=False)  # a JSON string is a TOML basic string


def write(path: Path, new: list[Check]) -> None:
    """Replace the checks of ``new``'s (family, MuJoCo version) pairs in ``path``; keep the rest."""
    old = []
    if path.is_file():
        old = tomllib.loads(path.read_text("utf-8")).get("check", [])
    replaced = {(c.family, c.mujoco) for c in new}
    kept = [c for c in old if (c["family"], c["mujoco"]) not in replaced]
    rows = kept + [c.__dict__ for c in new]
    order = {f.name: i for i, f in enumerate(families())}

    def key(c: dict[str, object]) -> tuple[int, tuple[int, ...]]:
        version = tuple(int(n) for n in str(c["mujoco"]).split(".") if n.isdigit())
        return order.get(str(c["family"]), len(order)), version

    fields = list(Check.__dataclass_fields__)
    lines = [HEADER]
    for c in sorted(rows, key=key):
        lines.append("[[check]]")
        lines.extend(f"{name} = {_toml_value(c.get(name, ''))}" for name in fields)
        lines.append("")
    path.write_text("\n".join(lines), encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--family", action="append", help="measure only this family; repeatable")
    parser.add_argument("--write", type=Path, help="merge the checks into this TOML file")
    args = parser.parse_args()
    checks = measure(set(args.family) if args.family else None)
    if args.write is not None:
        write(args.write, checks)
        print(f"wrote {len(checks)} checks into {args.write}")


if __name__ == "__main__":
    main()
