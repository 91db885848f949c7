"""Tests of mjinspect.introspect.families: the packages and families data, and the measured MuJoCo ranges.

The ranges are read from ``mjinspect/data/compat.toml`` (written by ``benchmarks/compat.py``);
the logic is tested on checks written here, the shipped file for what the README claims.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pytest
from gymnasium.envs.registration import EnvSpec

from mjinspect.introspect import families
from mjinspect.introspect.families import (
    Check,
    Family,
    Package,
    Variants,
    family_of,
    package_claiming,
)

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")


def check(mujoco: str, *, ids: int = 4, failed: tuple[str, ...] = (), family: str = "fake"):
    return Check(
        family=family,
        mujoco=mujoco,
        ids=ids,
        built=ids - len(failed),
        failed=failed,
        failure=f"{failed[0]}: AssertionError" if failed else "",
        package="fake 1.0",
        gymnasium="1.4.0",
        python="3.11.7",
        date="2026-12-16",
    )


FAKE = Family("fake", "Fake robots", "fake", ("fake_robots.",))
ALL = ("A-v0", "B-v0", "C-v0", "D-v0")


@pytest.fixture
def measured(monkeypatch):
    """Replace compat.toml's checks with the given ones."""

    def use(*checks: Check) -> None:
        monkeypatch.setattr(families, "compat_checks", lambda: checks)

    return use


# --------------------------------------------------------------------------- the data files


def test_every_family_belongs_to_a_package_and_every_package_has_an_extra():
    names = {p.pypi for p in families.packages()} | {"gymnasium"}
    assert {f.package for f in families.families()} <= names
    pyproject = (Path(__file__).resolve().parents[2] / "pyproject.toml").read_text()
    for package in families.packages():
        assert re.search(rf"^{package.extra} = \[", pyproject, re.M), package.extra
        assert package.id_prefixes and package.module.isidentifier()
    assert len({f.name for f in families.families()}) == len(families.families())


def test_the_shipped_checks_are_consistent():
    checks = families.compat_checks()
    assert checks, "mjinspect/data/compat.toml has no checks"
    known = {f.name for f in families.families()}
    for c in checks:
        assert c.family in known
        assert re.fullmatch(r"\d+\.\d+\.\d+", c.mujoco)
        assert 0 <= c.built <= c.ids and len(c.failed) == c.ids - c.built
        assert bool(c.failure) == bool(c.failed)
    pairs = [(c.family, c.mujoco) for c in checks]
    assert len(pairs) == len(set(pairs))


@pytest.mark.parametrize(
    ("family", "builds", "fails"),
    [
        ("fetch", "3.3.0", "4.0.1"),
        ("hand", "3.3.0", "4.0.1"),
        ("kitchen", "3.3.0", "4.0.1"),
        ("adroit", "4.0.1", None),
        ("maze", "4.0.1", None),
        ("dm_control", "4.0.1", None),
        ("metaworld", "3.3.0", None),
    ],
)
def test_the_shipped_checks_hold_what_the_issue_measured(family, builds, fails):
    fam = next(f for f in families.families() if f.name == family)
    assert builds in fam.builds_on()
    if fails is not None:
        assert fails in fam.fails_on()


def test_the_readme_families_table_is_the_measured_data():
    table = README.split("### Families and MuJoCo versions", 1)[1].split("\n\n", 2)[1]
    rows = {
        line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
        for line in table.splitlines()[2:]
    }
    for fam in families.families():
        assert fam.title in rows, fam.title
        versions, extra = rows[fam.title]
        assert versions == fam.range_text(), fam.title
        package = next((p for p in families.packages() if p.pypi == fam.package), None)
        assert extra == (f"`{package.extra}`" if package else "—"), fam.title


# --------------------------------------------------------------------------- ranges


def test_a_range_from_the_versions_measured(measured):
    measured(
        check("3.3.0"), check("3.11.0"), check("3.12.0", failed=ALL), check("4.0.1", failed=ALL)
    )
    assert FAKE.builds_on() == ["3.3.0", "3.11.0"]
    assert FAKE.fails_on() == ["3.12.0", "4.0.1"]
    assert FAKE.range_text() == "3.3.0–3.11.0 (fails on 3.12.0, 4.0.1)"
    assert FAKE.never_built() == ()


