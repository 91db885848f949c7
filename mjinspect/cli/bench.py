"""``mjinspect bench``: train the reference agents, record runs, report them.

Thin wrappers over `mjinspect.bench`: options are parsed (`mjinspect.cli.bench_args`) and drawn
here, everything else (checks, sweeps, records, tables, plots) happens in the library. A user
mistake prints one line to stderr, in the words of the options, and exits with code 2.
"""

from __future__ import annotations

import sys
from collections import deque
from datetime import datetime
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
)
from rich.table import Column, Table

from mjinspect import bench
from mjinspect.bench.judge import Verdict
from mjinspect.cli.bench_args import bench_errors, drift_note, parse_overrides, parse_seeds
from mjinspect.cli.common import import_registering
from mjinspect.errors import UserError
from mjinspect.render import fmt
from mjinspect.render.fmt import count

app = typer.Typer(
    add_completion=False,
    pretty_exceptions_enable=False,
)


class RichProgress:
    """A rich progress bar per run: episodes or steps done, env steps/s, recent return."""

    def __init__(self, console: Console) -> None:
        # On a narrow terminal the run's name wraps onto more lines; the figures are never cut.
        figures = Column(no_wrap=True)
        self.bar = Progress(
            TextColumn("{task.description}", table_column=Column(ratio=1, overflow="fold")),
            BarColumn(bar_width=12),
            MofNCompleteColumn(table_column=figures),
            TextColumn("{task.fields[unit]}", table_column=figures),
            TextColumn("{task.fields[episode]}", table_column=figures),  # with a steps budget
            TextColumn("{task.fields[sps]} steps/s", table_column=figures),
            TextColumn("recent {task.fields[recent]}", table_column=figures),
            TimeElapsedColumn(table_column=figures),
            console=console,
            transient=False,
        )
        self.tasks: dict[str, TaskID] = {}
        self.recent: dict[str, deque[float]] = {}
        self.units: dict[str, str] = {}
        self.skipped = 0  # runs another process was training or had recorded

    def __enter__(self) -> RichProgress:
        self.bar.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.__exit__(*exc)

    def run_started(self, run: bench.RunSpec, *, total: int, unit: str) -> None:
        self.tasks[run.key] = self.bar.add_task(
            run.label, total=total, unit=unit, episode="", sps="-", recent="-"
        )
        self.recent[run.key] = deque(maxlen=10)
        self.units[run.key] = unit

    def episode(self, run: bench.RunSpec, *, episode: int, ret: float, env_steps: int) -> None:
        task = self.tasks[run.key]
        recent = self.recent[run.key]
        recent.append(ret)
        elapsed = self.bar.tasks[task].elapsed or 0.0
        done = episode + 1 if self.units[run.key] == "episodes" else env_steps
        self.bar.update(
            task,
            completed=done,
            episode="" if self.units[run.key] == "episodes" else f"ep {episode + 1}",
            sps=f"{env_steps / elapsed:,.0f}" if elapsed > 0 else "-",
            recent=f"{sum(recent) / len(recent):.1f}",
        )

    def run_finished(self, run: bench.RunSpec, record: bench.RunRecord) -> None:
        task = self.tasks[run.key]
        self.bar.update(task, completed=self.bar.tasks[task].total)

    def run_skipped(self, run: bench.RunSpec, *, reason: str) -> None:
        self.skipped += 1
        self.bar.console.print(
            f"{run.env_id} {run.algo} {run.label}: skipped, {reason}", soft_wrap=True
        )


def run_lines(
    env_id: str, env_kwargs: dict[str, Any], algo: str, preset: str, overrides: dict[str, Any]
) -> list[str]:
    """A run described one fact per line, so a table column never has to cut an env id."""
    lines = [env_id, *(f"  {k}={v!r}" for k, v in env_kwargs.items())]
    return lines + [f"{algo} {preset}", *(f"  {k}={v}" for k, v in overrides.items())]


