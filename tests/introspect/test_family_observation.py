"""Observation layouts of the Gymnasium ecosystem's MuJoCo families, id by id.

Every id a family registers that builds on the installed versions is described: the layout of
every key rebuilds the env's observation from ``MjData`` (or is an env attribute, a previous-step
copy, a constant), every unattributed index says why, and the attributed share over the family
stays at or above the floor measured here (``FLOORS``). Ids that differ from another only in
their reward (``…Dense``) share its observation code and are described through that id.

Families whose package is not installed, or whose envs do not build on the installed MuJoCo
(Fetch/Hand/Kitchen need mujoco ≤ 3.11, Meta-World 3.1.1 pins 3.3.0, dm_control ≥ 4.0.1 here),
skip with the reason; CI runs them in the venv whose pins they accept (``.ci/run``).
"""

from __future__ import annotations

import collections
import contextlib

import gymnasium as gym
import numpy as np
import pytest

from mjinspect.errors import LayoutError, UserError
from mjinspect.introspect.observation import observation_report
from mjinspect.introspect.targets import load
from tests.conftest import package_specs

# family → (module that registers it, entry-point marker or id prefix)
FAMILIES = {
    "fetch": ("gymnasium_robotics", "gymnasium_robotics.envs.fetch"),
    "hand": ("gymnasium_robotics", "gymnasium_robotics.envs.shadow_dexterous_hand"),
    "kitchen": ("gymnasium_robotics", "gymnasium_robotics.envs.franka_kitchen"),
    "adroit": ("gymnasium_robotics", "gymnasium_robotics.envs.adroit_hand"),
    "maze": ("gymnasium_robotics", "gymnasium_robotics.envs.maze"),
    "dm_control": ("shimmy", "dm_control/"),
    "dm_control_composer": ("shimmy", "dm_control/"),
    "metaworld": ("metaworld", "Meta-World/MT1"),
}
# The attributed share each family must hold (measured with benchmarks/attribution.py: 99.85 % for
# Meta-World, 98.7 % for dm_control, 100 % for the rest; issue 17's note has the figures).
FLOORS = {family: 0.98 for family in FAMILIES}  # issue 17's target; each measured above it


def _entry(spec: gym.envs.registration.EnvSpec) -> str:
    ep = spec.entry_point
    return ep if isinstance(ep, str) else getattr(ep, "__module__", "") + ":" + repr(ep)


def _targets(family: str) -> list[tuple[str, dict]]:
    """The ids to describe; their package's registrations are added only while a test builds
    one (`_registered`), so the rest of the suite sees Gymnasium's own registry."""
    module, marker = FAMILIES[family]
    specs = package_specs(module)
    if specs is None:
        return []
    _SPECS.update(specs)
    return _find(family, marker, {**gym.registry, **specs})


_SPECS: dict[str, gym.envs.registration.EnvSpec] = {}


@contextlib.contextmanager
def _registered(env_id: str):
    before = gym.registry.get(env_id)
    gym.registry[env_id] = _SPECS.get(env_id, before)
    try:
        yield
    finally:
        if before is None:
            gym.registry.pop(env_id, None)
        else:
            gym.registry[env_id] = before


def _find(
    family: str, marker: str, registry: dict[str, gym.envs.registration.EnvSpec]
) -> list[tuple[str, dict]]:
    if family == "metaworld":
        import metaworld

        return [("Meta-World/MT1", {"env_name": n}) for n in sorted(metaworld.ALL_V3_ENVIRONMENTS)]
    suite: set[str] = set()
    if family.startswith("dm_control"):
        from dm_control import suite as dm_suite

        suite = {f"dm_control/{d}-{t}-v0" for d, t in dm_suite.ALL_TASKS}
    seen: set[tuple[str, str]] = set()
    out = []
    for env_id, spec in registry.items():
        if family == "dm_control":
            if env_id not in suite:
                continue
        elif family == "dm_control_composer":
            # the manipulation tasks' state ("features") variants, not the camera ones
            if not (env_id.startswith(marker) and env_id.endswith("_features-v0")):
                continue
        elif not _entry(spec).startswith(marker):
            continue
        kwargs = {k: v for k, v in spec.kwargs.items() if k != "reward_type"}
        group = (_entry(spec), repr(sorted(kwargs.items())))
        if group in seen:  # the same env with another reward: the same observation code
            continue
        seen.add(group)
        out.append((env_id, {}))
    return out


_SHARES: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])
_TARGETS: dict[str, list[tuple[str, dict]]] = {}


def _params() -> list:
    params = []
    for family in FAMILIES:
        targets = _TARGETS.setdefault(family, _targets(family))
        if not targets:
            reason = f"{FAMILIES[family][0]} is not installed"
            params.append(pytest.param(family, None, {}, marks=pytest.mark.skip(reason=reason)))
        for env_id, kwargs in targets:
            label = kwargs.get("env_name", env_id)
            params.append(pytest.param(family, env_id, kwargs, id=f"{family}:{label}"))
    return params


