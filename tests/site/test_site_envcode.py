"""The task pages' sections on the env's code (`mjinspect.site.envcode`): the quoted description,
the ``gym.make`` snippet (executed, in the venv where the family builds) and the arguments table,
rendered from committed reports."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import markdown
import pytest

from mjinspect.introspect.report import EnvReport, from_jsonable, to_jsonable
from mjinspect.render.markdown import render
from mjinspect.site.envcode import (
    QuoteLine,
    StoredCode,
    env_code,
    quote_lines,
    read_code,
    refresh_codes,
    stored_code,
)
from tests.conftest import package_specs

ROOT = Path(__file__).resolve().parents[2]
REPORTS = ROOT / "site" / "reports"
VENV33 = Path("/work/main/.venv-mujoco33/bin/python")


def _report(family: str, slug: str) -> EnvReport:
    return from_jsonable(EnvReport, json.loads((REPORTS / family / f"{slug}.json").read_text()))


def _stored(family: str, slug: str) -> StoredCode:
    return stored_code(_report(family, slug))


def _page(stored: StoredCode) -> str:
    return render("site/env_code.md.j2", code=stored, task=None, break_names=True)


@pytest.fixture(autouse=True, scope="module")
def _registered():
    """The ids of every installed package registered for this module (conftest puts the
    registry back after it)."""
    import gymnasium as gym

    for name in ("gymnasium_robotics", "shimmy", "metaworld"):
        gym.registry.update(package_specs(name) or {})


def _needs(module: str) -> None:
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{module} is not installed here")


# --------------------------------------------------------------------------- three real tasks


def test_ant_v5_quotes_its_description_and_lists_its_14_arguments():
    page = _page(_stored("gymnasium", "Ant-v5"))
    assert (
        "## Description\n\n"
        "> This environment is based on the one introduced by Schulman, Moritz, Levine, Jordan, "
        'and Abbeel in ["High-Dimensional Continuous Control Using Generalized Advantage '
        'Estimation"](https://arxiv.org/abs/1506.02438).\n'
    ) in page
    assert (
        '>\n> Note: Although the robot is called "Ant", it is actually 75cm tall and weighs '
        "910.88g, with the torso being 327.25g and each leg being 145.91g.\n>\n"
        "> — quoted from the docstring of `gymnasium.envs.mujoco.ant_v5.AntEnv` "
        "(gymnasium 1.4.0), its *Description* section.\n"
    ) in page
    assert '```python\nimport gymnasium as gym\nenv = gym.make("Ant-v5")\n```\n' in page
    rows = [ln for ln in page.splitlines() if ln.startswith("| <code>")]
    assert len(rows) == 14
    assert rows[4] == (
        "| <code>ctrl\\_<wbr>cost\\_<wbr>weight</code> | <code>0.5</code> | <code>0.5</code> "
        "| default | <code>float</code> |"
    )
    assert rows[7] == (
        "| <code>main\\_<wbr>body</code> | <code>1</code> | <code>1</code> | default "
        '| <code>int <span class="mji-nobr">\\|</span> str</code> |'
    )


def test_adroit_door_sparse_passes_its_registration_reward_type_over_the_default():
    page = _page(_stored("adroit", "AdroitHandDoorSparse-v1"))
    assert (
        "```python\nimport gymnasium as gym\nimport gymnasium_robotics\n\n"
        'gym.register_envs(gymnasium_robotics)\nenv = gym.make("AdroitHandDoorSparse-v1")\n```\n'
    ) in page
    assert (
        "| <code>reward\\_<wbr>type</code> | <code>'dense'</code> | <code>'sparse'</code> "
        "| registration | <code>str</code> |"
    ) in page
    assert (
        "> — quoted from the docstring of "
        "`gymnasium_robotics.envs.adroit_hand.adroit_door.AdroitHandDoorEnv` "
        "(gymnasium-robotics 1.4.2), its *Description* section.\n"
    ) in page


def test_a_dm_control_task_made_by_a_function_says_so_and_lists_the_functions_arguments():
    _needs("shimmy")
    page = _page(_stored("dm_control", "dm_control_cartpole-balance-v0"))
    assert (
        "No description is quoted here. The env is made by a function, not by an env class: "
        "it has no class docstring."
    ) in page
    # the atlas describes dm_control seeded (shimmy's reset(seed) never seeds the task): the
    # snippet makes the env the page describes
    assert (
        'gym.register_envs(shimmy)\nenv = gym.make("dm_control/cartpole-balance-v0", '
        "task_kwargs={'random': 0})\n"
    ) in page
    assert (
        "| <code>domain\\_<wbr>name</code> | required | <code>'cartpole'</code> | registration "
        "| <code>str</code> |"
    ) in page


def test_a_v4_page_quotes_the_v5_docstring_and_says_why():
    page = _page(_stored("gymnasium", "Ant-v4"))
    assert "`gymnasium.envs.mujoco.ant_v5.AntEnv` (gymnasium 1.4.0)" in page
    assert "has no docstring of its own" in page
    assert "<code>use\\_<wbr>contact\\_<wbr>forces</code> | <code>False</code>" in page


def test_fetch_arguments_leave_out_the_base_parameters_its_class_fixes():
    code = env_code(_report("fetch", "FetchPickAndPlace-v4"))
    names = [a.name for a in code.arguments]
    # MujocoFetchEnv's has_object, n_substeps … are passed by MujocoFetchPickAndPlaceEnv itself
    assert names == ["reward_type", "default_camera_config", "render_mode", "width", "height"]


def test_the_stored_code_reads_back_equal(tmp_path):
    stored = _stored("maze", "AntMaze_Large-v4")
    assert from_jsonable(StoredCode, json.loads(json.dumps(to_jsonable(stored)))) == stored
    family = tmp_path / "reports" / "maze"
    family.mkdir(parents=True)
    src = REPORTS / "maze" / "AntMaze_Large-v4.json"
    (family / src.name).write_bytes(src.read_bytes())
    assert refresh_codes(tmp_path, [("maze", "AntMaze_Large-v4"), ("maze", "absent")]) == {
        "maze/absent": "no stored report"
    }
    assert read_code(tmp_path, "maze", "AntMaze_Large-v4") == stored


# --------------------------------------------------------------------------- the snippet runs

# One id per family; the venv it builds in (this one, or the MuJoCo 3.3 venv).
SNIPPETS = [
    ("gymnasium", "Ant-v5", None),
    ("maze", "AntMaze_Large-v4", None),
    ("adroit", "AdroitHandDoorSparse-v1", None),
    ("dm_control", "dm_control_cartpole-balance-v0", None),
    ("fetch", "FetchPickAndPlace-v4", VENV33),
    ("hand", "HandManipulateBlockFull-v1", VENV33),
    ("kitchen", "FrankaKitchen-v1", VENV33),
    ("metaworld", "Meta-World_MT1_assembly-v3", VENV33),
]


def _snippet(page: str) -> str:
    found = re.search(r"^(`{3,})python\n(.*?)^\1$", page, flags=re.S | re.M)
    assert found is not None, "no python code block"
    return found.group(2)


def _python_for(family: str, venv: Path | None) -> str:
    from mjinspect.audit.stored import not_built_here

    if not_built_here(family) is None:
        return sys.executable
    if venv is None or not venv.is_file():
        pytest.skip(f"{family} does not build here and {venv} is absent")
    return str(venv)


@pytest.mark.parametrize(("family", "slug", "venv"), SNIPPETS, ids=[s[1] for s in SNIPPETS])
def test_the_make_snippet_builds_the_pages_env(family, slug, venv):
    report = _report(family, slug)
    top = {"gymnasium": "gymnasium", "metaworld": "metaworld", "dm_control": "shimmy"}
    _needs(top.get(family, "gymnasium_robotics"))
    snippet = _snippet(_page(StoredCode({}, env_code(report))))
    check = (
        "\nenv.reset(seed=0)\n"
        "print(env.spec.id, sorted(env.spec.kwargs.items()) and None)\n"
        "print(type(env.unwrapped).__name__)\nenv.close()\n"
    )
    done = subprocess.run(
        [_python_for(family, venv), "-c", snippet + check],
        capture_output=True,
        text=True,
        timeout=300,
        env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"},
        cwd="/tmp",
    )
    assert done.returncode == 0, done.stderr[-2000:]
    made_id = done.stdout.splitlines()[0].split(" ")[0]
    assert made_id == report.target.id


# --------------------------------------------------------------------------- quoting safely

HOSTILE = """Summary line.

    ## Description
    A <script>alert(1)</script> & `<b>code</b>` stays.
    ### Inner heading
    Setext heading
    --------------
    !!! warning "not an admonition"
    ```{figure} figures/x.png
    :name: x
    ```
    ```python
    x = "<b>"
    ```
    # Top heading of the docstring

    ## Action Space
    not quoted
