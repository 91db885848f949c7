"""Shared fixtures: tiny MJCF models written into the test files, and the env ids to cover."""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import os
import re
import tempfile
import warnings
from html.parser import HTMLParser

import gymnasium as gym
import pytest
from registry_fakes import fakes, registry_cache  # noqa: F401 - fixtures of the registry tests

os.environ.setdefault("MUJOCO_GL", "egl")
# mjinspect.describe / mjinspect.layout keep what they derive here, not in ~/.cache
os.environ.setdefault("MJINSPECT_CACHE_DIR", tempfile.mkdtemp(prefix="mjinspect-test-cache-"))
warnings.filterwarnings("ignore", category=DeprecationWarning)

# Every v4/v5 id that builds on mujoco >= 3 (Pusher-v4 refuses; v2/v3 need mujoco-py).
TASKS = [
    "Ant",
    "HalfCheetah",
    "Hopper",
    "Humanoid",
    "HumanoidStandup",
    "InvertedDoublePendulum",
    "InvertedPendulum",
    "Pusher",
    "Reacher",
    "Swimmer",
    "Walker2d",
]
BUILDABLE = [f"{t}-v{v}" for t in TASKS for v in (4, 5) if f"{t}-v{v}" != "Pusher-v4"]

# One model with every element kind the model layer reports.
KITCHEN_SINK = """
<mujoco model="sink">
  <option timestep="0.005" integrator="implicitfast"/>
  <default>
    <default class="leg"><joint damping="0.5" armature="0.01"/><geom rgba="0.1 0.2 0.3 1"/></default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <site name="anchor" pos="0 0 2"/>
    <body name="base" pos="0 0 1">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.1 0.1" mass="2"/>
      <site name="base_site" pos="0 0 0.1"/>
      <body pos="0.2 0 0">
        <joint type="ball"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
        <body name="slider" pos="0.2 0 0" childclass="leg">
          <joint name="slide_x" type="slide" axis="1 0 0" range="-0.1 0.1"/>
          <geom type="sphere" size="0.03"/>
          <body name="tip" pos="0.1 0 0">
            <joint name="elbow" type="hinge" axis="0 1 0" range="-90 90"/>
            <geom name="tip_geom" type="cylinder" size="0.02 0.05"/>
            <site name="tip_site"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="coupler"><joint joint="slide_x" coef="1"/><joint joint="elbow" coef="-0.5"/></fixed>
    <spatial name="rope" limited="true" range="0 3">
      <site site="anchor"/><site site="base_site"/><pulley divisor="2"/><site site="base_site"/><site site="tip_site"/>
    </spatial>
  </tendon>
  <equality><connect body1="tip" anchor="0 0 0" name="pin"/></equality>
  <contact><exclude body1="base" body2="slider"/></contact>
  <actuator>
    <motor name="elbow_motor" joint="elbow" gear="25" ctrlrange="-1 1" ctrllimited="true"/>
    <motor joint="slide_x" gear="10" ctrlrange="-2 2" forcerange="-5 5"/>
    <motor name="rope_motor" tendon="rope" gear="3" ctrlrange="0 1"/>
    <general name="thruster" site="tip_site" gear="0 0 1 0 0 0" ctrlrange="-1 1"/>
    <position name="servo" joint="elbow" kp="10" ctrlrange="-1 1"/>
  </actuator>
  <sensor>
    <jointpos name="elbow_pos" joint="elbow"/>
    <framequat objtype="body" objname="base"/>
    <accelerometer name="acc" site="tip_site"/>
    <tendonpos tendon="coupler"/>
  </sensor>
</mujoco>
"""


def describe(target: str, kwargs: dict | None = None, **options):
    """`mjinspect.describe` afresh (``cache=False``): a test sees what this code derives now,
    never a report an earlier test kept."""
    from mjinspect.api import describe as api_describe

    return api_describe(target, kwargs=kwargs, cache=False, **options)


NOTE_IMPORTED = re.compile(r"mjinspect: imported [\w.]+, which registers \S+")


