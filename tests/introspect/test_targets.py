"""Tests of mjinspect.introspect.targets, kwargs and modelfile: resolving a target (registry id, ``--import``, kwargs, model file).

Every failure is a one-line ``UserError``; the CLI's exit code 2 for them is tested in test_cli.py.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from conftest import BUILDABLE
from registry_fakes import FAKEROBOTS

from mjinspect.errors import UserError
from mjinspect.introspect import modelfile, targets
from mjinspect.introspect.kwargs import parse_kwargs
from mjinspect.introspect.model import model_report
from mjinspect.introspect.modelfile import trial_compile
from mjinspect.introspect.targets import (
    buildable_env_ids,
    import_modules,
    load,
    looks_like_path,
    mujoco_env_ids,
    resolve_spec,
    stock_env_ids,
)

# --------------------------------------------------------------------------- kwargs


@pytest.mark.parametrize(
    ("item", "name", "value"),
    [
        ("ctrl_cost_weight=0.5", "ctrl_cost_weight", 0.5),
        ("frame_skip=5", "frame_skip", 5),
        ("healthy_z_range=(0.2, 1.0)", "healthy_z_range", (0.2, 1.0)),
        ("terminate_when_unhealthy=False", "terminate_when_unhealthy", False),
        ("reset_noise_scale=1e-3", "reset_noise_scale", 0.001),
        ("camera_id=None", "camera_id", None),
        ("weights=[1, 2]", "weights", [1, 2]),
        ("xml_file='quoted.xml'", "xml_file", "quoted.xml"),
        ("xml_file=bare_word.xml", "xml_file", "bare_word.xml"),  # not a literal: a string
        ("mode=(1,", "mode", "(1,"),  # a broken literal stays the text it was
        ("expr=a=b", "expr", "a=b"),  # only the first '=' separates
        (" padded = 3 ", "padded", 3),
        ("empty=", "empty", ""),
    ],
)
def test_parse_kwargs_values_are_literals_else_strings(item, name, value):
    parsed = parse_kwargs([item])
    assert parsed == {name: value}
    assert type(parsed[name]) is type(value)


def test_parse_kwargs_keeps_every_item_and_the_last_of_a_repeated_name():
    assert parse_kwargs(["a=1", "b=x", "a=2"]) == {"a": 2, "b": "x"}
    assert parse_kwargs([]) == {}


@pytest.mark.parametrize("item", ["novalue", "=3", "1a=2", "a b=1", "a-b=1", " =x"])
def test_parse_kwargs_bad_syntax_is_a_user_error(item):
    with pytest.raises(UserError, match="write name=value") as err:
        parse_kwargs([item])
    assert f"'{item}'" in str(err.value) and "\n" not in str(err.value)


# --------------------------------------------------------------------------- registry ids


@pytest.mark.parametrize(
    ("target", "expected"),
    [
        ("Ant-v5", False),
        ("Ant", False),
        ("model.xml", True),
        ("robot.URDF", True),
        ("scene.mjcf", True),
        ("./scene", True),
        ("models/scene", True),
        ("/abs/path/scene", True),
    ],
)
def test_looks_like_path(target, expected):
    assert looks_like_path(target) is expected


def test_an_existing_file_looks_like_a_path_but_a_registered_id_stays_an_env(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mymodel").write_text("<mujoco/>")
    assert looks_like_path("mymodel")
    (tmp_path / "Hopper-v5").write_text("not a model")
    assert looks_like_path("Hopper-v5")
    loaded = load("Hopper-v5")
    assert loaded.target.kind == "env" and loaded.env is not None
    loaded.close()


@pytest.mark.parametrize(
    ("target", "expected"),
    [
        ("Antt-v5", "unknown env id 'Antt-v5'. Did you mean Ant-v5"),
        ("Zzzqqq-v9", "unknown env id 'Zzzqqq-v9'. Run `mjinspect list`"),
        ("Ant-v2", "'Ant-v2' needs mujoco-py"),
        ("HalfCheetah-v3", "use HalfCheetah-v4 or HalfCheetah-v5"),
        ("CartPole-v1", "is not a MuJoCo env (its env CartPoleEnv holds no MjModel"),
        (
            "Pusher-v4",
            f"cannot be built here (mujoco {mujoco.__version__} installed): `Pusher-v4` is only "
            "supported on `mujoco<3`",
        ),
    ],
)
def test_bad_ids_are_one_line_user_errors(target, expected):
    with pytest.raises(UserError) as err:
        load(target)
    assert expected in str(err.value)
    assert "\n" not in str(err.value)


def test_an_unknown_id_is_not_offered_a_close_match_that_is_far_away():
    with pytest.raises(UserError) as err:
        resolve_spec("Zzzqqq-v9")
    assert "Did you mean" not in str(err.value)


def test_a_non_mujoco_id_is_never_offered():
    with pytest.raises(UserError) as err:
        resolve_spec("nosuch-v1")  # close to Pendulum-v1 and CartPole-v1, neither a MuJoCo env
    assert "Pendulum" not in str(err.value) and "CartPole" not in str(err.value)


def test_did_you_mean_offers_only_ids_that_build_and_the_import_others_need():
    with pytest.raises(UserError) as err:
        resolve_spec("Antt-v5")
    offered = str(err.value).split("Did you mean ")[1].split("?")[0].split(", ")
    assert offered[:2] == ["Ant-v5", "Ant-v4"]
    for offer in offered[2:]:  # another package's, registered when the lookup imported it
        env_id, _, flag = offer.partition(" (with --import ")
        assert flag.rstrip(")") == gym.spec(env_id).entry_point.split(".")[0], offer
        assert targets.load_env(env_id, {}) is not None


OLD_IDS = [i for i in mujoco_env_ids() if i.endswith(("-v2", "-v3"))]


@pytest.mark.parametrize("env_id", OLD_IDS)
def test_v2_v3_ids_need_mujoco_py_and_name_ids_that_build(env_id):
    with pytest.raises(UserError, match="needs mujoco-py, which no longer builds") as err:
        resolve_spec(env_id)
    suggested = str(err.value).split("; use ")[1].rstrip(".").split(" or ")
    assert suggested and set(suggested) <= set(BUILDABLE)
    assert all(s.rsplit("-v", 1)[0] == env_id.rsplit("-v", 1)[0] for s in suggested)


def test_old_ids_are_registered_for_every_task():
    assert {i.rsplit("-v", 1)[0] for i in OLD_IDS} == {b.rsplit("-v", 1)[0] for b in BUILDABLE}


def test_buildable_env_ids_are_the_v4_v5_ids_that_build_here():
    ids = buildable_env_ids()
    stock = set(stock_env_ids())
    assert sorted(i for i in ids if i in stock) == sorted(BUILDABLE)
    assert "Pusher-v4" in stock and "Pusher-v4" not in ids
    assert not set(ids) & set(OLD_IDS)
    registry_order = list(gym.registry)
    assert ids == sorted(ids, key=registry_order.index)


# --------------------------------------------------------------------------- env kwargs


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        (
            {"ctrl_cost_weigt": 1},
            "'Ant-v5' has no kwarg 'ctrl_cost_weigt'. Did you mean 'ctrl_cost_weight'?",
        ),
        (
            {"ctrl_cost_weight": "abc"},
            "kwarg 'ctrl_cost_weight' of 'Ant-v5' expects float, got str 'abc'",
        ),
        ({"healthy_z_range": 0.5}, "expects tuple[float, float], got float 0.5"),
        ({"healthy_z_range": (0.2, 1.0, 3.0)}, "expects tuple[float, float]"),
        ({"terminate_when_unhealthy": 1}, "expects bool, got int 1"),
        (
            {"xml_file": "/nonexistent/ant.xml"},
            "failed to build with {'xml_file': '/nonexistent/ant.xml'}: OSError",
        ),
    ],
)
def test_bad_kwargs_are_one_line_user_errors(kwargs, expected):
    with pytest.raises(UserError) as err:
        load("Ant-v5", kwargs)
    assert expected in str(err.value) and "\n" not in str(err.value)


def test_kwargs_reach_the_env_and_ints_widen_to_floats():
    loaded = load("Ant-v4", {"use_contact_forces": True, "ctrl_cost_weight": 1})
    u = loaded.env.unwrapped
    assert loaded.target.kwargs == {"use_contact_forces": True, "ctrl_cost_weight": 1}
    assert loaded.target.entry_point == gym.spec("Ant-v4").entry_point
    assert u._ctrl_cost_weight == 1 and loaded.env.observation_space.shape == (111,)
    loaded.close()


def test_kwargs_for_a_model_file_are_refused(sink_path):
    with pytest.raises(UserError, match="--kw applies to env ids only"):
        load(str(sink_path), {"a": 1})


# --------------------------------------------------------------------------- --import

REGISTERING_MODULE = """
import gymnasium as gym
from gymnasium.envs.classic_control import CartPoleEnv
from gymnasium.envs.mujoco.inverted_pendulum_v5 import InvertedPendulumEnv


