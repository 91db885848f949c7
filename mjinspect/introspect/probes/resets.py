"""The reset distribution of an env's state, measured: the env is reset under ``n`` seeds and
each ``qpos``/``qvel`` element's offset from the state its ``reset_model`` starts from
(``init_qpos``/``init_qvel``, Gymnasium's `MujocoEnv` convention) is recorded.

Only an env whose unwrapped object keeps ``init_qpos``, ``init_qvel`` and ``data`` is measured
(Gymnasium's MuJoCo tasks, Adroit); any other gives None, and its reset claims are not judged.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

RESETS = 100


@dataclass(frozen=True)
class ResetSample:
    """Per element of ``qpos`` (``qvel``): the smallest and largest offset from ``init_qpos``
    (``init_qvel``) over ``n`` seeded resets, and the root mean square offset."""

    n: int
    reference: str  # what the offsets are from
    lo: dict[str, tuple[float, ...]]  # "qpos"/"qvel" → per element
    hi: dict[str, tuple[float, ...]]
    rms: dict[str, tuple[float, ...]]


ResetProbe = Callable[[], "ResetSample | None"]


def _once(measure: Callable[[], Any]) -> Callable[[], Any]:
    """``measure`` run on the first call only, its result kept for the next ones."""
    memo: list[Any] = []

    def probe() -> Any:
        if not memo:
            memo.append(measure())
        return memo[0]

    return probe


def make_reset_probe(env_id: str, n: int = RESETS) -> ResetProbe:
    """The probe of ``env_id``'s resets: it builds the env once, on its first call."""
    return _once(lambda: _measure(env_id, n))


def _measure(env_id: str, n: int) -> ResetSample | None:
    import gymnasium
    import numpy as np

    env = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gymnasium.make(env_id)
            raw = env.unwrapped
            if not all(hasattr(raw, a) for a in ("init_qpos", "init_qvel", "data")):
                return None
            init = {"qpos": np.array(raw.init_qpos), "qvel": np.array(raw.init_qvel)}
            rows: dict[str, list[np.ndarray]] = {"qpos": [], "qvel": []}
            for seed in range(n):
                env.reset(seed=seed)
                for f in rows:
                    rows[f].append(np.array(getattr(raw.data, f)) - init[f])
    except Exception:  # noqa: BLE001 - an env that does not build or reset is not measured
        return None
    finally:
        if env is not None:
            with contextlib.suppress(Exception):
                env.close()
    arr = {f: np.stack(v) for f, v in rows.items()}
    return ResetSample(
        n,
        f"{type(raw).__name__}.init_qpos/init_qvel",
        {f: tuple(float(x) for x in a.min(axis=0)) for f, a in arr.items()},
        {f: tuple(float(x) for x in a.max(axis=0)) for f, a in arr.items()},
        {f: tuple(float(x) for x in np.sqrt((a**2).mean(axis=0))) for f, a in arr.items()},
    )


@dataclass(frozen=True)
class StateSample:
    """The state of every element after each of ``n`` seeded resets: per reset, bodies' world
    positions ``xpos`` and orientations ``xquat`` (w, x, y, z), sites' ``site_xpos``, ``qpos``,
    and the goal (``desired_goal``) and achieved goal of a goal-aware observation (None
    without one). ``welded`` names the bodies an active weld ties to a mocap body (what an
    action moving the mocap moves); ``tops`` gives each box geom's world top height and its xy
    extent (centre, half sizes), to find the table under an object."""

    n: int
    bodies: tuple[str, ...]
    sites: tuple[str, ...]
    parents: tuple[int, ...]
    xpos: Any  # (n, nbody, 3)
    xquat: Any  # (n, nbody, 4)
    site_xpos: Any  # (n, nsite, 3)
    qpos: Any  # (n, nq)
    goal: Any | None  # (n, k)
    achieved: Any | None  # (n, k)
    welded: tuple[str, ...]
    tops: tuple[tuple[float, float, float, float, float], ...]  # (top z, cx, cy, hx, hy)


StateProbe = Callable[[], "StateSample | None"]


def make_state_probe(env_id: str, n: int = 30) -> StateProbe:
    """The probe of the element states ``env_id``'s resets give: it builds the env once, on
    its first call; None when the env does not build, reset or hold MuJoCo physics."""
    return _once(lambda: _states(env_id, n))


def _states(env_id: str, n: int) -> StateSample | None:
    import gymnasium
    import mujoco
    import numpy as np

    from mjinspect.introspect.physics import find_physics

    env = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gymnasium.make(env_id)
            phys = find_physics(env.unwrapped)
            if phys is None:
                return None
            m, d = phys.model, phys.data
            rows: dict[str, list[Any]] = {k: [] for k in ("xpos", "xquat", "site", "qpos")}
            goals: list[Any] = []
            achieved: list[Any] = []
            for seed in range(n):
                obs, _ = env.reset(seed=seed)
                rows["xpos"].append(np.array(d.xpos))
                rows["xquat"].append(np.array(d.xquat))
                rows["site"].append(np.array(d.site_xpos))
                rows["qpos"].append(np.array(d.qpos))
                if isinstance(obs, dict) and not isinstance(obs.get("desired_goal", {}), dict):
                    goals.append(np.array(obs["desired_goal"], dtype=float))
                    achieved.append(np.array(obs.get("achieved_goal", ()), dtype=float))
            name = mujoco.mj_id2name
            bodies = tuple(name(m, mujoco.mjtObj.mjOBJ_BODY, i) or "" for i in range(m.nbody))
            sites = tuple(name(m, mujoco.mjtObj.mjOBJ_SITE, i) or "" for i in range(m.nsite))
            welded = tuple(
                bodies[b]
                for i in range(m.neq)
                if m.eq_type[i] == mujoco.mjtEq.mjEQ_WELD
                and m.eq_objtype[i] == mujoco.mjtObj.mjOBJ_BODY
                for a, b in ((m.eq_obj1id[i], m.eq_obj2id[i]), (m.eq_obj2id[i], m.eq_obj1id[i]))
                if m.body_mocapid[a] >= 0 and m.body_mocapid[b] < 0
            )
            tops = tuple(
                (
                    float(d.geom_xpos[g][2] + m.geom_size[g][2]),
                    float(d.geom_xpos[g][0]),
                    float(d.geom_xpos[g][1]),
                    float(m.geom_size[g][0]),
                    float(m.geom_size[g][1]),
                )
                for g in range(m.ngeom)
                if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
                and np.allclose(np.abs(d.geom_xmat[g].reshape(3, 3)), np.eye(3), atol=1e-6)
            )
    except Exception:  # noqa: BLE001 - an env that does not build or reset is not measured
        return None
    finally:
        if env is not None:
            with contextlib.suppress(Exception):
                env.close()
    return StateSample(
        n,
        bodies,
        sites,
        tuple(int(p) for p in m.body_parentid),
        np.stack(rows["xpos"]),
        np.stack(rows["xquat"]),
        np.stack(rows["site"]) if m.nsite else np.zeros((n, 0, 3)),
        np.stack(rows["qpos"]),
        np.stack(goals) if goals else None,
        np.stack(achieved) if achieved else None,
        welded,
        tops,
    )
