"""Arguments that reach an env through ``gymnasium.make`` or the constructor's ``**kwargs`` are
known (decided by passing them to ``gymnasium.make``), an argument the constructor refuses is a
finding quoting the real ``TypeError``, and a claim repeated over many rows is one finding."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.envs.registration import registry

from mjinspect.audit import FindingKind, audit_report, documentation
from mjinspect.audit import docstring as ds
from mjinspect.audit.check import Checked
from mjinspect.audit.check.interface import check_arguments
from mjinspect.introspect.report import EnvReport, from_jsonable
from mjinspect.render.audit import finding_rows

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"
ENV_ID = "A2ArgsForwarding-v0"

DOC = """A test env.

## Arguments

| Parameter | Type | Default | Description |
|---|---|---|---|
| `gain` | **float** | `2.0` | the env's own |
| `noise_ratio` | **float** | `0.01` | reaches Robot through **kwargs |
| `max_episode_steps` | **int** | `{steps}` | gymnasium.make's |
| `colour` | **str** | `"red"` | taken by nothing |
"""


class Robot:
    def __init__(self, noise_ratio: float = 0.01) -> None:
        self.noise_ratio = noise_ratio


class Forwarding(gymnasium.Env):
    """A test env whose constructor forwards **kwargs to a component it builds."""

    observation_space = gymnasium.spaces.Box(-1, 1, (1,))
    action_space = gymnasium.spaces.Box(-1, 1, (1,))

    def __init__(self, gain: float = 2.0, **kwargs: float) -> None:
        self.gain = gain
        self.robot = Robot(**kwargs)

    def reset(self, *, seed=None, options=None):  # noqa: ANN001, ANN201
        return np.zeros(1, np.float32), {}

    def step(self, action):  # noqa: ANN001, ANN201
        return np.zeros(1, np.float32), 0.0, False, False, {}


@pytest.fixture(scope="module")
def forwarding() -> str:
    if ENV_ID not in registry:
        gymnasium.register(ENV_ID, entry_point=f"{__name__}:Forwarding", max_episode_steps=50)
    return ENV_ID


def _arguments(env_id: str, steps: int) -> Checked:
    docs = documentation(registry[env_id].entry_point, env_id)
    assert docs.defaults == {"gain": 2.0}  # the signatures alone name only gain
    table = next(t for t in ds.read_doc(DOC.format(steps=steps)).tables)
    a = Checked()
    check_arguments(a, [table], docs.defaults, "v0", {}, docs.probe)
    return a


def test_kwargs_and_make_arguments_are_known_and_a_refused_one_is_found(forwarding: str) -> None:
    a = _arguments(forwarding, 50)
    unknown = [f for f in a.findings if f.kind is FindingKind.ARGUMENT_UNKNOWN]
    assert [f.docs for f in unknown] == ["`colour`"]  # not noise_ratio, not max_episode_steps
    assert "TypeError" in unknown[0].truth and "colour" in unknown[0].truth
    assert "Robot.__init__() got an unexpected keyword argument 'colour'" in unknown[0].truth
    assert not [f for f in a.findings if f.kind is FindingKind.ARGUMENT_DEFAULT]
    judged = {n.docs.split(" =")[0]: n.why for n in a.not_judged}
    assert "**kwargs" in judged["noise_ratio"]  # taken, but its default is in no signature


def test_a_make_argument_default_is_the_spec_s(forwarding: str) -> None:
    a = _arguments(forwarding, 40)  # the docs say 40, the registration 50
    wrong = [f for f in a.findings if f.kind is FindingKind.ARGUMENT_DEFAULT]
    assert [f.docs for f in wrong] == ["max_episode_steps = `40`"]
    assert "50" in wrong[0].truth


def test_a_claim_over_many_rows_is_one_finding() -> None:
    report = from_jsonable(
        EnvReport, json.loads((REPORTS / "gymnasium" / "Humanoid-v5.json").read_text())
    )
    spec = registry["Humanoid-v5"]
    result = audit_report(report, documentation(spec.entry_point, "Humanoid-v5"))
    units = [f for f in result.findings if f.kind is FindingKind.ACTION_UNIT]
    assert len(units) == 1  # "torque (N m)" over four gear groups: one claim
    (unit,) = units
    assert unit.indices == tuple(range(17))
    gears = {p.truth.split("(gear ")[1].rstrip(")") for p in unit.parts}
    assert gears == {"25", "100", "200", "300"}
    assert sum(len(p.indices) for p in unit.parts) == 17
    row = next(r for r in finding_rows(result) if r["docs"] == "torque (N m)")
    assert row["index"] == "action[0–16] (17 rows)"
    assert "(action[5, 9])" in row["truth"]
    kinds = [(f.kind, f.section, f.docs, f.key) for f in result.findings if f.indices]
    assert len(kinds) == len(set(kinds))  # no claim is filed twice