def summary_table(groups: list[bench.GroupSummary], title: str) -> Table:
    """Mean ± std over seeds of each configuration, one row each.

    It fits an 80-column terminal without cutting an env id or a number: a run is described one
    fact per line (env id, its kwargs, algorithm and preset, each changed setting, seeds), and
    each std goes on a line under its mean. Where a setting measures success (its family is
    judged by it), a final evaluation success column joins the returns ("not measured" in the
    rows that do not).
    """
    table = Table(title=title, show_lines=True)
    table.add_column("run", no_wrap=True, overflow="fold")
    judged = any(g.final_success is not None for g in groups)
    names = ["final train return", "final eval return"]
    names += ["final eval success"] if judged else []
    for name in (*names, "wall time (s)", "env steps/s"):
        table.add_column(name, justify="right")

    def stat(value: bench.Stat | None, digits: int = 1) -> str:
        return fmt.stat(value, digits).replace(" ± ", "\n± ")

    for g in groups:
        run = run_lines(g.env_id, g.env_kwargs, g.algo, g.preset, g.overrides)
        run.append(count(len(g.seeds), "seed"))
        success = [stat(g.final_success, 2) if g.final_success else "not measured"]
        table.add_row(
            "\n".join(run),
            stat(g.final_train),
            stat(g.final_eval),
            *(success if judged else []),
            stat(g.wall_time),
            stat(g.steps_per_s, 0),
        )
    return table


def rerun_calls(
    paths: list[Path], *, sweep_options_given: bool
) -> tuple[list[dict[str, Any]], list[str]]:
    """``--rerun``: the `mjinspect.bench.plan_sweep` call of each record's run, and its key.

    Raises:
        UserError: sweep options given as well; a record that cannot be read.
    """
    if sweep_options_given:
        raise UserError(
            "--rerun takes the run from the record: drop --config, --algo, --env, --kw, "
            "--preset, --seeds, --episodes, --steps, --set, --grid and --only"
        )
    records = [bench.read_record(p) for p in paths]
    return [bench.rerun_args(r) for r in records], [r.key for r in records]


def reproduce_calls(
    paths: list[Path], *, sweep_options_given: bool
) -> tuple[list[dict[str, Any]], list[str], list[dict[str, Any]]]:
    """``--reproduce``: as `rerun_calls`, and the calls that plan each run as a reproduction of
    its record (recorded beside it under its own key, `mjinspect.bench.Reproduction`).

    Raises:
        UserError: sweep options given as well; a record that cannot be read.
    """
    calls, keys = rerun_calls(paths, sweep_options_given=sweep_options_given)
    agents = [bench.read_record(p).agent for p in paths]
    again = [
        {**c, "reproduces": bench.Reproduction(key=k, agent_version=a)}
        for c, k, a in zip(calls, keys, agents, strict=True)
    ]
    return calls, keys, again


def check_plans(
    plans: list[bench.SweepPlan], command: bench.Command, *, rerun: list[Path], keys: list[str]
) -> None:
    """Refuse a record's rerun that plans another run, and a command that cannot rerun a run.

    Raises:
        BenchError: `mjinspect.bench.rerun.NotTheSameRun` or `NotRerunnable`.
    """
    for i, plan in enumerate(plans):
        if rerun:
            bench.check_same_run(rerun[i], keys[i], [r.key for r in plan.runs])
        bench.check_command(command, plan.runs)


def dry_run_table(plans: list[bench.SweepPlan], command: bench.Command, results: Path) -> Table:
    """``--dry-run``: every planned run, whether it is recorded, and the command its record
    names (`mjinspect.bench.rerun`)."""
    table = Table(title=f"planned runs (records in {results}); nothing trained", show_lines=True)
    for col in ("run", "key", "state", "its record's command"):
        table.add_column(col, overflow="fold")
    for plan in plans:
        done = {r.key for r in plan.done}
        for r in plan.runs:
            what = run_lines(r.env_id, r.env_kwargs, r.algo, r.preset, r.overrides)
            table.add_row(
                escape("\n".join([*what, f"seed {r.seed}"])),
                r.key,
                "recorded: skipped" if r.key in done else "to train",
                escape(bench.command_text(command, r)),
            )
    return table