@pytest.mark.parametrize(("family", "env_id", "kwargs"), _params())
def test_every_key_rebuilds_and_every_gap_says_why(family, env_id, kwargs):
    try:
        with _registered(env_id):
            loaded = load(env_id, kwargs)
    except UserError as exc:  # needs mujoco-py, or another MuJoCo: the one-line reason
        pytest.skip(f"{env_id} does not build here: {exc}")
    try:
        loaded.reset(0)
        report = observation_report(loaded.env, states=12)
    finally:
        loaded.close()
    assert report.verification.ok and report.verification.states > 0
    assert sum(k.size for k in report.keys) == report.size == len(report.rows)
    for key in report.keys:
        rows = report.rows[key.offset : key.offset + key.size]
        assert [r.index for r in rows] == list(range(key.size))
        assert {r.key for r in rows} == {key.name}
    for row in report.rows:
        if row.transform == "unattributed":
            assert row.note, f"{row.key}[{row.index}] is unattributed without a reason"
        if row.transform == "attribute":
            assert row.source and row.field is None
    _SHARES[family][0] += report.size
    _SHARES[family][1] += report.unattributed


@pytest.mark.parametrize("family", list(FAMILIES))
def test_family_attributed_share_holds_its_floor(family):
    if not _TARGETS.get(family):
        pytest.skip(f"{FAMILIES[family][0]} is not installed")
    size, unattributed = _SHARES.get(family, (0, 0))
    if size == 0:
        pytest.skip(f"no {family} env was described in this run (none builds here, or -k)")
    share = (size - unattributed) / size
    assert share >= FLOORS[family], f"{family}: {share:.2%} attributed of {size} indices"


def test_camera_images_are_refused_in_one_line(tmp_path):
    from tests.observation_envs import goal_env

    env = goal_env(tmp_path)
    env.observation_space = gym.spaces.Dict(
        {"pixels": gym.spaces.Box(0, 255, shape=(8, 8, 3), dtype=np.uint8)}
    )
    with pytest.raises(LayoutError, match=r"key 'pixels' is a camera image \(8, 8, 3\) of uint8"):
        observation_report(env)


def test_a_dict_observation_env_is_laid_out_per_key(tmp_path):
    from tests.observation_envs import goal_env

    env = goal_env(tmp_path)
    report = observation_report(env, states=10)
    assert [k.name for k in report.keys] == ["achieved_goal", "desired_goal", "observation"]
    achieved = report.rows[: report.keys[0].size]
    assert [(r.field, r.transform) for r in achieved] == [("site_xpos", "identity")] * 3
    desired = report.rows[3:6]
    assert [(r.transform, r.source) for r in desired] == [
        ("attribute", f"goal[{i}]") for i in range(3)
    ]
    observation = report.rows[6:]
    assert [r.field for r in observation] == ["qpos"] * 2 + ["qvel"] * 2
    assert report.unattributed == 0 and report.verification.ok
    np.testing.assert_array_equal([r.index for r in report.rows], [0, 1, 2, 0, 1, 2, 0, 1, 2, 3])


def test_adroit_door_open_flag_is_an_indicator_at_the_simplest_threshold():
    if package_specs("gymnasium_robotics") is None:
        pytest.skip("gymnasium_robotics is not installed")
    from mjinspect.render.explain import explain

    _SPECS.update(package_specs("gymnasium_robotics"))
    with _registered("AdroitHandDoor-v1"):
        loaded = load("AdroitHandDoor-v1", {})
    try:
        loaded.reset(0)
        row = observation_report(loaded.env, states=10).rows[38]
    finally:
        loaded.close()
    # Adroit's door: 1.0 if door_pos > 1.0 else -1.0
    assert (row.transform, row.threshold, row.scale, row.offset) == ("indicator", 1.0, 2.0, -1.0)
    assert explain(row).startswith("obs[38] = 1 if qpos[28] > 1 else -1 (door_hinge angle)")


def test_a_fetch_env_not_reset_yet_is_laid_out_and_wrapped():
    # Before its first reset a Fetch env returns an empty desired_goal: mjinspect.layout (and so
    # the wrappers, made before any reset) probes a reset copy and leaves the env untouched.
    if package_specs("gymnasium_robotics") is None:
        pytest.skip("gymnasium_robotics is not installed")
    import mjinspect
    from mjinspect.wrappers import SelectObservation

    _SPECS.update(package_specs("gymnasium_robotics"))
    with _registered("FetchPush-v4"):
        try:
            plain = load("FetchPush-v4", {}).env
        except UserError as exc:
            pytest.skip(f"FetchPush-v4 does not build here: {exc}")
        wrapped = SelectObservation(gym.make("FetchPush-v4"), keep="observation")
    assert wrapped.observation_space.shape == (25,)
    assert mjinspect.layout(wrapped).names[0] == "observation.site_xpos.robot0:grip.x"
    want, _ = plain.reset(seed=3)
    got, _ = wrapped.reset(seed=3)
    np.testing.assert_array_equal(got, want["observation"])