"""


def test_a_docstring_is_quoted_with_headings_demoted_html_escaped_and_directives_dropped():
    section, lines = quote_lines(HOSTILE)  # indented as a class docstring is
    assert section == "Description"
    assert lines == (
        QuoteLine("text", "A &lt;script&gt;alert(1)&lt;/script&gt; &amp; `<b>code</b>` stays."),
        QuoteLine("blank", ""),
        QuoteLine("heading", "Inner heading"),
        QuoteLine("blank", ""),
        QuoteLine("heading", "Setext heading"),
        QuoteLine("blank", ""),
        QuoteLine("text", '\\!!! warning "not an admonition"'),
        QuoteLine("blank", ""),
        QuoteLine("code", 'x = "<b>"'),
    )


def test_the_quoted_docstring_cannot_break_the_page():
    from mjinspect.site.envcode import EnvCode, Quote

    _, lines = quote_lines(HOSTILE)
    code = EnvCode(
        "X-v0", {}, (), (), "m.X", "class", (), Quote("m.X", "m 1", "Description", lines), None
    )
    page = render("site/env_code.md.j2", code=StoredCode({}, code), task=None, break_names=True)
    html = markdown.markdown(page, extensions=["tables", "admonition", "fenced_code", "attr_list"])
    headings = re.findall(r"<h(\d)>(.*?)</h\1>", html)
    assert headings == [("2", "Description"), ("2", "Make it"), ("2", "Arguments")]
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert 'class="admonition' not in html
    quoted = html[html.index("<blockquote>") : html.index("</blockquote>")]
    assert (
        "<strong>Inner heading</strong>" in quoted and "<strong>Setext heading</strong>" in quoted
    )
    assert "<code>&lt;b&gt;code&lt;/b&gt;</code>" in quoted  # a code span shows as written
    assert '<pre><code>x = "&lt;b&gt;"' in quoted
    assert "figures/x.png" not in html and "not quoted" not in html