def make_pendulum(**kwargs):
    return InvertedPendulumEnv(**kwargs)


def make_cartpole(**kwargs):
    return CartPoleEnv(**kwargs)


gym.register("TargetsFactory-v0", entry_point=make_pendulum, max_episode_steps=7)
gym.register("TargetsCartPole-v0", entry_point=make_cartpole)
"""


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    """Write a module into an importable folder; its registrations and import are undone."""
    monkeypatch.syspath_prepend(str(tmp_path))
    before_ids, before_modules = set(gym.registry), set(sys.modules)

    def write(name: str, text: str) -> str:
        (tmp_path / f"{name}.py").write_text(text)
        return name

    yield write
    for env_id in set(gym.registry) - before_ids:
        del gym.registry[env_id]
    for name in set(sys.modules) - before_modules:
        del sys.modules[name]


def test_import_registers_users_ids_and_factories_are_checked_once_built(user_module):
    import_modules([user_module("targets_reg_mod", REGISTERING_MODULE)])
    loaded = load("TargetsFactory-v0")
    assert loaded.target.kind == "env" and loaded.target.entry_point is None  # a function
    assert loaded.max_episode_steps == 7 and loaded.model.nq == 2
    loaded.close()
    with pytest.raises(
        UserError,
        match=r"'TargetsCartPole-v0' is not a MuJoCo env \(its env CartPoleEnv holds no MjModel",
    ):
        load("TargetsCartPole-v0")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            None,
            "could not import 'targets_mod' (ModuleNotFoundError: No module named 'targets_mod')",
        ),
        ("raise RuntimeError('boom')", "could not import 'targets_mod' (RuntimeError: boom)"),
        ("def broken(:\n", "could not import 'targets_mod' (SyntaxError"),
    ],
)
def test_import_failures_are_one_line(user_module, text, expected):
    if text is not None:
        user_module("targets_mod", text)
    with pytest.raises(UserError) as err:
        import_modules(["targets_mod"])
    assert expected in str(err.value) and "check that it is on PYTHONPATH" in str(err.value)
    assert "\n" not in str(err.value)


# --------------------------------------------------------------------------- model files


def test_a_model_file_loads_as_mujoco_compiles_it(sink_path):
    loaded = load(str(sink_path))
    reference = mujoco.MjModel.from_xml_path(str(sink_path))
    assert loaded.target.kind == "file" and loaded.target.id == str(sink_path)
    assert loaded.target.kwargs == {} and loaded.target.entry_point is None
    assert loaded.env is None and loaded.frame_skip is None and loaded.max_episode_steps is None
    for n in ("nbody", "njnt", "nq", "nv", "nu", "ngeom", "ntendon", "nsensor"):
        assert getattr(loaded.model, n) == getattr(reference, n), n
    assert loaded.data.qpos.shape == (reference.nq,)
    loaded.close()  # a file has no env to close


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "<mujoco>\n<worldbody>\n<geom size='x'/>\n</worldbody>\n</mujoco>\n",
            ("bad format in attribute 'size'", "line 3"),
        ),
        ("<mujoco><worldbody><body>", ("XML",)),
        ("<mujoco><worldbody><geom type='mesh' mesh='nope'/></worldbody></mujoco>", ("nope",)),
    ],
)
def test_a_file_mujoco_refuses_is_its_message_in_one_line(tmp_path, text, expected):
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(UserError) as err:
        load(str(path))
    message = str(err.value)
    assert message.startswith(f"cannot compile '{path}': ") and "\n" not in message
    assert all(part in message for part in expected), message


def test_missing_files_and_directories(tmp_path):
    with pytest.raises(UserError, match="no such file: .*give an MJCF/URDF path or a registered"):
        load(str(tmp_path / "missing" / "model.xml"))
    (tmp_path / "models.xml").mkdir()
    with pytest.raises(UserError, match="is a directory; give an MJCF/URDF file"):
        load(str(tmp_path / "models.xml"))


def test_includes_and_assets_resolve_relative_to_the_file(tmp_path, monkeypatch):
    (tmp_path / "assets").mkdir()
    (tmp_path / "assets" / "tet.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "arm.xml").write_text(
        '<mujoco><body name="arm" childclass="heavy"><joint name="j"/>'
        '<geom type="mesh" mesh="tet"/></body></mujoco>'
    )
    (tmp_path / "main.xml").write_text(
        '<mujoco><compiler meshdir="assets"/><asset><mesh name="tet" file="tet.obj"/></asset>'
        '<default><default class="heavy"><geom density="5000"/><joint damping="3"/></default></default>'
        '<worldbody><include file="parts/arm.xml"/></worldbody></mujoco>'
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the working directory must not matter
    m = model_report(load(str(tmp_path / "main.xml")).model)
    arm = m.bodies[1]
    assert arm.label == "arm" and arm.geoms[0].type == "mesh" and arm.geoms[0].mesh == "tet"
    assert m.joints[0].damping == (3.0,)
    assert m.counts.nmesh == 1 and arm.mass > 0


def test_urdf_compiles(tmp_path):
    urdf = tmp_path / "two.urdf"
    urdf.write_text(
        '<robot name="two"><link name="a"><inertial><mass value="1"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<link name="b"><inertial><mass value="0.5"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="hinge_ab" type="revolute"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    m = model_report(load(str(urdf)).model)
    assert [j.label for j in m.joints] == ["hinge_ab"] and m.joints[0].type == "hinge"
    assert m.joints[0].range == (-1.0, 1.0)


# --------------------------------------------------------------------------- forked compile

# 16³ bodies from nested <replicate>: MuJoCo compiles this for well over a second.
SLOW = (
    "<mujoco><worldbody><replicate count='16' offset='0.1 0 0'><replicate count='16' offset='0 0.1 0'>"
    "<replicate count='16' offset='0 0 0.1'><body><joint/><geom size='.01'/></body>"
    "</replicate></replicate></replicate></worldbody></mujoco>"
)


@pytest.fixture
def forked(monkeypatch):
    """The pids ``os.fork`` returns to the parent during the test."""
    pids: list[int] = []
    real_fork = os.fork

    def fork() -> int:
        pid = real_fork()
        if pid:
            pids.append(pid)
        return pid

    monkeypatch.setattr(os, "fork", fork)
    return pids


def assert_reaped(pids: list[int]) -> None:
    assert len(pids) == 1
    with pytest.raises(ChildProcessError):  # waited for already: no zombie left behind
        os.waitpid(pids[0], os.WNOHANG)


def test_trial_compile_accepts_a_good_file_and_reports_a_bad_one(sink_path, tmp_path, forked):
    assert trial_compile(str(sink_path)) is None
    assert_reaped(forked)
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><geom size='x'/></worldbody></mujoco>")
    assert "bad format in attribute 'size'" in trial_compile(str(bad))


def test_a_compile_that_takes_too_long_is_stopped(tmp_path, forked):
    path = tmp_path / "slow.xml"
    path.write_text(SLOW)
    t0 = time.perf_counter()
    problem = trial_compile(str(path), timeout=0.05)
    elapsed = time.perf_counter() - t0
    assert problem.startswith("compiling took longer than 0.05 s (stopped)")
    assert elapsed < 1.0  # the child was killed, not waited for
    assert_reaped(forked)
    with pytest.raises(UserError, match=r"cannot compile .*took longer than 0.05 s"):
        load(str(path), compile_timeout=0.05)


def test_a_crash_while_compiling_takes_only_the_child(sink_path, monkeypatch, forked):
    @contextlib.contextmanager
    def crash():
        os.kill(os.getpid(), signal.SIGKILL)  # what a segfault in MuJoCo's C code does
        yield []

    monkeypatch.setattr(modelfile, "mujoco_warnings", crash)  # runs only in the forked child here
    problem = trial_compile(str(sink_path))
    assert problem == f"MuJoCo crashed while compiling it (signal {int(signal.SIGKILL)})"
    assert_reaped(forked)


# --------------------------------------------------------------------------- Loaded


def test_an_env_resets_to_its_seeded_state_repeatably():
    loaded = load("Hopper-v5")
    assert (
        loaded.frame_skip == 4
        and loaded.max_episode_steps == gym.spec("Hopper-v5").max_episode_steps
    )
    loaded.reset(3)
    first = loaded.data.qpos.copy(), loaded.data.qvel.copy()
    loaded.env.step(loaded.env.action_space.sample())
    loaded.reset(3)
    assert np.array_equal(loaded.data.qpos, first[0]) and np.array_equal(loaded.data.qvel, first[1])
    reference = gym.make("Hopper-v5")
    reference.reset(seed=3)
    assert np.array_equal(reference.unwrapped.data.qpos, first[0])
    reference.close()
    loaded.reset(4)
    assert not np.array_equal(loaded.data.qpos, first[0])
    loaded.close()


def test_a_model_file_resets_to_its_default_state_forward_computed(sink_path):
    loaded = load(str(sink_path))
    model, data = loaded.model, loaded.data
    data.qpos[:] += 0.3
    data.qvel[:] = 1.0
    mujoco.mj_step(model, data, nstep=5)
    loaded.reset(0)
    assert np.array_equal(data.qpos, model.qpos0) and not data.qvel.any() and data.time == 0
    fresh = mujoco.MjData(model)
    mujoco.mj_forward(model, fresh)
    np.testing.assert_array_equal(data.xpos, fresh.xpos)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
    np.testing.assert_allclose(data.xpos[base], [0, 0, 1])  # computed, not left at zero


# --------------------------------------------------------------------------- other packages' ids


@pytest.mark.parametrize(
    ("env_id", "expected"),
    [
        (  # installed, not imported: its import (in a child process) registers the id
            "FakeTasks-v0",
            "unknown env id 'FakeTasks-v0' until fakerobots is imported: it is registered by "
            "fakerobots (installed); add `--import fakerobots`.",
        ),
        (  # the package the name points to is installed but registers no such id
            "FakeTask-v0",
            "unknown env id 'FakeTask-v0': fakerobots (installed) does not register it. It "
            "registers FakeTasks-v0, FakeBroken-v0, FakeCartPole-v0, spelled like it. See "
            "`mjinspect list --import fakerobots`.",
        ),
        (  # not installed: named by the id prefixes of families.toml
            "GhostArm-v1",
            "unknown env id 'GhostArm-v1': it is a ghostrobots id by its name, and ghostrobots is "
            'not installed; install it with `pip install "mjinspect[ghost]"` (or `ghostrobots==2`); '
            "pins mujoco==1.0, then add `--import ghostrobots_is_not_installed`.",
        ),
        (  # installed, but its import raises
            "CrashArm-v0",
            "unknown env id 'CrashArm-v0': it is a crashrobots id by its name, and crashrobots is "
            "installed but does not import (RuntimeError: boom).",
        ),
    ],
)
def test_an_unknown_id_names_the_package_and_import_it_needs(fakes, env_id, expected):
    with pytest.raises(UserError) as err:
        resolve_spec(env_id)
    assert str(err.value) == expected
    assert "fakerobots" not in sys.modules and "FakeTasks-v0" not in gym.registry  # asked aside


def test_an_imported_packages_ids_are_offered_only_where_they_build(fakes):
    import_modules(["fakerobots"])
    with pytest.raises(UserError) as err:
        resolve_spec("FakePendulun-v0")
    assert str(err.value).startswith(
        "unknown env id 'FakePendulun-v0'. fakerobots (imported) registers no such id. "
        "Did you mean FakePendulum-v0 (with --import fakerobots)?"
    )


@pytest.mark.parametrize(
    ("env_id", "kwargs", "expected"),
    [
        ("FakeTasks-v0", {}, "'FakeTasks-v0' needs task_name (no default): add --kw task_name=…"),
        (
            "FakeVector-v0",
            {},
            "'FakeVector-v0' is registered as a vector env only (`gymnasium.make_vec`); "
            "mjinspect describes single envs",
        ),
        ("FakePyArm-v0", {}, "'FakePyArm-v0' needs mujoco-py, which no longer builds; use a v4"),
        (
            "FakeBroken-v0",
            {},
            "'FakeBroken-v0' failed to build with its defaults: AssertionError",
        ),
        (
            "FakeTasks-v0",
            {"task_name": "fly"},
            "'FakeTasks-v0' failed to build with {'task_name': 'fly'}: ValueError: no task 'fly'",
        ),
    ],
)
def test_ids_that_cannot_be_built_as_registered_say_why(fakes, env_id, kwargs, expected):
    import_modules(["fakerobots"])
    with pytest.raises(UserError) as err:
        load(env_id, kwargs)
    assert str(err.value).startswith(expected), str(err.value)


def test_a_task_kwarg_builds_the_task(fakes):
    import_modules(["fakerobots"])
    loaded = load("FakeTasks-v0", {"task_name": "swing"})
    assert loaded.model.nu == 1 and loaded.target.kwargs == {"task_name": "swing"}
    loaded.close()


def test_a_family_measured_not_to_build_on_this_mujoco_says_so(fakes, monkeypatch):
    from mjinspect.introspect import families

    installed = families.mujoco_version()
    checks = [
        families.Check("fakerobots", v, 2, 2 - len(f), f, "", "fakerobots 1", "1.4.0", "3.11", "")
        for v, f in (("1.0.0", ()), ("1.5.0", ()), (installed, ("FakeBroken-v0",)))
    ]
    monkeypatch.setattr(families, "compat_checks", lambda: tuple(checks))
    import_modules(["fakerobots"])
    line = 1 + FAKEROBOTS.splitlines().index(
        "    raise AssertionError  # as Gymnasium-Robotics' set_joint_qpos on mujoco >= 3.12"
    )
    with pytest.raises(UserError) as err:
        load("FakeBroken-v0", {})
    assert str(err.value) == (
        f"'FakeBroken-v0' does not build here: Fake robots builds on mujoco 1.0.0–1.5.0 (fails "
        f"on {installed}), measured (mjinspect/data/compat.toml), and mujoco {installed} is "
        "installed; use a venv with mujoco==1.5.0 (AssertionError in make_broken "
        f"({fakes.root.name}/fakerobots.py:{line}))"
    )
    # an id of the family that built on this version fails for its own reason
    with pytest.raises(UserError, match="failed to build with {'task_name': 'fly'}"):
        load("FakeTasks-v0", {"task_name": "fly"})
