"""``mjinspect bench``'s words: its options parsed into typed values, and the bench layer's
errors said again with the flag names.

The library (`mjinspect.bench`) takes typed values and names settings (``episodes must be at
least 1``); this module parses ``--set name=value``, ``--grid name=v1,v2``, ``--seeds 0-4`` and
sizes like ``64m`` by the config fields' type hints, and turns a `BenchError` into the line the
user reads (``--episodes must be at least 1``).
"""

from __future__ import annotations

import contextlib
import re
import types
import typing
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, Literal

from mjinspect.bench import errors
from mjinspect.bench.execute import Drift
from mjinspect.bench.plan import type_name
from mjinspect.cli.common import fail, user_errors
from mjinspect.errors import UserError

# The option of each count the bench layer may say is too small (`errors.TooSmall`).
FLAGS = {"episodes": "--episodes", "steps": "--steps", "jobs": "--jobs", "lockstep": "--lockstep"}
_SIZE = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30}


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0,1,2"`` or ``"0-4"`` (inclusive) or a mix → seeds, without duplicates.

    Raises:
        UserError: anything else, naming ``--seeds``.
    """
    seeds: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        m = re.fullmatch(r"(\d+)\s*-\s*(\d+)", part)
        if m and int(m.group(1)) <= int(m.group(2)):
            seeds.extend(range(int(m.group(1)), int(m.group(2)) + 1))
        elif re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        else:
            raise UserError(f"bad --seeds '{text}': write non-negative integers like 0,1,2 or 0-4")
    return tuple(dict.fromkeys(seeds))


def parse_value(raw: str, hint: Any) -> Any:
    """``raw`` (command-line text) as a value of the config field type ``hint``.

    Ints take sizes with binary multiples (``512M``, ``512MiB`` and ``512MB`` are all
    512 · 2**20) and integral floats (``1e6``); tuples take ``400,300``, ``400x300`` or
    ``[400,300]``; bools ``true/false/yes/no/on/off/1/0``; an optional field ``none``.

    Raises:
        ValueError: it is not one.
    """
    text = raw.strip()
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Literal:
        for choice in args:
            if str(choice) == text:
                return choice
        raise ValueError
    if origin in (typing.Union, types.UnionType):
        if text.lower() in ("none", "null") and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return parse_value(text, arg)
            except ValueError:
                continue
        raise ValueError
    if origin is tuple:
        inner = text.strip("[]() ")
        parts = [p for p in re.split(r"[,x\s]+", inner) if p]
        return tuple(parse_value(p, args[0]) for p in parts)
    if hint is bool:
        low = text.lower()
        if low in ("true", "1", "yes", "on"):
            return True
        if low in ("false", "0", "no", "off"):
            return False
        raise ValueError
    if hint is int:
        m = re.fullmatch(r"([0-9_.eE+]+)\s*([kKmMgG](?:i?[bB])?)?", text)
        if not m:
            raise ValueError
        number = float(m.group(1)) if re.search(r"[.eE]", m.group(1)) else int(m.group(1))
        if m.group(2):
            number = number * _SIZE[m.group(2).lower().rstrip("b").rstrip("i")]
        if float(number) != int(number):
            raise ValueError
        return int(number)
    if hint is float:
        return float(text)
    if hint is str:
        return text
    raise ValueError


def split_values(text: str) -> list[str]:
    """Split ``v1,v2,…`` on commas outside brackets (``[32,16],[400,300]`` is two values)."""
    out, depth, cur = [], 0, []
    for ch in text:
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        if ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    out.append("".join(cur))
    return [v.strip() for v in out]


def _assignment(item: str, option: str, hints: Mapping[str, Any], algo: str) -> tuple[str, str]:
    name, sep, raw = item.partition("=")
    name = name.strip()
    if not sep or not name:
        raise UserError(f"bad {option} '{item}': write name=value")
    if name not in hints:
        raise UserError(
            f"unknown {option} name '{name}' for {algo}: valid names are {', '.join(hints)}"
        )
    return name, raw


def _value(name: str, raw: str, hint: Any, option: str) -> Any:
    try:
        return parse_value(raw, hint)
    except (ValueError, KeyError, IndexError):
        raise UserError(f"bad {option} {name}={raw}: expected {type_name(hint)}") from None


def parse_overrides(
    algo: str, hints: Mapping[str, Any], sets: Sequence[str], grid: Sequence[str]
) -> tuple[dict[str, Any], dict[str, list[Any]]]:
    """``--set`` and ``--grid`` items → the fixed overrides and the values of each grid.

    Args:
        algo: the algorithm, for messages.
        hints: its settable config fields (`mjinspect.bench.settable_hints`).
        sets: ``name=value`` items.
        grid: ``name=v1,v2,…`` items.

    Raises:
        UserError: an unknown name (the message lists the valid ones), a value of the wrong
            type, a name given twice, or an empty grid.
    """
    fixed: dict[str, Any] = {}
    for item in sets:
        name, raw = _assignment(item, "--set", hints, algo)
        if name in fixed:
            raise UserError(f"--set {name} is given twice; keep one")
        fixed[name] = _value(name, raw, hints[name], "--set")
    axes: dict[str, list[Any]] = {}
    for item in grid:
        name, raw = _assignment(item, "--grid", hints, algo)
        if name in fixed or name in axes:
            raise UserError(f"{name} is given twice in --set/--grid; keep one")
        values = [_value(name, v, hints[name], "--grid") for v in split_values(raw) if v]
        if not values:
            raise UserError(f"--grid {name} has no values: write {name}=v1,v2,…")
        axes[name] = list(dict.fromkeys(values))
    return fixed, axes


def phrase(exc: errors.BenchError, *, out_option: str = "--results") -> str:
    """The bench layer's error ``exc`` in the words of the command line.

    Args:
        exc: the error.
        out_option: the option of the directory an `Unwritable` names (``--results`` for runs,
            ``--out`` for a report).
    """
    if isinstance(exc, errors.NoAlgorithm):
        return f"choose an algorithm with --algo {'|'.join(exc.choices)}"
    if isinstance(exc, errors.TooSmall):
        option = FLAGS.get(exc.setting, exc.setting)
        return f"{option} must be at least {exc.minimum}, got {exc.value}"
    if isinstance(exc, errors.TwoBudgets):
        return "give one budget: --episodes N or --steps N, not both"
    if isinstance(exc, errors.NoSeeds):
        return "give at least one seed (--seeds 0,1,2)"
    if isinstance(exc, errors.Unwritable):
        return (
            f"cannot write results to '{exc.path}': {exc.reason}; "
            f"choose a writable {out_option} directory"
        )
    if isinstance(exc, errors.NoSuchSweep):
        names = ", ".join(exc.names)
        return f"--only {exc.name}: no such sweep in '{exc.path}'; its sweeps: {names}"
    if isinstance(exc, errors.UnknownBackend):
        return f"--backend {exc.backend}: choose {' or '.join(exc.choices)}"
    if isinstance(exc, errors.AddressWithoutRay):
        return "--address goes with --backend ray"
    if isinstance(exc, errors.RayMissing):
        return "--backend ray needs Ray: pip install 'mjinspect[ray]' (or use --backend local)"
    if isinstance(exc, errors.RayUnreachable):
        return f"{exc} or drop --address to run a local one"
    return str(exc)


@contextlib.contextmanager
def bench_errors(*, out_option: str = "--results") -> Iterator[None]:
    """Inside, a `BenchError` ends the command in its `phrase`, any other user mistake in its own
    line (exit code 2, no traceback); warnings are silenced."""
    with user_errors():
        try:
            yield
        except errors.BenchError as exc:
            raise fail(phrase(exc, out_option=out_option)) from None


def drift_note(drift: Mapping[str, Drift]) -> str:
    """The note that resuming a sweep after an upgrade would mix library versions."""
    libs = ", ".join(
        f"{lib} {' / '.join(d.recorded)} (installed {d.installed})" for lib, d in drift.items()
    )
    return (
        f"[yellow]note:[/] recorded runs of this sweep were made with {libs}; "
        "new runs would mix versions: install the recorded versions "
        "(`pip install -e . -c constraints.txt` for the reference records)"
    )
