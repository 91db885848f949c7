"""The CLI through typer's CliRunner: every error path is one line and exit code 2."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import gymnasium as gym
import mujoco
import pytest
from conftest import one_error_line
from typer.testing import CliRunner

from mjinspect.cli import app

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, list(args))


# One case per kind of UserError; what each message says is tested where it is raised
# (test_targets.py for ids, kwargs, files and --import).
@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["describe", "Antt-v5"], "Did you mean Ant-v5"),
        (["describe", "Ant-v2"], "needs mujoco-py"),
        (["describe", "Ant-v5", "--kw", "ctrl_cost_weigt=1"], "Did you mean 'ctrl_cost_weight'"),
        (["describe", "Ant-v5", "--kw", "ctrl_cost_weight=abc"], "expects float, got str"),
        (["describe", "Ant-v5", "--kw", "novalue"], "write name=value"),
        (["describe", "missing/model.xml"], "no such file"),
        (["describe", "Ant-v5", "--import", "no_such_module_xyz"], "could not import"),
        (["obs", "Ant-v4", "27"], "out of range"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, expected):
    line = one_error_line(run(*args))
    assert expected in line


def test_malformed_mjcf_is_one_line(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco>\n<worldbody>\n<geom size='x'/>\n</worldbody>\n</mujoco>\n")
    assert "bad format in attribute 'size'" in one_error_line(run("describe", str(bad)))


def test_unwritable_output(tmp_path):
    line = one_error_line(
        run("describe", "Ant-v4", "--model-only", "-o", str(tmp_path / "no" / "x.json"))
    )
    assert "does not exist" in line
    assert "is a directory" in one_error_line(
        run("describe", "Ant-v4", "--model-only", "-o", str(tmp_path))
    )
    if os.geteuid() != 0:  # root can write anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        assert "not writable" in one_error_line(run("describe", "Ant-v4", "-o", str(ro / "x.md")))


def test_kwargs_for_a_file_are_refused(sink_path):
    assert "env ids only" in one_error_line(run("describe", str(sink_path), "--kw", "a=1"))


def test_list_shows_every_mujoco_id_and_why_some_do_not_build(monkeypatch, tmp_path):
    monkeypatch.setenv("MJINSPECT_CACHE_DIR", str(tmp_path))  # rows built, not read from a cache
    result = run("list", "--format", "json", "--no-auto-import")
    assert result.exit_code == 0, result.output
    rows = {r["id"]: r for r in json.loads(result.stdout)}
    assert rows["Ant-v5"]["obs_dim"] == 105 and rows["Ant-v4"]["obs_dim"] == 27
    assert rows["Humanoid-v4"]["action_dim"] == 17 and rows["Hopper-v5"]["dt"] == pytest.approx(
        0.008
    )
    assert not rows["Ant-v3"]["buildable"] and "mujoco-py" in rows["Ant-v3"]["reason"]
    assert not rows["Pusher-v4"]["buildable"]
    stock = [r for r in rows.values() if r["family"] == "Gymnasium MuJoCo v4/v5"]
    assert sum(r["buildable"] for r in stock) == 21
    assert "CartPole-v1" not in rows
    text = run("list", "--no-auto-import", "*-v[2345]").stdout
    assert "Ant-v5" in text and "not buildable" in text


def test_describe_file_all_formats(sink_path, tmp_path):
    out = tmp_path / "sink.json"
    result = run("describe", str(sink_path), "--format", "json", "--output", str(out))
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["target"]["kind"] == "file" and data["observation"] is None
    assert [j["type"] for j in data["model"]["joints"]] == ["free", "ball", "slide", "hinge"]
    md = run("describe", str(sink_path), "--format", "markdown")
    assert md.exit_code == 0 and "| 3 | elbow |" in md.stdout and "## Tendons" in md.stdout
    rich = run("describe", str(sink_path))
    assert rich.exit_code == 0 and "slide_x" in rich.stdout and "Body tree" in rich.stdout


def test_names_with_markup_render_inert(tmp_path):
    xml = tmp_path / "evil.xml"
    xml.write_text(
        '<mujoco><worldbody><body name="&lt;script&gt;alert(1)&lt;/script&gt;">'
        '<joint name="a|b*c*_d_[x](y)"/><geom size=".1"/></body></worldbody></mujoco>'
    )
    md = run("describe", str(xml), "--format", "markdown").stdout
    assert "<script>" not in md and "&lt;script&gt;" in md
    assert r"a\|b\*c\*\_d\_\[x\](y)" in md
    rich = run("describe", str(xml)).stdout
    assert "<script>alert(1)</script>" in rich  # shown literally, not swallowed as markup
    assert "[x](y)" in rich


def test_help_for_every_command():
    for command in ("list", "describe", "obs", "schema"):
        result = run(command, "--help")
        assert result.exit_code == 0 and "Usage" in result.stdout
    assert run("--version").stdout.startswith("mjinspect ")


def test_help_texts_show_their_brackets():
    # Help is rich markup: an unescaped "[[sweep]]" would print as "[]". Every command's and
    # option's help must read as written once rich has rendered it.
    import typer
    from rich.text import Text

    def walk(command, path):
        yield path, command.help or ""
        for param in command.params:
            yield f"{path} {param.name}", getattr(param, "help", None) or ""
        for name, sub in getattr(command, "commands", {}).items():
            yield from walk(sub, f"{path} {name}")

    texts = list(walk(typer.main.get_command(app), "mjinspect"))
    assert "mjinspect bench status" in dict(texts)  # the walk reaches the subcommands
    assert any("[sweep]]" in text for _, text in texts)  # the sweep tables are named somewhere
    for where, text in texts:
        assert Text.from_markup(text).plain == text.replace("\\[", "["), where


def test_obs_explains_indices_in_one_line_each():
    result = run("obs", "Ant-v5", "27", "0", "--steps", "300")
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0].startswith("obs[27] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m")
    assert lines[1].startswith("obs[0] = qpos[2]") and "joint root, m" in lines[1]
    table = run("obs", "Hopper-v5", "--steps", "300")
    assert table.exit_code == 0 and "qvel[5]" in table.stdout and "clip [-10, 10]" in table.stdout
    rows = json.loads(run("obs", "Reacher-v5", "--format", "json", "--steps", "100").stdout)
    assert len(rows) == 10 and rows[8]["transform"] == "difference"
    assert rows[8]["field"] == "xpos" and rows[8]["minus"]["entity"] == "target"


def test_obs_of_a_model_file_is_refused(sink_path):
    assert "has no observation" in one_error_line(run("obs", str(sink_path)))


CUSTOM_MODULE = '''
import numpy as np
import gymnasium as gym
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.spaces import Box

XML = """<mujoco><worldbody><body name="pole"><joint name="swing" type="hinge"/>
<geom type="capsule" size=".05" fromto="0 0 0 0 0 1"/></body></worldbody>
<actuator><motor name="push" joint="swing" gear="7" ctrlrange="-1 1"/></actuator></mujoco>"""


class SwingEnv(MujocoEnv):
    metadata = {"render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"], "render_fps": 250}

    def __init__(self, damping_scale: float = 1.0, **kwargs):
        import tempfile, os
        path = os.path.join(tempfile.mkdtemp(), "swing.xml")
        open(path, "w").write(XML)
        space = Box(-np.inf, np.inf, (3,), np.float64)
        super().__init__(path, 2, observation_space=space, **kwargs)

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        reward_up = float(np.cos(self.data.qpos[0]))
        reward_ctrl = -0.1 * float(np.square(action).sum())
        info = {"reward_up": reward_up, "reward_ctrl": reward_ctrl}
        return self._get_obs(), reward_up + reward_ctrl, False, False, info

    def _get_obs(self):
        q = self.data.qpos[0]
        return np.array([np.sin(q), np.cos(q), np.clip(self.data.qvel[0], -2, 2)])

    def reset_model(self):
        self.set_state(self.init_qpos, self.init_qvel)
        return self._get_obs()


gym.register("Swing-v0", entry_point=SwingEnv, max_episode_steps=100)
'''


def test_users_own_mujoco_env_via_import(tmp_path, monkeypatch):
    (tmp_path / "swing_env_mod.py").write_text(CUSTOM_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    result = run(
        "describe", "Swing-v0", "--import", "swing_env_mod", "-f", "json", "--steps", "200"
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    rows = data["observation"]["rows"]
    assert [r["transform"] for r in rows] == ["sin", "cos", "clip"]
    assert rows[2]["clip"] == [-2, 2] and rows[2]["unit"] == "rad/s"
    action = data["action"]["rows"][0]
    assert action["gear"] == [7, 0, 0, 0, 0, 0] and action["target"] == "swing"
    assert action["mapping"] == "ctrl" and data["action"]["identity"]
    assert data["reward"]["sum_check"]["ok"]
    assert {t["key"] for t in data["reward"]["terms"]} == {"reward_up", "reward_ctrl"}
    bad = run("describe", "Swing-v0", "--import", "swing_env_mod", "--kw", "damping_scale=fast")
    assert "expects float" in one_error_line(bad)


# --------------------------------------------------------------------------- other packages' ids


# Every registry error path, on the fake ecosystem package of registry_fakes.py: one line and
# exit code 2 (the whole messages are tested in test_targets.py).
@pytest.mark.parametrize(
    ("args", "expected"),
    [
        # the package that registers an id is imported without --import (and says so)
        (["describe", "FakeTasks-v0"], "needs task_name (no default)"),
        (["describe", "FakeTask-v0"], "fakerobots (imported) registers no such id"),
        (["describe", "GhostArm-v1"], "ghostrobots is not installed; install it with"),
        (["describe", "CrashArm-v0"], "installed but does not import (RuntimeError: boom)"),
        (["describe", "FakeTasks-v0", "--import", "fakerobots"], "needs task_name (no default)"),
        (["obs", "FakeTasks-v0", "--import", "fakerobots"], "add --kw task_name=…"),
        (["describe", "FakeVector-v0", "--import", "fakerobots"], "a vector env only"),
        (["describe", "FakePyArm-v0", "--import", "fakerobots"], "needs mujoco-py"),
        (["diff", "FakeTasks-v0", "Ant-v5", "--import", "fakerobots"], "needs task_name"),
        (["list", "--import", "crashrobots"], "could not import 'crashrobots' (RuntimeError"),
    ],
)
def test_registry_errors_are_one_line_exit_2(fakes, args, expected):
    assert expected in one_error_line(run(*args))


def test_a_family_that_does_not_build_on_this_mujoco_is_one_line(fakes, monkeypatch):
    from mjinspect.introspect import families

    installed = families.mujoco_version()
    bad = families.Check("fakerobots", installed, 1, 0, ("FakeBroken-v0",), "x", "", "", "", "")
    good = families.Check("fakerobots", "1.0.0", 1, 1, (), "", "", "", "", "")
    monkeypatch.setattr(families, "compat_checks", lambda: (good, bad))
    line = one_error_line(run("describe", "FakeBroken-v0", "--import", "fakerobots"))
    assert f"builds on mujoco 1.0.0 (fails on {installed})" in line
    assert f"and mujoco {installed} is installed; use a venv with mujoco==1.0.0" in line


def test_fetch_without_import_names_its_package_not_reacher(monkeypatch, registry_cache):
    monkeypatch.setenv("MJINSPECT_CACHE_DIR", str(registry_cache))
    for env_id in [i for i in gym.registry if i.startswith("Fetch")]:  # whatever ran before
        monkeypatch.delitem(gym.registry, env_id)
    line = one_error_line(run("describe", "FetchReach-v4"))
    assert "`--import gymnasium_robotics`" in line and "Reacher" not in line
    assert ("(installed)" in line) == (importlib.util.find_spec("gymnasium_robotics") is not None)


def test_a_namespaced_id_is_an_id_not_a_missing_file(monkeypatch, registry_cache):
    monkeypatch.setenv("MJINSPECT_CACHE_DIR", str(registry_cache))
    for env_id in [i for i in gym.registry if i.startswith("dm_control/")]:
        monkeypatch.delitem(gym.registry, env_id)
    line = one_error_line(run("describe", "dm_control/cheetah-run-v0"))
    assert "no such file" not in line and "--import shimmy" in line


def _fetch_fails_here() -> bool:
    from mjinspect.introspect import families

    fetch = next(f for f in families.families() if f.name == "fetch")
    return fetch.version_problem("FetchReach-v4", families.mujoco_version()) is not None


@pytest.mark.skipif(
    importlib.util.find_spec("gymnasium_robotics") is None or not _fetch_fails_here(),
    reason="needs gymnasium-robotics on a MuJoCo its Fetch envs are measured not to build on",
)
def test_fetch_on_a_mujoco_it_does_not_build_on_says_which_it_needs(tmp_path):
    # a child process: importing gymnasium_robotics here would register ids other tests do not expect
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "mjinspect",
            "describe",
            "FetchReach-v4",
            "--import",
            "gymnasium_robotics",
        ],
        capture_output=True,
        text=True,
        env={**os.environ, "MJINSPECT_CACHE_DIR": str(tmp_path)},
        timeout=300,
        check=False,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("error: 'FetchReach-v4' does not build here: Gymnasium-Robotics Fetch ")
    assert f"and mujoco {mujoco.__version__} is installed; use a venv with mujoco==3." in line


# A module of the `site` extra that is not installed: `None` in sys.modules makes its import fail.
@pytest.mark.parametrize("module", ["trimesh", "PIL"])
def test_site_build_without_the_site_extra_names_the_extra(tmp_path, monkeypatch, module):
    monkeypatch.setitem(sys.modules, module, None)
    for name in [m for m in sys.modules if m.startswith("mjinspect.render.")]:
        monkeypatch.delitem(sys.modules, name)  # imported again, as in a fresh process
    args = ["site", "build", "--envs", "InvertedPendulum-v5", "--no-versions", "--jobs", "1"]
    line = one_error_line(run(*args, "--out", str(tmp_path / "s"), "--results", str(tmp_path)))
    assert f"{module} is not installed" in line
    assert 'pip install "mjinspect[site]"' in line and "--no-pictures" in line


def test_site_build_names_the_extra_when_a_module_of_it_is_missing_midway(tmp_path, monkeypatch):
    from mjinspect import site

    def missing(*args, **kwargs):
        raise ModuleNotFoundError("No module named 'zensical'", name="zensical")

    monkeypatch.setattr(site, "build_site", missing)
    args = ["site", "build", "--envs", "InvertedPendulum-v5", "--no-pictures"]
    line = one_error_line(run(*args, "--out", str(tmp_path / "s"), "--results", str(tmp_path)))
    assert "zensical is not installed" in line and 'pip install "mjinspect[site]"' in line