def sweep_calls(
    *,
    config: Path | None,
    only: list[str],
    results: Path,
    algo: str | None,
    env: str | None,
    kw: list[str],
    preset: str,
    seeds: str,
    episodes: int | None,
    steps: int | None,
    sets: list[str],
    grid: list[str],
) -> tuple[list[dict[str, Any]], Path]:
    """The `mjinspect.bench.plan_sweep` calls the options ask for (those of a ``--config`` file,
    or one from the other options), and the results directory.

    Raises:
        UserError: an option that cannot be parsed; ``--only`` without ``--config``.
    """
    if config is not None:
        from mjinspect.bench.sweeps import load_sweeps

        sweeps = load_sweeps(config, only=only)
        # the file's own results directory, unless --results names another
        where = sweeps.results_dir(None if results == Path("results") else results)
        return [e.plan_args() for e in sweeps.entries], where
    if only:
        raise UserError("--only goes with --config")
    from mjinspect.introspect.kwargs import parse_kwargs

    env_kwargs = parse_kwargs(kw)
    seed_list = parse_seeds(seeds)
    overrides: dict[str, Any] = {}
    axes: dict[str, list[Any]] = {}
    if sets or grid:
        overrides, axes = parse_overrides(algo or "", bench.settable_hints(algo), sets, grid)
    call = dict(
        algo=algo, env_id=env, env_kwargs=env_kwargs, preset=preset, seeds=seed_list,
        episodes=episodes, steps=steps, overrides=overrides, grid=axes,
    )  # fmt: skip
    return [call], results


def train_plans(
    console: Console,
    plans: list[bench.SweepPlan],
    results: Path,
    command: bench.Command,
    *,
    backend: Any,
    address: str | None,
    jobs: int,
    lockstep: int | None,
    checkpoint_every: int,
) -> None:
    """Train every plan's runs without a record, then print how many and the summary table."""
    records: list[bench.RunRecord] = []
    skipped = 0
    for plan in plans:
        if plan.done:
            console.print(
                f"{plan.algo} on {plan.runs[0].env_id}: {len(plan.done)} of "
                f"{len(plan.runs)} runs already recorded in {results}: skipped"
            )
            drift = bench.version_drift(plan)
            if drift:
                console.print(drift_note(drift), soft_wrap=True)
        progress = RichProgress(console)
        with progress:
            records += bench.execute(
                plan, backend=backend, address=address, jobs=jobs, lockstep=lockstep,
                progress=progress, checkpoint_every=checkpoint_every, command=command,
            )  # fmt: skip
        skipped += progress.skipped
    console.print(f"{count(len(records), 'run')}, records in {results}", soft_wrap=True)
    if skipped:
        console.print(
            f"[yellow]note:[/] {count(skipped, 'run')} skipped: another "
            "`mjinspect bench` process is "
            "training them (or just recorded them); rerun this sweep once it has stopped to "
            "train any it left",
            soft_wrap=True,
        )
    console.print(summary_table(bench.summarize(records), "mean ± std over seeds"))


