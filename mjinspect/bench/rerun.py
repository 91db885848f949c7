"""The command a run record names: one that reruns the run from a checkout of the repository.

A record is committed and read on other machines, so its ``command`` names no file of the
machine that trained it (`recorded_command`):

- the command as typed, when every file it names is in the repository: a ``--config`` or
  ``--results`` path is written from the repository's root (``benchmarks/reference.toml``), and
  a ``--results`` directory outside the repository is left out (from a checkout, the rerun
  records into ``results/``);
- with a ``--config`` file outside the repository (which no checkout has), each run's own
  single-run command (`SingleRun`, `run_command`): ``mjinspect bench --algo ddpg --env
  Walker2d-v5 --preset default --seeds 0 --steps 100000`` and a ``--kw``/``--set`` for every
  env kwarg and setting the sweep gave, which plans the same run key as the record's;
- a command that would still name a path of this machine (an env kwarg's model file, say) is
  refused before anything trains (`NotRerunnable`, `check_command`).

``mjinspect bench --rerun RECORD`` plans a run from the record's own fields (`rerun_args`), and
`check_same_run` refuses it if the installed agent's preset no longer gives the recorded config.
"""

from __future__ import annotations

import os
import re
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from mjinspect.bench.errors import BenchError

PROGRAM = "mjinspect"
DEFAULT_RESULTS = "results"

# An absolute path of one machine inside text (a command, a record, a page): a POSIX path under
# a directory that holds users' or scratch files, or a Windows drive. The look-behind keeps URL
# paths (``example.org/home/``) and relative ones (``site/tmp/``) out.
MACHINE_PATH = re.compile(
    r"(?<![\w.~/-])/(?:work|home|tmp|root|Users|var/folders|mnt|scratch)/[^\s`'\"|)\]]*"
    r"|(?<![\w\\])[A-Za-z]:(?:\\\\?|/)(?!/)[^\s`'\"|)\]]*"
)


class NotRerunnable(BenchError):
    """The command a record would name cannot rerun it from the repository."""

    def __init__(self, path: str, command: str) -> None:
        self.path, self.command = path, command
        super().__init__(
            f"the run records would name '{path}', a path on this machine, in their command "
            f"({command}): put the file in the repository and name it from there "
            "(an env model file as ./path/to/model.xml)"
        )


class NotTheSameRun(BenchError):
    """A record's fields no longer plan the record's run (the preset changed since)."""

    def __init__(self, path: Path, recorded: str, planned: str) -> None:
        self.path, self.recorded, self.planned = path, recorded, planned
        super().__init__(
            f"record '{path}': its settings now plan run {planned}, not its own {recorded} "
            "(the installed agent's preset or config fields differ from the recording one's); "
            "rerun it with an mjinspect of the record's version"
        )


class RunFacts(Protocol):
    """What a single-run command is made of: a `RunSpec` or a `RunRecord` has it all."""

    env_id: str
    env_kwargs: Mapping[str, Any]
    algo: str
    preset: str
    overrides: Mapping[str, Any]
    seed: int

    @property
    def budget(self) -> Any: ...  # episodes, steps


def machine_paths(text: str) -> list[str]:
    """The absolute machine paths (``/work/…``, ``/home/…``, ``C:\\…``) in ``text``."""
    return [m.group(0) for m in MACHINE_PATH.finditer(text)]


def repo_root(start: Path) -> Path:
    """The repository ``start`` is in (the nearest directory holding ``.git``), else ``start``."""
    here = start.resolve()
    for d in (here, *here.parents):
        if (d / ".git").exists():
            return d
    return here


def _from_root(path: Path | str, root: Path, cwd: Path) -> str | None:
    """``path`` (relative to ``cwd``) written from ``root``; None if it is outside ``root``."""
    full = (cwd / Path(path).expanduser()).resolve()
    try:
        return full.relative_to(root.resolve()).as_posix() or "."
    except ValueError:
        return None


def setting_text(value: Any) -> str:
    """A config value as ``--set name=VALUE`` text that `mjinspect.cli.bench_args.parse_value`
    reads back as ``value``: ``none``, ``true``, ``[400,300]``, ``0.001``."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(setting_text(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def run_command(run: RunFacts, *, results: str | None = None) -> str:
    """The ``mjinspect bench`` command that plans exactly ``run`` (the same run key).

    Args:
        run: a `RunSpec` or a `RunRecord`.
        results: a ``--results`` directory to name (None or ``results``: none).
    """
    words = [PROGRAM, "bench", "--algo", run.algo, "--env", run.env_id]
    for name, value in run.env_kwargs.items():
        words += ["--kw", f"{name}={value!r}"]  # a Python literal, as --kw reads it
    words += ["--preset", run.preset, "--seeds", str(run.seed)]
    if run.budget.episodes is not None:
        words += ["--episodes", str(run.budget.episodes)]
    else:
        words += ["--steps", str(run.budget.steps)]
    for name, value in run.overrides.items():
        words += ["--set", f"{name}={setting_text(value)}"]
    if results is not None and results != DEFAULT_RESULTS:
        words += ["--results", results]
    return shlex.join(words)


@dataclass(frozen=True)
class SingleRun:
    """Each record names its own run's command (`run_command`), into ``results``."""

    results: str | None = None

    def text(self, run: RunFacts) -> str:
        """The command of ``run``."""
        return run_command(run, results=self.results)


