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


def make_reset_probe(env_id: str, n: int = RESETS) -> ResetProbe:
    """The probe of ``env_id``'s resets: it builds the env once, on its first call."""
    memo: list[ResetSample | None] = []

    def probe() -> ResetSample | None:
        if not memo:
            memo.append(_measure(env_id, n))
        return memo[0]

    return probe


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
