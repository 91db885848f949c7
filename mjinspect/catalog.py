"""The catalogue of registered MuJoCo env ids behind ``mjinspect list``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from mjinspect.errors import UserError
from mjinspect.report import CatalogRow
from mjinspect.targets import load_env, mujoco_env_ids


def _dim(space: gym.Space) -> int | None:
    shape = getattr(space, "shape", None)
    return int(np.prod(shape)) if shape is not None else None


def env_catalog() -> list[CatalogRow]:
    """Every registered MuJoCo env id, built once to read its sizes (or why it does not build)."""
    rows = []
    for env_id in mujoco_env_ids():
        spec = gym.spec(env_id)
        entry = spec.entry_point if isinstance(spec.entry_point, str) else None
        try:
            env = load_env(env_id, {})
        except UserError as exc:
            rows.append(
                CatalogRow(
                    env_id,
                    False,
                    str(exc),
                    None,
                    None,
                    None,
                    None,
                    None,
                    None,
                    spec.max_episode_steps,
                    entry,
                )
            )
            continue
        u = env.unwrapped
        rows.append(
            CatalogRow(
                id=env_id,
                buildable=True,
                reason=None,
                obs_dim=_dim(env.observation_space),
                action_dim=_dim(env.action_space),
                nbody=int(u.model.nbody),
                njnt=int(u.model.njnt),
                nu=int(u.model.nu),
                dt=float(u.dt),
                max_episode_steps=spec.max_episode_steps,
                entry_point=entry,
            )
        )
        env.close()
    return rows