# What a sweep records as the command: one text for all its runs, or each run's own.
Command = str | SingleRun


def command_text(command: Command, run: RunFacts) -> str:
    """The command ``run``'s record names."""
    return command if isinstance(command, str) else command.text(run)


def single_run(results: Path, *, cwd: Path | None = None, root: Path | None = None) -> SingleRun:
    """`SingleRun` into ``results``, named from the repository (left out if outside it)."""
    cwd = Path.cwd() if cwd is None else cwd
    return SingleRun(_from_root(results, repo_root(cwd) if root is None else root, cwd))


def _option_value(args: list[str], i: int, option: str) -> tuple[str, int] | None:
    """(value, tokens it spans) of ``option`` at ``args[i]``, as ``--opt v`` or ``--opt=v``."""
    word = args[i]
    if word == option and i + 1 < len(args):
        return args[i + 1], 2
    if word.startswith(option + "="):
        return word[len(option) + 1 :], 1
    return None


def _absolute_path(words: Sequence[str]) -> str | None:
    """The first word, or value after ``=``, that is an absolute path (quotes stripped)."""
    for word in words:
        for text in (word.partition("=")[2] or word, word):  # name=VALUE: the value
            text = text.strip("'\"")
            if text and (os.path.isabs(text) or text.startswith("~") or machine_paths(text)):
                return text
    return None


def recorded_command(
    argv: Sequence[str],
    *,
    config: Path | None,
    results: Path,
    cwd: Path | None = None,
    root: Path | None = None,
) -> Command:
    """What the records of ``mjinspect bench`` run as ``argv`` name as their command.

    Args:
        argv: the process's arguments (``sys.argv``: the program, then ``bench`` …).
        config: the ``--config`` file given, if any.
        results: the results directory the records go to.
        cwd: the directory the paths in ``argv`` are relative to (default: this process's).
        root: the repository (default: `repo_root` of ``cwd``).

    Returns:
        The command text with its paths written from ``root``; `SingleRun` when the config
        file is outside the repository, or ``argv`` is not a ``bench`` command line (a sweep
        started from Python, a test).

    Raises:
        NotRerunnable: the command names another absolute path.
    """
    cwd = Path.cwd() if cwd is None else cwd
    root = repo_root(cwd) if root is None else root
    outside = config is not None and _from_root(config, root, cwd) is None
    if outside or list(argv[1:2]) != ["bench"]:  # no checkout has the file; or run from Python
        return single_run(results, cwd=cwd, root=root)
    args, out, i = list(argv[1:]), [PROGRAM], 0
    while i < len(args):
        option, hit = next(
            ((o, h) for o in ("--config", "--results") if (h := _option_value(args, i, o))),
            ("", None),
        )
        if hit is None:
            if args[i] != "--dry-run":  # what the records name is a command that trains
                out.append(args[i])
            i += 1
            continue
        value, span = hit
        written = _from_root(value, root, cwd)
        if written is not None:  # a --results outside the repository is left out
            out += [option, written]
        i += span
    text = shlex.join(out)
    bad = _absolute_path(out[1:])
    if bad is not None:
        raise NotRerunnable(bad, text)
    return text


def check_command(command: Command, runs: Sequence[RunFacts]) -> None:
    """Refuse (`NotRerunnable`) a command that names an absolute path for any of ``runs``."""
    if isinstance(command, str):
        return
    for run in runs:
        text = command.text(run)
        bad = _absolute_path(shlex.split(text))
        if bad is not None:
            raise NotRerunnable(bad, text)


def rerun_args(record: RunFacts) -> dict[str, Any]:
    """The `mjinspect.bench.plan_sweep` arguments that plan ``record``'s run again."""
    return {
        "algo": record.algo,
        "env_id": record.env_id,
        "env_kwargs": dict(record.env_kwargs),
        "preset": record.preset,
        "seeds": (record.seed,),
        "episodes": record.budget.episodes,
        "steps": record.budget.steps,
        "overrides": dict(record.overrides),
    }


def check_same_run(path: Path, recorded_key: str, planned_keys: Sequence[str]) -> None:
    """Refuse (`NotTheSameRun`) a rerun whose plan is not the recorded run."""
    if list(planned_keys) != [recorded_key]:
        raise NotTheSameRun(path, recorded_key, ", ".join(planned_keys))


__all__ = [
    "Command",
    "MACHINE_PATH",
    "NotRerunnable",
    "NotTheSameRun",
    "SingleRun",
    "check_command",
    "check_same_run",
    "command_text",
    "machine_paths",
    "recorded_command",
    "repo_root",
    "rerun_args",
    "run_command",
    "setting_text",
    "single_run",
]