@app.callback(invoke_without_command=True)
def run(
    ctx: typer.Context,
    algo: Annotated[
        str | None, typer.Option("--algo", help="qlearning, sarsa or ddpg.", show_default=False)
    ] = None,
    env: Annotated[
        str | None,
        typer.Option("--env", help="Env id; default HalfCheetah-v5 (the paper's task)."),
    ] = None,
    kw: Annotated[
        list[str] | None, typer.Option("--kw", help="Env kwarg name=value (repeatable).")
    ] = None,
    preset: Annotated[
        str, typer.Option("--preset", help="A preset of the algorithm: paper, default, …")
    ] = "default",
    seeds: Annotated[str, typer.Option("--seeds", help="Seeds: 0,1,2 or 0-4.")] = "0",
    episodes: Annotated[
        int | None, typer.Option("--episodes", help="Training episodes per run.")
    ] = None,
    steps: Annotated[int | None, typer.Option("--steps", help="Env steps per run.")] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Config field name=value (repeatable)."),
    ] = None,
    grid: Annotated[
        list[str] | None,
        typer.Option("--grid", help="Sweep a config field: name=v1,v2,… (repeatable)."),
    ] = None,
    results: Annotated[Path, typer.Option("--results", help="Directory of run records.")] = Path(
        "results"
    ),
    jobs: Annotated[int, typer.Option("--jobs", help="Parallel worker processes.")] = 1,
    checkpoint_every: Annotated[
        int,
        typer.Option(
            "--checkpoint-every",
            help="DDPG: save a run's state every N env steps under <results>/.partial/ so a "
            "killed run resumes where it was (0: never; local backend only).",
            min=0,
        ),
    ] = 25_000,
    lockstep: Annotated[
        int | None,
        typer.Option("--lockstep", help="At most N runs trained together per process."),
    ] = None,
    backend: Annotated[
        str, typer.Option("--backend", help="local (processes here) or ray (Ray tasks).")
    ] = "local",
    address: Annotated[
        str | None,
        typer.Option("--address", help="Ray cluster address (host:port); default: a local one."),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(
            "--config", help=escape("A TOML sweep file ([[sweep]] tables) instead of options.")
        ),
    ] = None,
    only: Annotated[
        list[str] | None, typer.Option("--only", help="With --config: only this sweep name.")
    ] = None,
    rerun: Annotated[
        list[Path] | None,
        typer.Option(
            "--rerun",
            help="A run record (JSON) whose run to train again from its own fields (repeatable; "
            "instead of the sweep options).",
        ),
    ] = None,
    reproduce: Annotated[
        list[Path] | None,
        typer.Option(
            "--reproduce",
            help="A run record (JSON) whose run to train again with the installed agent, "
            "recorded beside it under its own key (repeatable; instead of the sweep options).",
        ),
    ] = None,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Check and list the runs; train none.")
    ] = False,
) -> None:
    r"""Train Q-learning, SARSA or DDPG on a MuJoCo task and record every run (`mjinspect bench --algo qlearning`), or report recorded runs (`mjinspect bench report`).

    Every run of the sweep the options (or `--config`) ask for that has no record yet is trained, then mean ± std over seeds is printed. The reference agents: tabular Q-learning and SARSA over a discretized observation/action space (one TD core; K buckets per dimension, mixed-radix or hashed state index and joint or factored actions, chosen to fit a memory cap and recorded), and DDPG in numpy (float32, Ornstein-Uhlenbeck or Gaussian noise, target networks, replay buffer). With no `--env` the task is HalfCheetah-v5, the paper's. `--set`/`--grid` values are read by the config field's type (`--set max_table_bytes=64m`, `--grid hidden=[32,16],400x300`, `--set critic_hidden=none`); a mistake names the option and the valid names or type, in one line, exit code 2.

    One JSON record per (env, kwargs, algorithm, hyper-parameters, seed), written atomically under `<results>/<env>/<algo>/<key>.json` with schema `mjinspect-bench-run/1` (`mjinspect schema run`); a rerun skips every run that has a record, so a killed sweep resumes. Several `mjinspect bench` processes can share one results directory: the process training a run holds a lock on it (`flock`, released by the kernel if the process dies), and the others skip that run and say so, as they skip a run recorded after they started; no run is trained or written twice. The same seed gives the same record on the same machine; on another, CPU-specific kernels (OpenBLAS picks its kernels per CPU model) round differently and a float32 DDPG run can learn differently, so each record names its CPU and BLAS kernel (`machine`) and the version of the agent that trained it (`agent_version`; the site's benchmark and records pages say which committed records an older agent made and whether the installed one computes the same returns from their seeds).

    Each record names a command that reruns it from a checkout of the repository, on any machine: the command as typed, with a `--config` or `--results` path written from the repository's root (a `--results` directory outside it is left out); with a sweep file outside the repository (which no checkout has), the run's own `mjinspect bench --algo … --env … --preset … --seeds N --steps N` command with a `--kw`/`--set` for each env kwarg and setting the sweep gave, which plans the same run key. A command that would name another path of this machine (an env kwarg's model file outside the repository) is refused before anything trains. `--rerun RECORD` plans a record's run again from the record's own fields (refused if the installed agent's preset no longer gives the recorded config): give another `--results` directory to train it afresh and compare. `--reproduce RECORD` trains the same settings and seed with the installed agent and records the run beside the record, in the same results directory, under its own key (the record's key and the installed agent's version hashed in) with a `reproduces` field naming the record and the agent version that made it: the site's benchmark pages compare the two (return curves, final evaluation), and the summaries over seeds leave a reproduction out. `--dry-run` checks everything, lists the runs with their keys, whether each is recorded and the command its record names, and trains nothing.

    A DDPG run also checkpoints its whole state (weights, Adam moments, replay buffer, generators) every `--checkpoint-every` env steps under `<results>/.partial/`: a run killed half-way resumes from there and writes the same record an uninterrupted run would (a checkpoint names the agent version that wrote it: another version trains the run afresh).

    `--config` reads a sweep file of \[\[sweep]] tables instead of the options (values in TOML's own types: `alpha = 0.1`, `hidden = [400, 300]`; a list in `grid` sweeps it); `benchmarks/reference.toml` is the sweep behind the site's tables. Its \[\[target]] tables (ignored here) say what the reference benchmark must show; `mjinspect bench status` and the site's benchmark page check each against the records as met, missed or pending. Examples: the paper's tabular experiment, `mjinspect bench --algo qlearning --preset paper --grid alpha=0.01,0.05,0.1,0.5,1 --seeds 0,1,2`; the reference sweep, `mjinspect bench --config benchmarks/reference.toml`.

    Where the paper is unclear, the presets decide (each record notes its preset's reasoning). The tabular ε schedule: the paper prints ε ← log10((e^ε + 1)/25), which goes negative after one update (a garbled copy of a common tutorial schedule); ε stays at 0.99 for 25 episodes, then falls as 1 − log10((episode + 1)/25), reaching 0.1 near episode 199. Each action bucket acts at its centre (K = 2 on [−1, 1] gives ±0.5): bins at ±1 pay HalfCheetah's control cost 0.1·6 = 0.6 per step and cannot beat a random policy. Observation bounds: `paper` uses the observed min/max over 10k random steps clipped to ±25, as the paper does; `default` uses mean ± 2 std within that range. DDPG: the paper states γ = 0.4 and τ = 0.99; τ = 0.99 as a soft-update rate makes the target networks copies of the online ones and γ = 0.4 is a 1.7-step horizon, so `paper` reads them as swapped conventions: γ = 0.99 and τ = 0.01 (the fraction of the target kept is 0.99). `paper_literal` runs the printed values exactly; `paper_deep` is the [32, 64, 32, 16] network with dropout and a tanh output. `default` is rl-baselines3-zoo's MuJoCo DDPG setting (`hyperparams/ddpg.yml`, with stable-baselines3's defaults): [400, 300], lr 1e-3, batch 256, τ = 0.005, γ = 0.99, Gaussian σ = 0.1, 10k random steps first.

    On a Ray cluster (`pip install -e ".\[ray]"`; `ray start --head` on one machine, `ray start --address HEAD:6379` on the others, each with mjinspect installed; Ray ≥ 2.61 authenticates every cluster with a token: `ray get-auth-token --generate` on the head, then the same token on every node and on the driver, in `~/.ray/auth_token` or `RAY_AUTH_TOKEN`), add `--backend ray --address HEAD:6379` (without `--address` a local Ray instance is started for the sweep). Each chunk of the sweep (a lockstep group of tabular runs, or one DDPG run) is a Ray task; its records come back to the driver, which writes each once into the same results layout as a local sweep. A worker that dies mid-task is retried by Ray; finished runs are skipped on resume exactly as locally.
    """  # noqa: E501
    if ctx.invoked_subcommand is not None:
        return
    with bench_errors():
        console = Console(stderr=False)
        bench.check_execution(jobs=jobs, lockstep=lockstep, backend=backend, address=address)
        given = any([config, algo, env, episodes, steps, kw, set_, grid, only, seeds != "0"])
        given = given or preset != "default"
        calls, checked, keys, command, rerun, results = _chosen_runs(
            rerun, reproduce, given, results=results, config=config, only=only or [], algo=algo,
            env=env, kw=kw or [], preset=preset, seeds=seeds, episodes=episodes, steps=steps,
            sets=set_ or [], grid=grid or [],
        )  # fmt: skip
        _plan_and_train(
            console, calls, checked, keys, command, rerun, results, dry_run=dry_run,
            backend=backend, address=address, jobs=jobs, lockstep=lockstep,
            checkpoint_every=checkpoint_every,
        )  # fmt: skip