@pytest.mark.parametrize(
    ("installed", "wrong"),
    [
        ("4.0.1", True),  # measured to fail
        ("4.1.0", True),  # above every version it built on
        ("3.2.0", True),  # below
        ("3.3.0", False),  # measured to build
        ("3.8.0", False),  # inside the range: not known to be wrong
    ],
)
def test_a_version_is_wrong_when_measured_to_fail_or_outside_the_range(measured, installed, wrong):
    measured(
        check("3.3.0"), check("3.11.0"), check("3.12.0", failed=ALL), check("4.0.1", failed=ALL)
    )
    problem = FAKE.version_problem("A-v0", installed)
    assert (problem is not None) is wrong
    if wrong:
        assert problem == (
            "Fake robots builds on mujoco 3.3.0–3.11.0 (fails on 3.12.0, 4.0.1), measured "
            f"(mjinspect/data/compat.toml), and mujoco {installed} is installed; use a venv with "
            "mujoco==3.11.0"
        )


def test_one_id_that_never_builds_does_not_make_the_family_wrong_for_the_others(measured):
    measured(check("3.3.0", failed=("D-v0",)), check("4.0.1", failed=("D-v0",)))
    assert FAKE.builds_on() == FAKE.builds_on("A-v0") == ["3.3.0", "4.0.1"]
    assert FAKE.never_built() == ("D-v0",)
    assert FAKE.range_text() == "3.3.0–4.0.1 (not D-v0)"
    assert FAKE.version_problem("A-v0", "4.0.1") is None
    assert FAKE.version_problem("D-v0", "4.0.1") is None  # never built: no version to name


def test_an_unmeasured_family_knows_nothing(measured):
    measured()
    assert FAKE.range_text() == "not measured"
    assert FAKE.version_problem("A-v0", "4.0.1") is None


def test_tasks_of_an_id_are_measured_one_by_one(measured):
    c = check("4.0.1", ids=3, failed=("Tasks-v0 env_name=b",))
    assert c.built_id("Tasks-v0 env_name=a") and not c.built_id("Tasks-v0 env_name=b")
    assert not c.built_id("Tasks-v0")  # the id as a whole: one of its tasks did not build
    assert c.built_id("Other-v0")
    assert not check("4.0.1", failed=ALL).built_id("A-v0 reward_type=dense")


# --------------------------------------------------------------------------- specs and names


def _factory(name: str, **kwargs):
    return name, kwargs


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        (EnvSpec("X-v0", entry_point="fake_robots.arm:ArmEnv"), "fake_robots.arm:ArmEnv"),
        (
            EnvSpec("X-v0", entry_point=functools.partial(_factory, name="a")),
            f"{__name__}:_factory",
        ),
        (EnvSpec("X-v0", entry_point=None, vector_entry_point=_factory), f"{__name__}:_factory"),
        (EnvSpec("X-v0", entry_point=None), None),
    ],
)
def test_entry_point_names(spec, expected):
    assert families.entry_point_name(spec) == expected


def test_families_are_matched_by_entry_point_prefix():
    fetch = family_of(
        EnvSpec("F-v4", entry_point="gymnasium_robotics.envs.fetch.reach:MujocoFetchReachEnv")
    )
    assert fetch is not None and fetch.name == "fetch"
    assert (
        family_of(EnvSpec("C-v1", entry_point="gymnasium.envs.classic_control:CartPoleEnv")) is None
    )
    ant = family_of(EnvSpec("Ant-v5", entry_point="gymnasium.envs.mujoco.ant_v5:AntEnv"))
    assert ant is not None and ant.name == "gymnasium"


@pytest.mark.parametrize(
    ("env_id", "pypi"),
    [
        ("FetchReach-v4", "gymnasium-robotics"),
        ("AntMaze_UMaze-v4", "gymnasium-robotics"),
        ("dm_control/cheetah-run-v0", "shimmy"),
        ("Meta-World/MT1", "metaworld"),
        ("Ant-v5", None),
        ("Reacher-v4", None),
    ],
)
def test_the_package_an_id_name_points_to(env_id, pypi):
    package = package_claiming(env_id)
    assert (package.pypi if package else None) == pypi


def test_install_advice_names_the_extra_and_the_requirement():
    p = Package("fake-robots", "fake_robots", "fake-robots>=2", "fake", "pins mujoco==1.0", ("F",))
    assert p.how_to_install() == (
        '`pip install "mjinspect[fake]"` (or `fake-robots>=2`); pins mujoco==1.0'
    )
    assert p.version is None and not p.importable


def test_variants_read_task_names_from_a_mapping_and_nothing_from_a_missing_module():
    assert Variants("X-v0", "task", "collections:OrderedDict").values() == []  # not a mapping
    assert Variants("X-v0", "task", "os:environ").values()[:1] != []
    assert Variants("X-v0", "task", "no_such_module_xyz:TASKS").values() == []
