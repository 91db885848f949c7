"""The documentation site: project layout, escaping, incremental rebuilds, --check, comparisons.

One small site (InvertedPendulum-v5, its v4 family page, and an MJCF file whose names are markup)
is built once per module with real pictures and real (tiny) benchmark records; the tests read it.
"""

from __future__ import annotations

import html.parser
import importlib.util
import io
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import mjinspect
from mjinspect import site
from mjinspect.cli.site import app
from mjinspect.digest import source_closure
from mjinspect.introspect.versions import versions
from mjinspect.site import claims

# Names that are HTML, Markdown emphasis, table pipes and links: they must render as text.
EVIL_XML = """
<mujoco model="&lt;script&gt;alert('model')&lt;/script&gt;">
  <worldbody>
    <light pos="0 0 3"/>
    <camera name="&lt;b&gt;cam&lt;/b&gt;|*x*" pos="0 -2 1" xyaxes="1 0 0 0 0.5 1"/>
    <geom name="floor" type="plane" size="0 0 0.1" rgba=".8 .8 .8 1"/>
    <geom name="ghost" type="box" size=".1 .1 .1" rgba="1 0 0 0" pos="0 0 2"/>
    <geom name="collider" type="sphere" size=".05" group="3" pos="0 0 1"/>
    <body name="&lt;script&gt;alert(1)&lt;/script&gt;" pos="0 0 0.5">
      <joint name="*bold*|pipe" type="hinge" axis="0 1 0"/>
      <geom name="[link](javascript:alert(2))" type="capsule" size=".05 .2" rgba="0 .5 1 1"/>
      <body name="b|2" pos="0 0 .4">
        <joint name="&lt;img src=x onerror=alert(3)&gt;" type="slide" range="-0.1 0.1"/>
        <geom type="box" size=".1 .05 .05"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="`tick`|motor" joint="*bold*|pipe" gear="10" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""
EVIL_NAMES = ("<script>alert(1)</script>", "*bold*|pipe", "<img src=x onerror=alert(3)>")
ENV = "InvertedPendulum-v5"


def _records(results: Path) -> list[dict]:
    from mjinspect import bench

    plan = bench.plan_sweep(
        algo="qlearning",
        env_id=ENV,
        episodes=3,
        seeds=(0, 1),
        overrides={"stats_steps": 300, "eval_episodes": 1},
        results_dir=results,
    )
    # the records' JSON, as their files hold it
    return [r.to_json() for r in bench.run_sweep(plan, command="test")]


# The sweep of `_records` (plus a seed not run) and a target it meets, for the benchmark page.
SWEEPS = """
[[sweep]]
name = "tiny"
algo = "qlearning"
env = "InvertedPendulum-v5"
seeds = [0, 1, 2]
episodes = 3
set = { stats_steps = 300, eval_episodes = 1 }