def _plan_and_train(
    console: Console,
    calls: list[dict[str, Any]],
    checked: list[dict[str, Any]] | None,
    keys: list[str],
    command: bench.Command,
    rerun: list[Path] | None,
    results: Path,
    *,
    dry_run: bool,
    **execution: Any,
) -> None:
    """Every sweep of ``calls`` checked before any trains (a typo in the last one costs
    nothing), then listed (``dry_run``) or trained with ``execution`` (backend, address, jobs,
    lockstep, checkpoint_every)."""
    import_registering(*dict.fromkeys(c["env_id"] for c in calls if c.get("env_id")))
    # every sweep is checked before any trains: a typo in the last one costs nothing
    runs = [
        bench.plan_sweep(**call, results_dir=results, check=False)
        for call in (calls if checked is None else checked)
    ]
    check_plans(runs, command, rerun=rerun or [], keys=keys)  # before any env is made
    plans = [bench.plan_sweep(**call, results_dir=results) for call in calls]
    if dry_run:
        console.print(dry_run_table(plans, command, results), soft_wrap=True)
        return
    train_plans(console, plans, results, command, **execution)


def _chosen_runs(
    rerun: list[Path] | None,
    reproduce: list[Path] | None,
    given: bool,
    *,
    results: Path,
    config: Path | None,
    **sweep: Any,
) -> tuple[
    list[dict[str, Any]],
    list[dict[str, Any]] | None,
    list[str],
    bench.Command,
    list[Path] | None,
    Path,
]:
    """What `run` trains: the sweep calls (``checked``: the calls whose plans are checked, when
    they are not the calls themselves), the record keys they must plan, the command their records
    name, the records they rerun and the results directory — from ``--rerun``, ``--reproduce``
    or the sweep options (``given``: whether any sweep option was given)."""
    keys: list[str] = []
    if rerun and reproduce:
        raise UserError("give --rerun or --reproduce, not both")
    checked: list[dict[str, Any]] | None = None
    if rerun:
        calls, keys = rerun_calls(rerun, sweep_options_given=given)
        command: bench.Command = bench.single_run(results)
    elif reproduce:
        checked, keys, calls = reproduce_calls(reproduce, sweep_options_given=given)
        rerun = reproduce  # each must plan its record's run before it is made a reproduction
        command = bench.recorded_command(sys.argv, config=None, results=results)
    else:
        calls, results = sweep_calls(config=config, results=results, **sweep)
        command = bench.recorded_command(sys.argv, config=config, results=results)
    return calls, checked, keys, command, rerun, results


