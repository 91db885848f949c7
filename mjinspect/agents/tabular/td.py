"""The temporal-difference core of Q-learning and SARSA (see `mjinspect.agents.tabular`): the
ε-greedy choice and the TD step of a batch of runs on their stacked tables, joint or factored.

`mjinspect.agents.tabular.scalar.scalar_loop` makes the joint step of a lone run on Python
scalars, with the same float operations in the same order.
"""

from __future__ import annotations

import numpy as np


def joint_select(
    q: np.ndarray, rows: np.ndarray, explore: np.ndarray, rand: np.ndarray
) -> np.ndarray:
    """ε-greedy joint actions of a batch of rows.

    Args:
        q: ``(total_rows x n_actions)`` float32 stacked tables.
        rows: ``(n,)`` rows of ``q``.
        explore: ``(n,)`` bool, take ``rand`` instead of the greedy action.
        rand: ``(n,)`` int random joint actions.

    Returns:
        ``(n,)`` int64 actions.
    """
    return np.where(explore, rand, q[rows].argmax(axis=1))


def joint_td_step(
    q: np.ndarray,
    rows: np.ndarray,
    actions: np.ndarray,
    reward: np.ndarray,
    discount: np.ndarray,
    next_rows: np.ndarray,
    explore: np.ndarray,
    rand: np.ndarray,
    alpha: np.ndarray,
    *,
    sarsa: bool,
    run_index: np.ndarray | None = None,
) -> np.ndarray:
    """One TD step of ``n`` runs with joint action tables, updating ``q`` in place.

    ``Q(s, a) ← Q(s, a) + α (r + discount · B - Q(s, a))`` with ``B = max_a Q(s', a)``
    (Q-learning) or ``Q(s', a')`` (SARSA), ``a'`` drawn ε-greedily from ``Q(s', ·)`` before the
    update. The arithmetic is float64; the table stores the result rounded to float32.

    The gathers, the greedy choice and the scatter are numpy calls over all runs; the few
    float operations per run are done on Python floats (in the same order as numpy would do
    them, so the results are the same floats), because for the handful of runs of a sweep a
    numpy call costs more than the arithmetic it carries.

    Args:
        q: ``(total_rows x n_actions)`` float32 stacked tables (run ``i`` owns its own rows).
        rows, actions: ``(n,)`` the pairs ``(s, a)`` that were taken.
        reward: ``(n,)`` rewards (a sequence of floats).
        discount: ``(n,)`` γ of each run, or 0 where the step terminated the episode.
        next_rows: ``(n,)`` rows of the next states ``s'``.
        explore, rand: ``(n,)`` the ε-greedy draws for ``a'`` (see `joint_select`).
        alpha: ``(n,)`` learning rates.
        sarsa: bootstrap on ``Q(s', a')`` instead of ``max_a Q(s', a)``.
        run_index: ``np.arange(n)``, if the caller keeps one (saves an allocation per call).

    Returns:
        ``(n,)`` the next actions ``a'``.
    """
    nxt = q[next_rows]
    greedy = nxt.argmax(axis=1)
    next_actions = np.where(explore, rand, greedy)
    ar = np.arange(nxt.shape[0]) if run_index is None else run_index
    boot = nxt[ar, next_actions if sarsa else greedy].tolist()
    old = q[rows, actions].tolist()
    q[rows, actions] = [
        o + al * (r + d * b - o)
        for o, al, r, d, b in zip(old, alpha, reward, discount, boot, strict=True)
    ]
    return next_actions


def factored_select(
    q: np.ndarray, rows: np.ndarray, explore: np.ndarray, rand: np.ndarray
) -> np.ndarray:
    """ε-greedy per-dimension actions: ``q`` ``(total_rows x m x k)``, ``rand`` ``(n x m)``."""
    return np.where(explore[:, None], rand, q[rows].argmax(axis=2))


def factored_td_step(
    q: np.ndarray,
    rows: np.ndarray,
    actions: np.ndarray,
    reward: np.ndarray,
    discount: np.ndarray,
    next_rows: np.ndarray,
    explore: np.ndarray,
    rand: np.ndarray,
    alpha: np.ndarray,
    *,
    sarsa: bool,
    run_index: np.ndarray | None = None,
) -> np.ndarray:
    """`joint_td_step` for factored tables ``q`` ``(total_rows x m x k)`` float32.

    ``actions`` and ``rand`` are ``(n x m)`` bucket indices; ``explore`` is ``(n,)``. Every
    ``Q_i(s, a_i)`` moves toward ``r + discount · mean_i B_i``, with ``B_i = max_k Q_i(s', k)``
    or ``Q_i(s', a'_i)``.

    Returns:
        ``(n x m)`` the next actions.
    """
    nxt = q[next_rows]
    greedy = nxt.argmax(axis=2)
    next_actions = np.where(explore[:, None], rand, greedy)
    pick = next_actions if sarsa else greedy
    boot = np.take_along_axis(nxt, pick[:, :, None], axis=2)[:, :, 0].mean(axis=1, dtype=np.float64)
    target = reward + discount * boot
    dims = np.arange(q.shape[1])
    old = q[rows[:, None], dims, actions]
    q[rows[:, None], dims, actions] = old + alpha[:, None] * (target[:, None] - old)
    return next_actions