def one_error_line(result) -> str:
    """The single ``error: …`` line of a CLI result that exited with code 2, no traceback."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    # the one note a command may print first: which package it imported for an id
    lines = [line for line in lines if not NOTE_IMPORTED.fullmatch(line)]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    return lines[0]


@pytest.fixture
def sink_path(tmp_path):
    path = tmp_path / "sink.xml"
    path.write_text(KITCHEN_SINK)
    return path


def obs_row(transform: str = "identity", **fields):
    """A hand-made observation row: obs[0] = qpos[2], the root joint's z, in m (and ``fields``)."""
    from mjinspect.introspect.report import ObsRow  # after MUJOCO_GL is set above

    return dataclasses.replace(
        ObsRow(0, "qpos", 2, "root", "joint", "z", transform, "m", False), **fields
    )


# --------------------------------------------------------------------------- Markdown → HTML


def site_markdown_extensions() -> list[str]:
    """The Markdown extensions the generated site's mkdocs.yml enables (read from its template)."""
    from importlib import resources

    text = (resources.files("mjinspect.templates") / "site" / "mkdocs.yml.j2").read_text()
    block = text.split("markdown_extensions:\n", 1)[1].split("\n\n", 1)[0]
    return [line.split("- ", 1)[1].rstrip(":") for line in block.splitlines() if "  - " in line]


def to_html(text: str, renderer: str) -> str:
    """``text`` as HTML: ``site`` is Python-Markdown as the site builds it, ``commonmark`` is
    markdown-it's CommonMark with GFM tables (what GitHub shows)."""
    if renderer == "site":
        import markdown

        return markdown.markdown(text, extensions=site_markdown_extensions())
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark").enable("table").render(text)


class HtmlTables(HTMLParser):
    """The tables of an HTML text, each a list of rows of its cells' texts; and every tag seen."""

    def __init__(self, html: str) -> None:
        super().__init__(convert_charrefs=True)
        self.tables: list[list[list[str]]] = []
        self.tags: list[str] = []
        self._cell: list[str] | None = None
        self.feed(html)
        self.close()

    @property
    def rows(self) -> list[list[str]]:
        return [row for table in self.tables for row in table]

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1][-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


# --------------------------------------------------------------------------- ecosystem packages

# Importing Gymnasium-Robotics, shimmy or Meta-World registers hundreds of ids (and re-registers
# Gymnasium's v2/v3 ones); the other tests expect Gymnasium's registry as it is. So the ids a
# package registers are recorded at its first import and the registry put back, and a test adds
# them for the duration of its module (`_registry_as_it_was` takes them out again).
# Shared by every copy of this module: pytest imports it as ``conftest`` and the tests as
# ``tests.conftest``, and a package can be recorded only before its first import.
_PACKAGE_SPECS: dict[str, dict] = gym.__dict__.setdefault("_mjinspect_test_package_specs", {})


def package_specs(name: str) -> dict | None:
    """The registry entries importing ``name`` adds or replaces; None when it is not installed."""
    if importlib.util.find_spec(name) is None:
        return None
    if name not in _PACKAGE_SPECS:
        before = dict(gym.registry)
        try:
            importlib.import_module(name)
            _PACKAGE_SPECS[name] = {
                k: v for k, v in gym.registry.items() if k not in before or v is not before[k]
            }
        finally:
            gym.registry.clear()
            gym.registry.update(before)
    return _PACKAGE_SPECS[name]


def use_package(name: str):
    """Import ``name`` and register its ids until the end of the test module, or skip."""
    specs = package_specs(name)
    if specs is None:
        pytest.skip(f"{name} is not installed")
    gym.registry.update(specs)
    return importlib.import_module(name)


@pytest.fixture(autouse=True, scope="module")
def _registry_as_it_was():
    before = dict(gym.registry)
    yield
    gym.registry.clear()
    gym.registry.update(before)


@pytest.fixture(autouse=True, scope="session")
def _record_package_specs():
    """Record what each known package registers before any test imports it: code under test
    (the site build's `import_installed_packages`) imports them too, and a package imported
    before it is recorded would register nothing `use_package` could add back."""
    from mjinspect.introspect.families import packages

    for package in packages():
        package_specs(package.module)