@app.command("report")
def report(
    results: Annotated[Path, typer.Option("--results", help="Directory of run records.")] = Path(
        "results"
    ),
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Output directory (default: <results>/report)."),
    ] = None,
) -> None:
    """Write Markdown tables and learning-curve plots of every recorded run.

    The tables give mean ± std over seeds; the curves (matplotlib) the mean over seeds with a band of ± one std.
    """  # noqa: E501
    with bench_errors(out_option="--out"):
        files = bench.write_report(results, out)
    print(files.markdown)
    for path in files.images:
        print(path)


VERDICT_COLOUR = {Verdict.MET: "green", Verdict.MISSED: "red", Verdict.PENDING: "yellow"}


def progress_table(title: str, progress: list[Any]) -> Table:
    """Runs recorded per sweep (`mjinspect.bench.status.SweepProgress`), core time, time left."""
    from mjinspect.bench.status import core_time

    table = Table(title=title, show_lines=True)
    for col in ("sweep", "what", "recorded", "core time", "left (estimated)"):
        table.add_column(
            col,
            justify="right" if col.startswith(("recorded", "core")) else "left",
            no_wrap=col == "sweep",  # a sweep's name is what `--only` takes: never cut
        )
    for p in progress:
        done = "green" if p.recorded == p.planned else "yellow"
        table.add_row(
            p.name,
            p.what,
            f"[{done}]{p.recorded} of {p.planned}[/]",
            core_time(p.recorded_wall_s),
            p.left_text,
        )
    return table


