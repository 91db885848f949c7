"""Tests of mjinspect.introspect.describe: the whole report of a target, section by section."""

from __future__ import annotations

import mujoco
import pytest
from conftest import describe

from mjinspect.introspect.describe import SECTIONS, Section, describe_loaded
from mjinspect.introspect.report import EnvReport
from mjinspect.introspect.targets import load
from mjinspect.introspect.versions import versions

ENV = "InvertedPendulum-v5"  # 4 observations, 1 action: the cheapest env to describe
STEPS = 50


def test_sections_are_the_parts_of_a_report():
    assert [s.value for s in Section] == ["model", "observation", "action", "reward", "stats"]
    assert tuple(Section) == SECTIONS
    assert Section("reward") is Section.REWARD and Section.REWARD == "reward"


@pytest.mark.parametrize(
    ("sections", "unknown"),
    [
        (("rewards",), "'rewards'"),
        (("model", "stat", "obs"), "'obs', 'stat'"),
    ],
)
def test_an_unknown_section_raises_naming_the_valid_ones(sections, unknown):
    with pytest.raises(ValueError) as err:
        describe(ENV, steps=STEPS, sections=sections)
    message = str(err.value)
    assert message.startswith(f"unknown report section {unknown}; choose from ")
    assert message.endswith("model, observation, action, reward, stats")


# section -> the EnvReport fields it fills (besides the model, which is always there)
FILLS = {
    Section.MODEL: set(),
    Section.OBSERVATION: {"observation"},
    Section.ACTION: {"action"},
    Section.REWARD: {"reward"},
    Section.STATS: {"stats"},
}
OPTIONAL = ("observation", "action", "reward", "stats")


@pytest.mark.parametrize(
    "sections",
    [("model",), ("model", "action"), ("observation",), ("reward",), ("stats", "action"), SECTIONS],
    ids="+".join,
)
def test_only_the_asked_sections_are_computed(sections):
    rep = describe(ENV, steps=STEPS, seed=2, sections=sections)
    filled = {name for name in OPTIONAL if getattr(rep, name) is not None}
    assert filled == set().union(*(FILLS[Section(s)] for s in sections))
    assert rep.model.counts.nu == 1 and rep.target.id == ENV
    if rep.stats is not None:
        assert (rep.stats.steps, rep.stats.seed) == (STEPS, 2)
    if rep.reward is not None:
        assert rep.reward.sum_check.steps == STEPS


def test_section_members_and_strings_are_the_same_request():
    assert (
        describe(ENV, steps=STEPS, sections=(Section.ACTION,)).action
        == describe(ENV, steps=STEPS, sections=("action",)).action
    )


def test_the_model_only_report_of_an_env_reads_the_live_model():
    loaded = load(ENV)
    rep = describe_loaded(loaded, steps=STEPS, sections=("model",))
    model = loaded.model
    assert isinstance(rep, EnvReport)
    assert all(getattr(rep, name) is None for name in OPTIONAL)
    assert (rep.model.counts.nbody, rep.model.counts.nq, rep.model.counts.nu) == (
        model.nbody,
        model.nq,
        model.nu,
    )
    assert rep.model.options.frame_skip == loaded.frame_skip
    assert rep.model.options.max_episode_steps == loaded.max_episode_steps
    assert rep.constructor["reset_noise_scale"] == loaded.env.unwrapped._reset_noise_scale
    loaded.close()


def test_a_model_file_has_only_the_model_section(sink_path):
    rep = describe(str(sink_path), steps=STEPS)  # every section asked for
    assert rep.target.kind == "file"
    assert all(getattr(rep, name) is None for name in OPTIONAL) and rep.constructor == {}
    assert rep.model.counts.nbody == mujoco.MjModel.from_xml_path(str(sink_path)).nbody


def test_the_report_names_the_versions_it_was_made_with(sink_path):
    rep = describe(str(sink_path))
    assert rep.versions == versions()
    assert set(rep.versions) == {"python", "mujoco", "gymnasium", "numpy", "mjinspect"}
    assert rep.versions["mujoco"] == mujoco.__version__


def test_the_same_seed_gives_the_same_report_numbers():
    one = describe(ENV, steps=STEPS, seed=5, sections=("stats", "reward"))
    two = describe(ENV, steps=STEPS, seed=5, sections=("stats", "reward"))
    assert one.stats.mean == two.stats.mean and one.reward.reward_stats == two.reward.reward_stats
    other = describe(ENV, steps=STEPS, seed=6, sections=("stats",))
    assert other.stats.mean != one.stats.mean
