"""Learning-curve plots (PNG): mean ± one standard deviation over seeds, training and evaluation.

Takes plain data (`CurveSet`: per-seed series of env steps and returns), so the bench report and
the site draw the same plot without this module knowing what a run record is. Per seed, training
returns are smoothed by a moving average over ``max(1, episodes // 50)`` episodes; each seed's
curve is interpolated onto a common env-step grid over the steps every seed reached; the line is
the mean over seeds and the band ± one sample standard deviation. A setting gets a line only when
every one of its runs has that curve. Where a setting measures success (its family is judged by
it), a third panel draws the evaluation success rate (0 to 1) the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

BAND_POINTS = 200  # points of the common env-step grid


@dataclass(frozen=True)
class Series:
    """One run's curve: ``values[i]`` at ``steps[i]`` env steps (steps increasing)."""

    steps: Sequence[float]
    values: Sequence[float]


@dataclass(frozen=True)
class CurveSet:
    """The curves of one setting over its seeds, and its legend label."""

    label: str
    runs: int  # runs of the setting: with fewer curves than runs, that panel leaves it out
    train: tuple[Series, ...]  # raw training returns per episode (smoothed here)
    evaluation: tuple[Series, ...]  # mean evaluation return per evaluation point
    success: tuple[Series, ...] = ()  # evaluation success rate per evaluation point, if measured


@dataclass(frozen=True)
class Band:
    """Mean and standard deviation over seeds on a common env-step grid."""

    steps: np.ndarray
    mean: np.ndarray
    std: np.ndarray


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Moving average over ``window`` values; the first ``window - 1`` average what there is."""
    if window <= 1 or values.size < window:
        return values
    kernel = np.ones(window) / window
    head = np.cumsum(values[: window - 1]) / np.arange(1, window)
    return np.concatenate((head, np.convolve(values, kernel, mode="valid")))


def band(curves: Sequence[tuple[np.ndarray, np.ndarray]], points: int = BAND_POINTS) -> Band:
    """Mean and std of per-seed curves ``(x, y)`` on a common grid over the shared x range."""
    lo = max(float(x[0]) for x, _ in curves)
    hi = min(float(x[-1]) for x, _ in curves)
    grid = np.linspace(lo, hi, points) if hi > lo else np.array([hi])
    ys = np.stack([np.interp(grid, x, y) for x, y in curves])
    std = ys.std(axis=0, ddof=1) if len(curves) > 1 else np.zeros_like(grid)
    return Band(grid, ys.mean(axis=0), std)


def _arrays(series: Series) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(series.steps, dtype=np.float64), np.asarray(series.values, dtype=np.float64)


def plot_learning_curves(sets: Sequence[CurveSet], title: str, path: Path) -> None:
    """Draw training (left) and evaluation (right) curves of ``sets`` into the PNG ``path``."""
    from matplotlib.figure import Figure

    judged = any(s.success for s in sets)
    fig = Figure(figsize=(15 if judged else 10, 4), dpi=110)
    axes = fig.subplots(1, 3 if judged else 2)
    ax_train, ax_eval = axes[0], axes[1]
    ax_eval.sharey(ax_train)
    for s in sets:
        train = []
        for series in s.train:
            x, y = _arrays(series)
            train.append((x, smooth(y, max(1, y.size // 50))))
        evals = [_arrays(series) for series in s.evaluation]
        panels = [(ax_train, train), (ax_eval, evals)]
        if judged:
            panels.append((axes[2], [_arrays(series) for series in s.success]))
        for ax, curves in panels:
            if len(curves) == s.runs and curves:
                b = band(curves)
                (line,) = ax.plot(b.steps, b.mean, label=s.label)
                ax.fill_between(
                    b.steps, b.mean - b.std, b.mean + b.std, color=line.get_color(), alpha=0.2
                )
    ax_train.set_title("training return (smoothed)")
    ax_eval.set_title("greedy / deterministic evaluation return")
    if judged:
        axes[2].set_title("evaluation success rate")
        axes[2].set_ylim(-0.05, 1.05)
    for ax in axes:
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
    ax_train.set_ylabel("episode return")
    ax_train.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