def in_progress_table(
    progress: list[Any], partial: dict[str, bench.Interrupted], running: dict[str, str]
) -> Table:
    """Runs training now or interrupted with a checkpoint: which sweep, how far, since when."""
    todo = {r.key: (p.name, r) for p in progress for r in p.todo}
    t = Table(
        title="runs in progress: training now, or interrupted (a rerun of their sweep "
        "resumes from the checkpoint)",
        show_lines=True,
    )
    # Four columns fit an 80-column terminal; the run is told one fact per line.
    t.add_column("sweep", overflow="fold")
    t.add_column("run", no_wrap=True, overflow="fold")
    t.add_column("state", overflow="fold")
    t.add_column("checkpoint", overflow="fold")
    for key in sorted(partial.keys() | running.keys()):
        name, run = todo.get(key, ("not in this file", None))
        what = ["-"]
        if run is not None:
            what = run_lines(run.env_id, run.env_kwargs, run.algo, run.preset, run.overrides)
            what.append(f"seed {run.seed}")
        state = f"training now ({running[key]})" if key in running else "interrupted"
        saved = "none yet"
        it = partial.get(key)
        if it is not None:
            lines = []
            if it.env_steps is not None:
                of = run.budget.steps if run is not None else None
                lines.append(f"{it.env_steps:,}{f' of {of:,}' if of else ''} steps")
            if it.elapsed_s is not None:
                lines.append(f"{it.elapsed_s / 60:.0f} min trained")
            stamp = datetime.fromtimestamp(it.saved).strftime("%Y-%m-%d %H:%M")
            lines.append(f"saved {stamp}")
            saved = "\n".join(lines)
        t.add_row(name, "\n".join([*what, f"key {key}"]), state, saved)
    return t


@app.command("status")
def status(
    config: Annotated[
        Path, typer.Option("--config", help="The sweep file whose sweeps and targets to check.")
    ] = Path("benchmarks/reference.toml"),
    results: Annotated[
        Path | None,
        typer.Option("--results", help="Directory of run records (default: the file's own)."),
    ] = None,
) -> None:
    r"""How far a sweep file has got.

    Runs recorded per sweep with the core time they took and an estimate of the core time left (from the recorded runs of the same task, else roughly from the sweep's other tasks, less what a run's checkpoint already trained); runs in progress: training now (by which process), or interrupted with a checkpoint to resume from (which run, how many env steps and minutes of training it holds); and the file's \[\[target]] tables checked against the records: met, missed or pending.
    """  # noqa: E501
    from mjinspect.bench.external import load_external
    from mjinspect.bench.judge import judge, load_targets
    from mjinspect.bench.status import sweep_progress
    from mjinspect.bench.sweeps import load_sweeps
    from mjinspect.render.judgement import measured_text

    console = Console(highlight=False)
    with bench_errors():
        where = load_sweeps(config).results_dir(results)
        progress = sweep_progress(config, where)
        targets = load_targets(config)
        records = bench.load_records(where) if where.is_dir() else []
        external = load_external(where)
    console.print(progress_table(f"{config}: runs recorded in {where}", progress))
    partial = {it.key: it for it in bench.interrupted_runs(where)}
    running = bench.training_now(where)
    if partial or running:
        console.print(in_progress_table(progress, partial, running))
    if targets:
        t = Table(title="targets")
        for col in ("target", "status", "what the records show"):
            t.add_column(col, overflow="fold")
        for target in targets:
            j = judge(target, records, external)
            colour = VERDICT_COLOUR[j.verdict]
            t.add_row(target.name, f"[{colour}]{j.verdict}[/]", measured_text(j))
        console.print(t)


__all__ = [
    "RichProgress",
    "app",
    "dry_run_table",
    "rerun_calls",
    "run_lines",
    "summary_table",
    "sweep_calls",
]