[[target]]
name = "every seed's greedy policy scores at least 1"
env = "InvertedPendulum-v5"
algo = "qlearning"
measure = "reaches"
at_least = 1
seeds = 2
set = { stats_steps = 300, eval_episodes = 1 }
"""

# Another library's run of the same task, algorithm and preset (as `bench_ddpg.py sb3-run` writes).
EXTERNAL = {
    "schema": "mjinspect-external-run/1",
    "library": "otherlib",
    "algo": "qlearning",
    "env_id": ENV,
    "preset": "default",
    "seed": 0,
    "env_steps": 40000,
    "settings": {"alpha": 0.1},
    "command": "python other.py",
    "versions": {"otherlib": "9.9"},
    "evaluations": [
        {"env_steps": 20000, "returns": [11.0, 13.0], "lengths": [1, 1], "wall_time_s": 31.5},
        {"env_steps": 40000, "returns": [17.0], "lengths": [1], "wall_time_s": 64.25},
    ],
    "timing": {"wall_time_s": 70.0, "env_steps_per_s": 571.0, "finished_at": "2026-01-01"},
}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("site")
    evil = root / "evil.xml"
    evil.write_text(EVIL_XML)
    results = root / "results"
    records = _records(results)
    (results / "external").mkdir()
    (results / "external" / "otherlib.json").write_text(json.dumps(EXTERNAL))
    sweeps = root / "sweeps.toml"
    sweeps.write_text(SWEEPS)
    out = root / "site"
    first = site.build_site([ENV, str(evil)], out=out, results=results, sweeps=sweeps)
    second = site.build_site([ENV, str(evil)], out=out, results=results, sweeps=sweeps)
    return {
        "out": out,
        "evil": evil,
        "results": results,
        "sweeps": sweeps,
        "records": records,
        "first": first,
        "second": second,
    }


def _page(built, target: str) -> str:
    return (built["out"] / "docs" / "tasks" / f"{site.task_for(target).slug}.md").read_text()


# --------------------------------------------------------------------------- layout


def test_project_layout(built):
    out = built["out"]
    for rel in (
        "mkdocs.yml",
        "manifest.json",
        ".gitignore",
        "docs/index.md",
        "docs/tasks/InvertedPendulum-v5.md",
        "docs/versions/index.md",
        "docs/versions/InvertedPendulum.md",
        "docs/benchmarks.md",
        "docs/paper.md",
        "docs/faq.md",
        "docs/about.md",
        "docs/assets/mjinspect/model-viewer.min.js",
        "docs/assets/mjinspect/LICENSE-model-viewer.txt",
    ):
        assert (out / rel).is_file(), rel
    manifest = json.loads((out / "manifest.json").read_text())
    pictures = manifest["tasks"]["InvertedPendulum-v5"]["pictures"]
    for rel in pictures["files"]:
        assert (out / "docs" / rel).stat().st_size > 0, rel
    # free camera + thumbnail + animation + GLB; InvertedPendulum has no camera of its own
    assert len(pictures["files"]) == 4
    assert len(pictures["inputs"]) == 64
    config = (out / "mkdocs.yml").read_text()
    assert "name: material" in config and "- search" in config
    assert '"tasks/InvertedPendulum-v5.md"' in config
    # nothing loads from a CDN: the viewer is bundled and web fonts are off
    assert "font: false" in config
    page = _page(built, ENV)
    assert "http://" not in page.split("## Options")[0].replace("https://", "")


def test_pictures_are_real_images(built):
    from PIL import Image

    docs = built["out"] / "docs"
    base = docs / "assets" / "tasks" / "InvertedPendulum-v5"
    still = np.asarray(Image.open(base / "free.webp"))
    assert still.shape == (360, 480, 3)
    assert still.std() > 5  # not a blank frame
    anim = Image.open(base / "rollout.webp")
    assert anim.is_animated and anim.n_frames == 60
    frames = []
    for i in range(0, 60, 5):
        anim.seek(i)
        frames.append(np.asarray(anim.convert("RGB"), dtype=float))
    moved = max((np.abs(f - frames[0]).max(axis=2) > 40).sum() for f in frames)
    assert moved > 200  # pixels that changed a lot: the pole swung


def test_task_page_has_every_section(built):
    page = _page(built, ENV)
    for heading in (
        "## Description",
        "## Make it",
        "## Arguments",
        "## Pictures",
        "## 3D view",
        "## Body tree",
        "## Joints",
        "## Actuators (in ctrl order)",
        "## Observation layout (4 indices)",
        "## Action layout (1 indices)",
        "## Reward",
        "### Termination and reset",
        "### Source of the observation and reward code",
        "## Rollout statistics",
        "## Benchmarks",
    ):
        assert heading in page, heading
    assert "<model-viewer" in page and "model.glb" in page
    assert "def _get_obs(self)" in page
    assert "**verified**" in page
    assert '```python\nimport gymnasium as gym\nenv = gym.make("InvertedPendulum-v5")\n```' in page
    assert "(gymnasium 1.4.0), its *Description* section." in page


def test_mkdocs_build_strict(built, tmp_path):
    out = built["out"]
    dest = tmp_path / "html"
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", str(out / "mkdocs.yml")]
        + ["-d", str(dest)],
        capture_output=True,
        text=True,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"},
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert (dest / "tasks" / "InvertedPendulum-v5.html").is_file()
    _check_evil_html(dest / "tasks" / f"{site.task_for(str(built['evil'])).slug}.html")


@pytest.mark.skipif(
    shutil.which("zensical") is None and importlib.util.find_spec("zensical") is None,
    reason="zensical is not installed (pip install zensical)",
)
def test_zensical_builds_the_same_project(built, tmp_path):
    project = tmp_path / "project"
    shutil.copytree(built["out"], project, ignore=shutil.ignore_patterns(".cache", "_build"))
    result = subprocess.run(
        [shutil.which("zensical") or "zensical", "build", "--strict", "--clean"],
        cwd=project,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    evil = project / "_build" / "tasks" / f"{site.task_for(str(built['evil'])).slug}.html"
    _check_evil_html(evil)


# --------------------------------------------------------------------------- escaping


class _Html(html.parser.HTMLParser):
    """Script elements' sources and bodies, and the cells of every table row."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.scripts: list[tuple[dict, str]] = []
        self.handlers: list[str] = []
        self.tables: list[list[list[str]]] = []
        self._script: dict | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.handlers += [k for k in attrs if k.startswith("on")]
        if tag == "script":
            self._script = attrs
            self.scripts.append((attrs, ""))
        elif tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "script":
            self._script = None
        elif tag in ("td", "th") and self._cell is not None and self.tables:
            self.tables[-1][-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._script is not None:
            attrs, body = self.scripts[-1]
            self.scripts[-1] = (attrs, body + data)
        if self._cell is not None:
            self._cell.append(data)


def _check_evil_html(path: Path) -> None:
    text = path.read_text()
    parsed = _Html()
    parsed.feed(text)
    # No script element or event handler comes from the model: every script is the theme's
    # or the bundled viewer, and none mentions the names.
    for attrs, body in parsed.scripts:
        assert "alert" not in body, body[:200]
        assert attrs.get("src") is None or "alert" not in attrs["src"]
    assert not parsed.handlers
    assert "<script>alert" not in text and "<img src=x" not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    # The joint table kept its shape: two joints, 15 cells each, names shown literally.
    joints = next(t for t in parsed.tables if t and t[0][:2] == ["id", "joint"])
    assert len(joints) == 3 and all(len(row) == 15 for row in joints)
    assert [row[1] for row in joints[1:]] == ["*bold*|pipe", "<img src=x onerror=alert(3)>"]
    assert joints[1][3] == "<script>alert(1)</script>"


def test_evil_names_are_escaped_in_markdown(built):
    page = _page(built, str(built["evil"]))
    for name in EVIL_NAMES:
        assert name not in page
    assert "\\*bold\\*\\|pipe" in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    # the camera name appears inside raw HTML (a caption), HTML-escaped
    assert "<code>&lt;b&gt;cam&lt;/b&gt;|*x*</code>" in page


# --------------------------------------------------------------------------- rebuilds, --check


def test_rebuild_with_nothing_changed_does_nothing(built):
    first, second = built["first"], built["second"]
    assert first.described == 3  # the two targets and InvertedPendulum-v4 for the family page
    assert first.rendered == 2
    assert (second.described, second.rendered, second.written) == (0, 0, ())


_IMPORTS_OF_DESCRIBE = """
import pathlib, sys
import mjinspect
from mjinspect.introspect.describe import describe_loaded
from mjinspect.introspect.targets import load
for target in ("InvertedPendulum-v5", sys.argv[1]):
    loaded = load(target, {})
    describe_loaded(loaded, steps=20)
    loaded.close()
root = pathlib.Path(mjinspect.__file__).resolve().parent
for name, module in sorted(sys.modules.items()):
    if name.split(".")[0] == "mjinspect" and getattr(module, "__file__", None):
        print(pathlib.Path(module.__file__).resolve().relative_to(root).as_posix())
"""


def test_the_report_cache_key_hashes_the_source_of_what_describe_imports(tmp_path):
    # A module describe uses but the key leaves out would let a stale report be reused; a module
    # it does not use (the benchmark layer) would throw every cached report away when it changes.
    model = tmp_path / "arm.xml"
    model.write_text(
        "<mujoco><worldbody><body><joint name='j' type='hinge'/><geom size='.1'/></body>"
        "</worldbody><actuator><motor joint='j'/></actuator></mujoco>"
    )
    out = subprocess.run(
        [sys.executable, "-c", _IMPORTS_OF_DESCRIBE, str(model)],
        check=True, capture_output=True, text=True,
    ).stdout.split()  # fmt: skip
    # __init__.py holds the lazy public API and __version__ (hashed through versions()) only
    assert "__init__.py" in out
    root = Path(mjinspect.__file__).resolve().parent
    hashed = {p.relative_to(root).as_posix() for p in source_closure(["mjinspect.introspect"]).values()}
    assert set(out) - {"__init__.py"} <= hashed
    # and what is hashed is the introspection package and the few leaf modules it imports
    assert {"introspect/describe.py", "introspect/report.py", "errors.py"} <= hashed
    assert not {h for h in hashed if not h.startswith("introspect/")} - {
        "errors.py", "atomic.py", "digest.py", "cache.py"
    }


def test_check_passes_then_fails_on_a_stale_page(built, tmp_path):
    copy = tmp_path / "site"
    shutil.copytree(built["out"], copy)
    targets = [ENV, str(built["evil"])]
    ok = site.check_site(targets, out=copy, results=built["results"], sweeps=built["sweeps"])
    assert ok.ok, (ok.stale, ok.missing, ok.extra)

    # A measured value (env steps/s) may differ: the check masks it.
    page = copy / "docs" / "tasks" / "InvertedPendulum-v5.md"
    text = page.read_text()
    measured = site.mask_measured(text)
    assert measured != text and "<measured>" in measured
    changed = text.replace('title="measured while building">', 'title="measured while building">9')
    page.write_text(changed)
    assert site.check_site(targets, out=copy, results=built["results"], sweeps=built["sweeps"]).ok

    # A real difference is caught, and so are missing and extra pages.
    page.write_text(text.replace("| slider |", "| slide_r |", 1))
    (copy / "docs" / "tasks" / "Old-v5.md").write_text("# old\n")
    (copy / "docs" / "faq.md").unlink()
    result = site.check_site(targets, out=copy, results=built["results"], sweeps=built["sweeps"])
    assert not result.ok
    assert result.stale == ("docs/tasks/InvertedPendulum-v5.md",)
    assert result.missing == ("docs/faq.md",)
    assert result.extra == ("docs/tasks/Old-v5.md",)


def test_check_notices_new_run_records(built, tmp_path):
    copy = tmp_path / "site"
    shutil.copytree(built["out"], copy)
    results = tmp_path / "results"
    shutil.copytree(built["results"], results)
    rec = json.loads(next(results.rglob("*.json")).read_text())
    rec["seed"], rec["key"] = 7, "0" * 16
    (results / "InvertedPendulum-v5" / "qlearning" / ("0" * 16 + ".json")).write_text(
        json.dumps(rec)
    )
    result = site.check_site(
        [ENV, str(built["evil"])], out=copy, results=results, sweeps=built["sweeps"]
    )
    assert "docs/tasks/InvertedPendulum-v5.md" in result.stale
    assert "docs/benchmarks.md" in result.stale


def test_removed_target_pages_are_deleted(built, tmp_path):
    copy = tmp_path / "site"
    shutil.copytree(built["out"], copy)
    result = site.build_site([ENV], out=copy, results=built["results"], versions=False)
    evil_page = f"docs/tasks/{site.task_for(str(built['evil'])).slug}.md"
    assert evil_page in result.removed and not (copy / evil_page).exists()
    assert "docs/versions/InvertedPendulum.md" in result.removed
    assert result.described == 0 and result.rendered == 0


# --------------------------------------------------------------------------- benchmarks


def _stat_cells(values: list[float]) -> str:
    """``mean | sd``: the two table cells of a mean and sample standard deviation over seeds."""
    from mjinspect.render import fmt

    return f"{fmt.num(float(np.mean(values)))} | {fmt.num(float(np.std(values, ddof=1)))}"


def test_task_page_shows_recorded_runs(built):
    records = built["records"]
    finals = []
    for rec in records:
        returns = rec["episodes"]["returns"]
        n = max(1, math.ceil(0.1 * len(returns)))
        finals.append(float(np.mean(returns[-n:])))
    evals = [float(np.mean(rec["evaluations"][-1]["returns"])) for rec in records]
    page = (built["out"] / "docs" / "benchmarks.md").read_text()
    row = next(line for line in page.splitlines() if line.startswith(f"| [{ENV}]"))
    # one value per cell: the evaluation return first, each mean beside its sd
    assert row.endswith(
        f"| qlearning | default stats\\_steps=300 eval\\_episodes=1 | - | 3 episodes | 2 | "
        f"{_stat_cells(evals)} | "
        f"{_stat_cells(finals)} |"
    )
    assert "| final evaluation return | ± sd | final training return | ± sd |" in page
    assert "*Final evaluation return*: the mean over seeds of each run's last evaluation" in page
    page = _page(built, ENV)
    bench = page.split("## Benchmarks", 1)[1]
    assert "From 2 recorded runs" in bench
    # the results only: evaluation ± sd, then the wall time and a link to the task's records
    row = next(line for line in bench.splitlines() if line.startswith("| qlearning |"))
    assert f"| 2 | 3 episodes | {_stat_cells(evals)} | " in row
    assert row.endswith(f" | [2 runs](../records.md#runs-{ENV}) |")
    table = bench.split("### ", 1)[0]
    assert _stat_cells(finals) not in table and "mujoco " not in table
    records = (built["out"] / "docs" / "records.md").read_text().split(f"{{ #runs-{ENV} }}")[1]
    assert f"| {_stat_cells(finals)} |" in records and "mujoco " in records
    curve = next(p for p in (built["out"] / "docs" / "assets" / "bench").glob("*qlearning*.png"))
    assert f"(../assets/bench/{curve.name})" in bench
    # the file target has no runs, and says why
    assert "No recorded runs" in _page(built, str(built["evil"]))


def test_records_page_links_every_record_as_published_json(built):
    docs = built["out"] / "docs"
    page = (docs / "records.md").read_text()
    results = built["results"]
    for rec in built["records"]:
        rel = f"{ENV}/qlearning/{rec['key']}.json"
        assert f"[{rec['key']}.json](assets/records/{rel})" in page
        assert (docs / "assets" / "records" / rel).read_bytes() == (results / rel).read_bytes()
        assert f"| {rec['seed']} | 3 episodes |" in page
    assert "| otherlib | qlearning | default | 0 | 40000 |" in page
    assert "[otherlib.json](assets/records/external/otherlib.json)" in page
    assert "Run records: records.md" in (built["out"] / "mkdocs.yml").read_text()


def test_benchmark_page_checks_the_sweeps_and_targets(built):
    page = (built["out"] / "docs" / "benchmarks.md").read_text()
    assert f"[`{built['sweeps'].as_posix()}`](assets/sweeps/sweeps.toml)" in page
    assert (built["out"] / "docs" / "assets" / "sweeps" / "sweeps.toml").read_text() == SWEEPS
    row = next(line for line in page.splitlines() if line.startswith("| tiny |"))
    assert "| 2 of 3 |" in row  # two seeds recorded, three planned
    assert row.endswith(" core-min (1 from the same task) |")  # the seed left, estimated
    row = next(line for line in page.splitlines() if line.startswith("| every seed"))
    assert "| **met** |" in row and "2 of 2 seeds reach 1" in row
    task = _page(built, ENV).split("### Reference targets", 1)[1]
    assert f"| {row.split('|', 2)[1].strip()} | **met** |" in task  # the same row on the task page
    runs = (built["out"] / "docs" / "records.md").read_text().split(f"{{ #runs-{ENV} }}")[1]
    # which sweep reruns them, and that it plans a third seed of the same setting
    assert "| sweep `tiny` plans 3 runs of this setting: 2 recorded, 1 to run |" in runs
    assert "sweep `tiny`" not in _page(built, ENV).split("## Benchmarks", 1)[1]
    # the command that recorded both runs, and the sweep that plans the same two runs
    # (each word of a command held on one line: it breaks between words only)
    assert '| <code><span class="mji-nobr">test</span></code> | 2 | tiny (2) |' in page
    curve = next((built["out"] / "docs" / "assets" / "bench").glob("*qlearning*.png"))
    assert f'??? note "{ENV}"' in page and f"(assets/bench/{curve.name})" in page


def test_each_command_names_the_sweeps_that_plan_its_runs():
    from types import SimpleNamespace

    def entry(command, key):
        record = SimpleNamespace(command=command, key=key)
        return site.RecordEntry(record, "", "", None, None)

    listing = [entry("b", "k1"), entry("a", "k3"), entry("b", "k2")]
    progress = [
        SimpleNamespace(name="s1", done_keys=frozenset({"k1"})),
        SimpleNamespace(name="s2", done_keys=frozenset({"k1", "k2", "k9"})),
    ]
    assert site.command_rows(listing, progress) == (
        site.CommandRow("a", 1, ()),  # a one-off run no sweep plans
        site.CommandRow("b", 2, (("s1", 1), ("s2", 2))),
    )


def test_tabular_runs_are_compared_with_the_random_policy(built):
    import gymnasium as gym

    from mjinspect.introspect.rollout import random_policy_return, rollout_stats
    from mjinspect.render import fmt

    env = gym.make(ENV)
    stats = rollout_stats(env, steps=site.DESCRIBE_STEPS, seed=site.DESCRIBE_SEED)
    baseline = random_policy_return(stats)
    final_eval = float(
        np.mean([np.mean(r["evaluations"][-1]["returns"]) for r in built["records"]])
    )
    page = _page(built, ENV).split("### Tabular agents against a random policy", 1)[1]
    row = next(line for line in page.splitlines() if line.startswith(f"| {ENV} | qlearning"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[4] == fmt.num(final_eval)  # the evaluation return first
    assert cells[8:10] == [fmt.num(baseline.mean), fmt.num(baseline.std)]
    assert cells[10:12] == [str(len(stats.episode_returns)), str(site.DESCRIBE_STEPS)]
    assert cells[12] == ("yes" if final_eval > baseline.mean else "no")


def test_published_numbers_and_other_libraries_sit_beside_ours(built):
    page = _page(built, ENV)
    published = page.split("### Next to published numbers", 1)[1]
    assert "https://arxiv.org/abs/1802.09477" in published
    # the paper's row names the task it ran (v1), not ours
    assert "| InvertedPendulum-v1 | td3-table1 | Our DDPG | - | 1000000 steps |" in published
    assert "no recorded run of these algorithms yet" in published  # no DDPG run of this task
    side = page.split("### Side by side with other libraries", 1)[1]
    assert "**otherlib qlearning on InvertedPendulum-v5" in side
    # (11 + 13) / 2, one run: no std
    assert "| 20000 | - | - | 0 | - | 0 | 0 | 12 | - | 1 | 31.5 |" in side
    assert "| 40000 | - | - | 0 | - | 0 | 0 | 17 | - | 1 | 64.25 |" in side
    assert "No run of ours was trained at the same time as a otherlib run" in side  # no `beside`


def test_a_best_point_before_the_first_update_is_marked_as_the_untrained_actor(tmp_path):
    from mjinspect import bench

    results = tmp_path / "results"
    # learning_starts past the budget: no gradient step is taken, every evaluation is untrained
    plan = bench.plan_sweep(algo="ddpg", env_id=ENV, steps=300, results_dir=results,
                            overrides={"learning_starts": 1000, "batch_size": 16,
                                       "hidden": (8, 8), "eval_interval": 100,
                                       "eval_episodes": 1})  # fmt: skip
    bench.run_sweep(plan, command="test")
    out = tmp_path / "site"
    site.build_site([ENV], out=out, results=results, pictures=False, versions=False)
    page = (out / "docs" / "tasks" / f"{ENV}.md").read_text()
    published = page.split("### Next to published numbers", 1)[1]
    row = next(line for line in published.splitlines() if "mjinspect (recorded here)" in line)
    assert row.endswith("| yes | 1000 |")  # the untrained actor, and the first update's step
    assert "says nothing about learning" in published
    # updates from step 100 on, evaluations at 100, 200, 300: every point has had an update
    trained = tmp_path / "trained"
    plan = bench.plan_sweep(algo="ddpg", env_id=ENV, steps=300, results_dir=trained,
                            overrides={"learning_starts": 100, "batch_size": 16,
                                       "hidden": (8, 8), "eval_interval": 100,
                                       "eval_episodes": 1})  # fmt: skip
    bench.run_sweep(plan, command="test")
    site.build_site([ENV], out=out, results=trained, pictures=False, versions=False)
    page = (out / "docs" / "tasks" / f"{ENV}.md").read_text()
    row = next(line for line in page.splitlines() if "mjinspect (recorded here) | ddpg" in line)
    assert row.endswith("| no | - |") and "says nothing about learning" not in page


def test_pages_without_runs_say_so(tmp_path):
    out = tmp_path / "site"
    site.build_site([ENV], out=out, results=tmp_path / "no-results", pictures=False, versions=False)
    docs = out / "docs"
    assert "No recorded runs yet" in (docs / "benchmarks.md").read_text()
    assert (
        "No recorded runs of this task yet"
        in (docs / "tasks" / "InvertedPendulum-v5.md").read_text()
    )
    paper = (docs / "paper.md").read_text()
    # both cells of every α row, and both DDPG architectures
    assert paper.count(" no recorded run |") == 2 * 5 + 2
    # every finding of the paper is untested, and says how to record its runs
    assert f"0 supported, 0 not supported, {len(claims.SPECS)} not tested here" in paper
    assert "then rebuild the site" in paper.split("## Q-learning vs SARSA", 1)[0]
    assert "-1200" in paper and "-0.401" in paper  # the paper's own numbers, quoted
    assert "Pictures were not built" in (docs / "tasks" / "InvertedPendulum-v5.md").read_text()


# --------------------------------------------------------------------------- family pages


def test_family_page_compares_v4_and_v5(built):
    text = (built["out"] / "docs" / "versions" / "InvertedPendulum.md").read_text()
    assert "| observation | 4 | 4 |" in text
    # every one of the 4 observation rows reads the same field the same way in both versions
    assert "4 indices read the same thing the same way" in text
    assert "| xml\\_file |" in text or "| frame\\_skip |" in text  # v5's new kwargs


# --------------------------------------------------------------------------- GLB, pictures


def test_glb_export_skips_hidden_geoms_and_clips_planes(tmp_path):
    import mujoco
    import trimesh

    from mjinspect.render.glb import export_glb
    from mjinspect.render.images import framing

    model = mujoco.MjModel.from_xml_string(EVIL_XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    out = export_glb(model, data)
    assert out.exported == 3  # floor, capsule, box; not the ghost (alpha 0) or group-3 sphere
    assert out.skipped == {"group 3 hidden by default": 1, "transparent (alpha 0)": 1}
    scene = trimesh.load(io.BytesIO(out.data), file_type="glb")
    assert len(scene.geometry) == 3
    _, radius = framing(model, data)
    # The infinite floor became a square of 2 × 1.5 radii; glTF is Y-up, so it spans x and z.
    extent = scene.bounds[1] - scene.bounds[0]
    assert extent[0] == pytest.approx(3 * radius, rel=1e-6)
    # MuJoCo's z is glTF's y: from the floor (z 0) to the top of the box (z 0.9 + 0.05)
    assert scene.bounds[0][1] == pytest.approx(0.0, abs=1e-6)
    assert scene.bounds[1][1] == pytest.approx(0.95, abs=1e-6)


def test_stills_are_deterministic_and_frame_the_bodies():
    import mujoco

    from mjinspect.render.images import ImageSettings, framing, render_stills

    model = mujoco.MjModel.from_xml_string(EVIL_XML)
    data = mujoco.MjData(model)
    settings = ImageSettings(still_width=96, still_height=72)
    one = render_stills(model, data, settings)
    two = render_stills(model, data, settings)
    assert [s.key for s in one] == ["free", "camera-0"]
    assert one[1].title == "<b>cam</b>|*x*"
    assert all(np.array_equal(x.pixels, y.pixels) for x, y in zip(one, two, strict=True))
    centre, radius = framing(model, data)
    # the floor and the world's geoms are left out: the bodies span z 0.3 … 0.95
    assert 0.4 < centre[2] < 0.8 and radius < 1.0


# --------------------------------------------------------------------------- CLI


def test_cli_check_exit_codes(built, tmp_path):
    runner = CliRunner()
    copy = tmp_path / "site"
    shutil.copytree(built["out"], copy)
    args = ["build", "--check", "--envs", f"{ENV},{built['evil']}", "--out", str(copy)]
    args += ["--results", str(built["results"]), "--sweeps", str(built["sweeps"])]
    ok = runner.invoke(app, args)
    assert ok.exit_code == 0, ok.output
    assert "up to date" in ok.output
    (copy / "docs" / "index.md").write_text("stale\n")
    stale = runner.invoke(app, args)
    assert stale.exit_code == 1
    assert "differs:" in stale.stderr and "index.md" in stale.stderr
    assert "was built with" not in stale.stderr  # same versions: nothing to say about them
    manifest = json.loads((copy / "manifest.json").read_text())
    assert manifest["versions"] == versions()
    manifest["versions"]["mujoco"] = "0.0.1"
    (copy / "manifest.json").write_text(json.dumps(manifest))
    older = runner.invoke(app, args)
    assert older.exit_code == 1
    installed = versions()["mujoco"]
    assert f"was built with mujoco 0.0.1 (installed {installed})" in older.stderr
    assert "constraints.txt" in older.stderr


def test_cli_user_errors(tmp_path):
    runner = CliRunner()
    bad = runner.invoke(app, ["build", "--envs", "Antt-v5", "--out", str(tmp_path / "s")])
    assert bad.exit_code == 2
    assert (
        bad.stderr.startswith("error: unknown env id 'Antt-v5'") and "Traceback" not in bad.output
    )
    served = runner.invoke(app, ["serve", "--out", str(tmp_path / "nothing")])
    assert served.exit_code == 2 and "run `mjinspect site build" in served.stderr


# --------------------------------------------------------------------------- failures


def test_a_layout_that_fails_verification_is_left_out_and_said(tmp_path, monkeypatch):
    from mjinspect.errors import LayoutError
    from mjinspect.introspect import observation

    def refuse(*args, **kwargs):
        raise LayoutError("index 3 rebuilt with error 0.5")

    monkeypatch.setattr(observation, "observation_report", refuse)
    out = tmp_path / "site"
    site.build_site([ENV], out=out, results=tmp_path, pictures=False, versions=False, jobs=1)
    page = (out / "docs" / "tasks" / "InvertedPendulum-v5.md").read_text()
    assert '!!! failure "No observation layout"' in page
    assert "index 3 rebuilt with error 0.5" in page
    assert "## Observation layout" not in page
    assert "## Action layout (1 indices)" in page and "## Reward" in page


def test_a_rendering_failure_is_one_line(tmp_path, monkeypatch):
    from mjinspect.render import images

    def broken(*args, **kwargs):
        raise RuntimeError("gladLoadGL error")

    monkeypatch.setattr(images, "render_stills", broken)
    with pytest.raises(site.RenderError, match="--no-pictures") as err:
        site.build_site([ENV], out=tmp_path / "site", results=tmp_path, versions=False, jobs=1)
    assert "gladLoadGL error" in str(err.value) and "\n" not in str(err.value)


def test_a_build_on_a_busy_machine_says_its_speeds_are_low():
    assert site.busy_note(load=0.4, cores=2) is None
    note = site.busy_note(load=3.0, cores=2)
    assert note is not None and "load average 3.0 on 2 cores" in note and "steps/s" in note
    assert site.busy_note(load=1.0, cores=1) is not None


def test_reference_facts_give_the_pages_their_rows_in_task_order():
    from types import SimpleNamespace

    from mjinspect.site.benchmarks import ReferenceFacts

    def published(source, untrained=None):
        return SimpleNamespace(
            published=(SimpleNamespace(source=source),),
            ours=(SimpleNamespace(untrained_before=untrained),),
        )

    td3, other = ("td3",), ("other",)
    ref = ReferenceFacts(
        sweep_file=None,
        sweep_link=None,
        problem=None,
        progress=(),
        judged=(),
        vs_random={"A-v5": ("a1", "a2"), "B-v5": ("b1",)},
        published={"A-v5": published(td3), "B-v5": published(td3, 5000), "C-v5": published(other)},
        side={},
    )
    assert ref.random_rows(["B-v5", "A-v5", "Z-v5"]) == ("b1", "a1", "a2")
    view = ref.published_for(["C-v5", "A-v5"])
    assert view.tasks == (ref.published["C-v5"], ref.published["A-v5"])
    assert view.sources == (other, td3) and not view.untrained
    both = ref.published_for(["A-v5", "B-v5"])
    assert both.sources == (td3,) and both.untrained  # one source, named once
    assert ref.published_for(["Z-v5"]).tasks == ()
