"""The scalar loop: a lone run with a joint table, its TD step on Python scalars (for one run,
numpy's per-call overhead would cost more than the arithmetic it carries)."""

from __future__ import annotations

import numpy as np

from mjinspect.agents.common import EpisodeHook
from mjinspect.agents.tabular.run import BLOCK, RunState
from mjinspect.agents.tabular.tables import Tables


def scalar_loop(
    run: RunState,
    tables: Tables,
    *,
    steps: int | None,
    episodes: int | None,
    on_episode: EpisodeHook | None,
) -> None:
    """A lone run with a joint table: the TD step of `joint_td_step` on Python scalars.

    Args:
        run: the run (its env, config, generator and logs).
        tables: its table (a joint one, of one run).
        steps, episodes: the budget (exactly one).
        on_episode: called after each training episode with ``(episode, log)``.
    """
    enc = run.disc.encoder
    key_one, row_one = enc.key_function(), enc.row_one
    mixed = enc.mode == "mixed_radix"
    q = tables.q
    table = list(tables.action_table)  # one row view per joint action: a list lookup per step
    radix = tables.radix
    sarsa = tables.sarsa
    alpha, gamma = run.cfg.alpha, run.cfg.gamma
    env_step = run.env.step
    on_end = None if on_episode is None else (lambda log: on_episode(run.episode, log))
    greedy = tables.greedy_of(0)
    max_steps = -1 if steps is None else steps

    def block() -> tuple[list[float], list[int]]:
        u, rb = run.new_block()
        return u.tolist(), (rb @ radix).tolist()

    def begin() -> tuple[int, int, float]:
        obs, eps, u0, r0 = run.start_episode()
        key = key_one(obs)
        keys.append(key)
        row = row_one(key)
        return row, (int(r0 @ radix) if u0 < eps else int(q[row].argmax())), eps

    u, rj = block()
    keys: list[int] = []
    row, a, eps = begin()
    ret = 0.0
    env_steps = 0
    started = 0
    terms = run.terms
    term_keys = run.term_keys
    rule = run.success
    while True:
        obs, r, te, tr, info = env_step(table[a])
        if term_keys is None:
            run.first_info(info)
            terms, term_keys = run.terms, run.term_keys
        if rule is not None:
            run.tally = rule.update(run.tally, info)
        ret += r
        for k in term_keys:
            terms[k] += info[k]
        env_steps += 1
        p = env_steps % BLOCK
        if p == 0:
            run.log_keys(np.array(keys, dtype=enc.key_dtype))
            keys = []
            u, rj = block()
        key = key_one(obs)
        keys.append(key)
        next_row = key if mixed else row_one(key)
        # choose a' ε-greedily, then move Q(s, a) toward r + γ B (`joint_td_step` on floats)
        nrow = q[next_row]
        g = int(nrow.argmax())
        next_a = rj[p] if u[p] < eps else g
        boot = float(nrow[next_a]) if sarsa else float(nrow[g])
        target = r + (0.0 if te else gamma) * boot
        old = float(q[row, a])
        q[row, a] = old + alpha * (target - old)
        row, a = next_row, next_a
        if te or tr or env_steps == max_steps:
            run.ret, run.length, run.env_steps, run.terms = (
                ret,
                env_steps - started,
                env_steps,
                terms,
            )
            if te or tr:
                run.end_episode(te, on_end)
                if run.eval_due():
                    run.evaluate(greedy)
            if env_steps == max_steps or run.episode == episodes:
                run.log_keys(np.array(keys, dtype=enc.key_dtype))
                return
            row, a, eps = begin()
            ret, started, terms = 0.0, env_steps, run.terms
