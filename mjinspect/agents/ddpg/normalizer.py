"""Running mean and std normalisation of observations and goals, as OpenAI baselines' HER does.

baselines' ``her/normalizer.py`` keeps the sum, the sum of squares and the count of everything it
has seen, and normalises ``v`` as ``clip((v − mean) / std, −clip, clip)`` with
``std = sqrt(max(eps², E[v²] − E[v]²))`` (population std, at least ``eps``); its ``her/ddpg.py``
clips raw values to ``±clip_obs`` before updating the statistics and before normalising. Defaults:
``eps = 0.01``, ``clip = 5``, ``clip_obs = 200`` (baselines' ``her/experiment/config.py``).
"""

from __future__ import annotations

import numpy as np


class Normalizer:
    """Running statistics of ``size``-wide rows and the normalisation they give.

    Args:
        size: row width.
        eps: least std.
        clip: normalised values are clipped to ±this.
        clip_raw: raw values are clipped to ±this first.

    Attributes:
        total, total_sq: sums of the clipped rows and of their squares, float64, ``(size,)``.
        count: rows seen.
        mean, std: float32 ``(size,)``, recomputed by every ``update`` (0 and 1 before the first).
    """

    def __init__(
        self, size: int, *, eps: float = 0.01, clip: float = 5.0, clip_raw: float = 200.0
    ) -> None:
        self.size = int(size)
        self.eps, self.clip, self.clip_raw = float(eps), float(clip), float(clip_raw)
        self.total = np.zeros(self.size, dtype=np.float64)
        self.total_sq = np.zeros(self.size, dtype=np.float64)
        self.count = 0
        self.mean = np.zeros(self.size, dtype=np.float32)
        self.std = np.ones(self.size, dtype=np.float32)

    def update(self, rows: np.ndarray) -> None:
        """Add ``rows`` (``(n x size)``) to the statistics and recompute mean and std."""
        x = np.asarray(rows, dtype=np.float64).reshape(-1, self.size)
        x = np.clip(x, -self.clip_raw, self.clip_raw)
        self.total += x.sum(axis=0)
        self.total_sq += np.square(x).sum(axis=0)
        self.count += x.shape[0]
        self.recompute()

    def recompute(self) -> None:
        """Mean and std from the sums (after ``update`` or after the sums are restored)."""
        if self.count == 0:
            self.mean[:], self.std[:] = 0.0, 1.0
            return
        mean = self.total / self.count
        var = self.total_sq / self.count - np.square(mean)
        self.mean[:] = mean
        self.std[:] = np.sqrt(np.maximum(self.eps**2, var))

    def normalize(self, rows: np.ndarray, *, out: np.ndarray | None = None) -> np.ndarray:
        """``clip((clip(rows, ±clip_raw) − mean) / std, ±clip)`` as float32 (into ``out``)."""
        if out is None:
            out = np.empty(np.shape(rows), dtype=np.float32)
        np.clip(rows, -self.clip_raw, self.clip_raw, out=out)
        out -= self.mean
        out /= self.std
        np.clip(out, -self.clip, self.clip, out=out)
        return out

    def state(self) -> tuple[np.ndarray, np.ndarray, int]:
        """The sums and count, copied (what a checkpoint keeps)."""
        return self.total.copy(), self.total_sq.copy(), self.count

    def load(self, state: tuple[np.ndarray, np.ndarray, int]) -> None:
        """Restore ``state()``'s sums and count."""
        self.total[:], self.total_sq[:], self.count = state[0], state[1], int(state[2])
        self.recompute()
