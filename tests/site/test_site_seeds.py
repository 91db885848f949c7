"""The seeds the atlas describes an env with (`mjinspect.site.atlas.seed_kwargs`): dm_control's
lqr draws its joint stiffness when the model is made, and Maze forage its maze at each reset,
from generators its constructor leaves unseeded unless given one."""

from __future__ import annotations

import importlib.util
import warnings

import pytest

from mjinspect.site.atlas import seed_kwargs, task_slug
from tests.conftest import use_package

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("dm_control") is None, reason="dm_control is not installed"
)
LQR = "dm_control/lqr-lqr_2_1-v0"


@pytest.fixture(autouse=True, scope="module")
def _registered():
    use_package("shimmy")


def test_dm_control_envs_are_given_the_seed_their_constructor_leaves_unseeded():
    assert seed_kwargs(LQR) == (("task_kwargs", {"random": 0}),)
    assert seed_kwargs("dm_control/CmuHumanoidMazeForage-v0") == (("random_state", 0),)
    assert seed_kwargs("Ant-v5") == ()
    assert task_slug(LQR, dict(seed_kwargs(LQR))) == "dm_control_lqr-lqr_2_1-v0"


def test_a_seeded_lqr_model_is_the_same_every_time_and_an_unseeded_one_is_not():
    from mjinspect.introspect.targets import load

    def stiffness(kwargs):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = load(LQR, kwargs)
        try:
            return loaded.model.jnt_stiffness.tolist()
        finally:
            loaded.close()

    seeded = dict(seed_kwargs(LQR))
    assert stiffness(seeded) == stiffness(seeded)
    assert stiffness({}) != stiffness({})
