"""Benchmark sweeps of the reference agents: plan, train, resume, record, summarize, report.

The modules, each one concept:

- `plan`: a sweep checked before any training (`plan_sweep` → `SweepPlan` of `RunSpec`).
- `envs`: a run's env as its agent takes it (Dict observations flattened, camera images
  refused) and its family's success rule.
- `execute`: training a plan in chunks in local processes, with locks and checkpoints, writing one
  `RunRecord` per run; `ray`: the same chunks as tasks on a Ray cluster; `backends`: which of the
  two trains a sweep (`execute`, the function).
- `record`: the typed run record, its JSON file and its schema; `rerun`: the command a record
  names, which reruns it from a checkout of the repository (no path of the recording machine).
- `summary`: mean ± std over the seeds of one setting.
- `report`: ``mjinspect bench report``'s Markdown and learning curves.
- `sweeps`: TOML sweep files; `status`: how far one has got.
- `evals`, `judge`, `published`, `external`: the reference benchmark judged from the records.

Errors are `BenchError`s (`errors`) that name settings; the CLI names its flags.
"""

from __future__ import annotations

from mjinspect.bench.backends import BACKENDS, Backend, check_execution, execute
from mjinspect.bench.envs import PreparedEnv, make_env, prepare_env
from mjinspect.bench.errors import BenchError
from mjinspect.bench.execute import (
    Chunk,
    Drift,
    Interrupted,
    Progress,
    build_record,
    checkpoint_path,
    interrupted_runs,
    lock_path,
    make_chunks,
    run_sweep,
    train_chunk,
    training_now,
    version_drift,
)
from mjinspect.bench.plan import (
    DEFAULT_ENV,
    RunSpec,
    SweepPlan,
    coerce_setting,
    plan_sweep,
    settable_hints,
    type_name,
)
from mjinspect.bench.record import (
    PARTIAL_DIR,
    RECORD_SCHEMA,
    Reproduction,
    RunRecord,
    load_record_files,
    load_records,
    read_record,
    setting_label,
    write_record,
)
from mjinspect.bench.report import ReportFiles, write_report
from mjinspect.bench.rerun import (
    Command,
    SingleRun,
    check_command,
    check_same_run,
    command_text,
    machine_paths,
    recorded_command,
    rerun_args,
    run_command,
    single_run,
)
from mjinspect.bench.summary import (
    FINAL_FRACTION,
    GroupSummary,
    Stat,
    curve_set,
    final_eval_return,
    final_success_rate,
    final_train_return,
    setting_key,
    summarize,
)

__all__ = [
    "BACKENDS",
    "DEFAULT_ENV",
    "FINAL_FRACTION",
    "PARTIAL_DIR",
    "RECORD_SCHEMA",
    "Backend",
    "BenchError",
    "Chunk",
    "Command",
    "Drift",
    "GroupSummary",
    "Interrupted",
    "Progress",
    "ReportFiles",
    "Reproduction",
    "RunRecord",
    "RunSpec",
    "SingleRun",
    "Stat",
    "SweepPlan",
    "build_record",
    "check_command",
    "check_execution",
    "check_same_run",
    "command_text",
    "checkpoint_path",
    "coerce_setting",
    "curve_set",
    "execute",
    "final_eval_return",
    "final_success_rate",
    "final_train_return",
    "interrupted_runs",
    "load_record_files",
    "load_records",
    "lock_path",
    "machine_paths",
    "make_chunks",
    "make_env",
    "prepare_env",
    "PreparedEnv",
    "plan_sweep",
    "read_record",
    "recorded_command",
    "rerun_args",
    "run_command",
    "run_sweep",
    "settable_hints",
    "setting_key",
    "setting_label",
    "single_run",
    "summarize",
    "train_chunk",
    "training_now",
    "type_name",
    "version_drift",
    "write_record",
    "write_report",
]
