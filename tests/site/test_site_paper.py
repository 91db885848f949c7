"""The paper page: each of the paper's findings judged against run records by a stated rule.

The records here are made up, so the right verdict is known: a world where the paper is right, one
where Q-learning does worse than SARSA, and one without SARSA runs. The statistics are checked
against Student's t tables, and the page's tables against "one value per cell".
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from mjinspect.agents.registry import Budget
from mjinspect.bench.record import Episodes, RunRecord, Timing, Versions, write_record
from mjinspect.render.markdown import render
from mjinspect.site import claims
from mjinspect.site.benchmarks import load_benchmarks
from mjinspect.site.pages import static_assets
from mjinspect.site.paper import (
    PAPER_SOURCE,
    Affiliation,
    Author,
    citation,
    paper,
    paper_citation,
    paper_rows,
)

ENV = "HalfCheetah-v5"
SEEDS = (0, 1, 2)
ALPHAS = (0.01, 0.05, 0.1, 0.5, 1.0)
DISCRETIZATION = {"k_obs": 2, "k_act": 2, "obs_bounds": "minmax", "obs_clip": 25.0}


def _record(algo: str, preset: str, seed: int, returns: list[float], **config) -> RunRecord:
    """A run record of ``returns`` (one per 1000-step episode)."""
    n = len(returns)
    overrides = {"alpha": config["alpha"]} if "alpha" in config else {}
    key = f"{algo}-{preset}-{config.get('alpha', '')}-{seed}".replace(".", "_")
    return RunRecord(
        key=key,
        env_id=ENV,
        env_kwargs={},
        algo=algo,
        preset=preset,
        overrides=overrides,
        seed=seed,
        budget=Budget(episodes=n, steps=None),
        config={"algo": algo, **config},
        command="test",
        versions=Versions(python="3", mujoco="4", gymnasium="1", numpy="2", mjinspect="0"),
        env_steps=1000 * n,
        episodes=Episodes(
            returns=tuple(returns),
            lengths=(1000,) * n,
            terminated=(False,) * n,
            env_steps=tuple(1000 * (i + 1) for i in range(n)),
            reward_terms={},
        ),
        evaluations=(),
        notes={},
        timing=Timing(
            wall_time_s=1.0,
            env_steps_per_s=None,
            peak_rss_bytes=0,
            lockstep_runs=1,
            finished_at="2026-01-01T00:00:00Z",
        ),
    )


def _tabular(algo: str, alpha: float, level: float, wobble: float) -> list[RunRecord]:
    """Three seeds whose final training returns are level − 1, level, level + 1 and whose
    episodes alternate ± ``wobble`` about them."""
    out = []
    for seed in SEEDS:
        v = level + seed - 1
        returns = [v + (wobble if i % 2 else -wobble) for i in range(claims.TABULAR_EPISODES)]
        out.append(_record(algo, "paper", seed, returns, alpha=alpha, **DISCRETIZATION))
    return out


def _ddpg(preset: str, hidden: list[int], first: float, last: float) -> list[RunRecord]:
    """Three seeds of 10 episodes from ``first`` to ``last`` (± 10 over the seeds)."""
    out = []
    for seed in SEEDS:
        off = 10.0 * (seed - 1)
        returns = [first + (last - first) * i / 9 + off for i in range(claims.DDPG_EPISODES)]
        out.append(_record("ddpg", preset, seed, returns, hidden=hidden))
    return out


def _judged(tmp_path: Path, records: list[RunRecord]) -> dict[str, claims.Finding]:
    results = tmp_path / "results"
    for r in records:
        write_record(results / r.env_id / r.algo / f"{r.key}.json", r)
    bench = load_benchmarks(results, None)
    found = claims.judge_paper(bench, paper()).findings
    assert {f.env_id for f in found} == {ENV}
    return {f.key: f for f in found}


# Where the paper is right but for α = 1 with SARSA (the paper says SARSA is stable everywhere
# and also poor at α = 1: both cannot hold); DDPG's numbers are the paper's, as episode returns
# for [32, 16] and per step (× 1000 steps) for the deeper net.
Q_LEVELS = {0.01: 0.0, 0.05: 100.0, 0.1: 200.0, 0.5: 300.0, 1.0: -500.0}


def _paper_world() -> list[RunRecord]:
    records = []
    for a in ALPHAS:
        records += _tabular("qlearning", a, Q_LEVELS[a], wobble=50.0)
        records += _tabular("sarsa", a, -100.0, wobble=5.0)
    records += _ddpg("paper", [32, 16], -1200.0, -300.0)
    records += _ddpg("paper_deep", [32, 64, 32, 16], -621.0, -401.0)
    return records


def test_a_world_where_the_paper_is_right_supports_its_findings(tmp_path):
    found = _judged(tmp_path, _paper_world())
    supported = {k for k, f in found.items() if f.verdict is claims.Verdict.SUPPORTED}
    assert supported == {
        "stochastic",  # Q's episodes swing ± 50, SARSA's ± 5
        "q-rises",
        "sarsa-stable",
        "q-beats-sarsa",
        "ddpg-figures-32-16",
        "ddpg-figures-deep",
    }
    # DDPG's last episode (-300, -401) is below Q-learning's best α (300) and SARSA's (-100):
    # the opposite of the claim, and the intervals say so
    beats = found["ddpg-beats-both"]
    assert beats.verdict is claims.Verdict.NOT_SUPPORTED
    assert {d.side for d in beats.differences} == {"below 0"}
    assert [d.label for d in beats.differences][:2] == [
        "DDPG [32, 16] − Q-learning, α = 0.5",
        "DDPG [32, 16] − SARSA, α = 0.01",  # every SARSA α ties: the first is the best
    ]
    # SARSA is flat, so not lower at α = 1: one of the two comparisons fails
    one = found["alpha-one"]
    assert one.verdict is claims.Verdict.NOT_SUPPORTED
    assert [d.holds for d in one.differences] == [True, False]
    # the deeper net ends at -401 per episode, below -300: not "much better"
    assert found["ddpg-deep-better"].verdict is claims.Verdict.NOT_SUPPORTED
    # the effect and its interval: Q − SARSA over the grid = mean(Q levels) + 100 = 120
    (d,) = found["q-beats-sarsa"].differences
    assert d.estimate == pytest.approx(120.0)
    assert d.low > 0 and d.seeds == (3,) * 10
    # the stable-SARSA rule compares every pair of learning rates, Bonferroni-adjusted
    stable = found["sarsa-stable"].differences
    assert len(stable) == 10 and all(x.level == pytest.approx(0.995) for x in stable)
    # the paper's -1200 is an episode return here; -0.621 a mean reward per step
    figures = {(x.label, x.reading): x.holds for x in found["ddpg-figures-deep"].figures}
    assert figures[("1st episode", "mean reward per step")]
    assert not figures[("1st episode", "episode return")]


def test_a_world_where_q_learning_does_worse_refutes_it(tmp_path):
    records = []
    for a in ALPHAS:
        records += _tabular("qlearning", a, -200.0, wobble=5.0)
        records += _tabular("sarsa", a, -100.0, wobble=50.0)
    found = _judged(tmp_path, records)
    q = found["q-beats-sarsa"]
    assert q.verdict is claims.Verdict.NOT_SUPPORTED
    (d,) = q.differences
    assert d.estimate == pytest.approx(-100.0) and d.side == "below 0"
    assert found["stochastic"].verdict is claims.Verdict.NOT_SUPPORTED
    assert found["q-rises"].verdict is claims.Verdict.NOT_SUPPORTED  # flat: no step up holds
    # no DDPG runs: its findings are not tested, and say how to record them
    ddpg = found["ddpg-beats-both"]
    assert ddpg.verdict is claims.Verdict.NOT_TESTED and ddpg.differences == ()
    assert f"mjinspect bench --algo ddpg --env {ENV} --preset paper_deep --episodes 10" in (
        " ".join(ddpg.commands)
    )


def test_findings_without_their_runs_are_not_tested_and_name_the_commands(tmp_path):
    records = []
    for a in ALPHAS:
        records += _tabular("qlearning", a, Q_LEVELS[a], wobble=5.0)
    records += _ddpg("paper", [32, 16], -1200.0, -300.0)
    records += _ddpg("paper_deep", [32, 64, 32, 16], -300.0, -100.0)
    found = _judged(tmp_path, records)
    for key in ("stochastic", "alpha-one", "sarsa-stable", "q-beats-sarsa", "ddpg-beats-both"):
        f = found[key]
        assert f.verdict is claims.Verdict.NOT_TESTED, key
        assert any("SARSA" in m for m in f.missing)
        assert any("--algo sarsa" in c and "--grid alpha=0.01,0.05,0.1,0.5,1" in c
                   for c in f.commands)  # fmt: skip
    # what needs only Q-learning or only DDPG is judged
    assert found["q-rises"].verdict is claims.Verdict.SUPPORTED
    assert found["ddpg-deep-better"].verdict is claims.Verdict.SUPPORTED  # -100 against -300
    # one seed is not enough for an interval
    one_seed = [r for r in records if r.algo != "ddpg" or r.seed == 0 or r.preset == "paper_deep"]
    found = _judged(tmp_path / "one", one_seed)
    assert found["ddpg-figures-32-16"].verdict is claims.Verdict.NOT_TESTED
    assert found["ddpg-figures-32-16"].missing == ("DDPG paper (10 episodes)",)


def test_no_records_at_all_leave_every_finding_untested(tmp_path):
    bench = load_benchmarks(tmp_path / "none", None)
    found = claims.judge_paper(bench, paper())
    assert found.count("not tested here") == len(claims.SPECS) == len(found.findings)
    assert all(f.commands and f.env_id == ENV for f in found.findings)


# --------------------------------------------------------------------------- statistics


@pytest.mark.parametrize(
    ("p", "df", "table"),
    [  # two-sided 95% and 99% critical values of Student's t (any statistics table)
        (0.975, 1, 12.706),
        (0.975, 2, 4.303),
        (0.975, 3, 3.182),
        (0.975, 5, 2.571),
        (0.975, 10, 2.228),
        (0.975, 30, 2.042),
        (0.995, 4, 4.604),
        (0.995, 20, 2.845),
        (0.975, math.inf, 1.960),
    ],
)
def test_t_quantiles_match_the_tables(p, df, table):
    assert claims.t_quantile(p, df) == pytest.approx(table, abs=5e-4)
    assert claims.t_quantile(1 - p, df) == pytest.approx(-table, abs=5e-4)


def test_t_quantiles_of_fractional_df_lie_between_their_neighbours():
    for df in (1.5, 2.5, 4.96, 12.4):
        below = claims.t_quantile(0.975, math.floor(df))
        above = claims.t_quantile(0.975, math.ceil(df))
        assert above < claims.t_quantile(0.975, df) < below


def test_welch_interval_by_hand():
    def sample(values):
        return claims.Sample("x", ENV, "s", 1, None, tuple(range(len(values))), tuple(values))

    a, b = sample([1.0, 2.0, 3.0]), sample([4.0, 5.0, 6.0, 7.0])
    d = claims.difference("a − b", [(a, b)], claimed="< 0")
    va, vb = 1.0 / 3, (5.0 / 3) / 4  # sd² / n
    df = (va + vb) ** 2 / (va**2 / 2 + vb**2 / 3)
    half = claims.t_quantile(0.975, df) * math.sqrt(va + vb)
    assert d.estimate == -3.5 and d.df == pytest.approx(df)
    assert (d.low, d.high) == (pytest.approx(-3.5 - half), pytest.approx(-3.5 + half))
    assert d.holds and d.side == "below 0"
    low, high = claims.prediction_interval(b)
    assert high - 5.5 == pytest.approx(claims.t_quantile(0.975, 3) * math.sqrt(5 / 3 * 1.25))


# --------------------------------------------------------------------------- the quotes


def _paper_tex() -> Path | None:
    root = Path(__file__).resolve().parents[2]
    for base in (root.parent, root.parent.parent):  # the repository or a worktree beside it
        path = base / "shared" / "seed" / "paper.tex"
        if path.is_file():
            return path
    return None


def test_every_finding_quotes_paper_toml_once_and_says_where_paper_tex_has_it():
    source = paper()
    tex = _paper_tex()
    lines = tex.read_text().splitlines() if tex is not None else None
    for spec in claims.SPECS:
        quote = claims.quote_for(spec, source)
        assert spec.phrase in quote
        if lines is None:
            continue
        # the quote is the paper's sentence (paper.toml keeps it verbatim), on the stated line
        assert quote in lines[spec.line - 1], spec.key
        heads = [(i, x) for i, x in enumerate(lines[: spec.line]) if x.startswith("\\section{")]
        if spec.section == "abstract":
            assert "\\begin{abstract}" in lines[: spec.line] and not heads, spec.key
        else:
            assert heads[-1][1] == f"\\section{{{spec.section}}}", spec.key
    if lines is None:
        pytest.skip("paper.tex is not beside the repository: only paper.toml was checked")


# --------------------------------------------------------------------------- the page


NUMBER = re.compile(r"^(-?\d+(\.\d+)?(e-?\d+)?%?|-|n/a)$")


def _tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """(header cells, body rows of cells) of every Markdown table."""
    out, lines = [], text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("|") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            rows = []
            for body in lines[i + 2 :]:
                if not body.startswith("|"):
                    break
                rows.append(_cells(body))
            out.append((_cells(line), rows))
    return out


def _cells(line: str) -> list[str]:
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]


def test_the_page_states_the_rules_and_has_one_value_per_cell(tmp_path):
    records = _paper_world()
    results = tmp_path / "results"
    for r in records:
        write_record(results / r.env_id / r.algo / f"{r.key}.json", r)
    bench = load_benchmarks(results, None)
    source = paper()
    tabular, ddpg = paper_rows(bench, source)
    page = render(
        "site/paper.md.j2",
        cheetah=None,
        tabular=tabular,
        ddpg=ddpg,
        judged=claims.judge_paper(bench, source),
        title=source.title,
        cite=paper_citation(),
    )
    assert "Welch–Satterthwaite" in page and "Bonferroni" in page and "prediction interval" in page
    assert "6 supported, 3 not supported, 0 not tested here" in page
    assert "(paper.tex line 63)" in page
    numeric = {"#", "seeds", "episodes", "mean of the measure", "± sd", "difference of means",
               "interval low", "interval high", "interval level", "our mean",
               "prediction interval low", "prediction interval high", "final training return",
               "final evaluation return", "1st episode return", "10th episode return",
               "paper: first episodes", "paper: after 10 episodes", "paper's number", "α",
               "seeds per setting"}  # fmt: skip
    tables = _tables(page)
    assert len(tables) >= 10
    for header, rows in tables:
        for row in rows:
            assert len(row) == len(header), row
            for name, cell in zip(header, row, strict=True):
                assert not re.search(r"\d ± \d", cell), (name, cell)  # no "mean ± sd" cells
                if name in numeric:
                    assert NUMBER.match(cell), (name, cell)
    # the tabular table: Q-learning at α = 1, one number per column
    row = next(r for h, rows in tables if h[:2] == ["α", "algorithm"] for r in rows
               if r[:2] == ["1", "Q-learning"])  # fmt: skip
    assert row[4:8] == ["500", "3", "-500", "1"]


# --------------------------------------------------------------------------- the citation


def test_the_citation_is_read_from_the_shipped_paper_tex_which_is_the_seeds():
    cite = paper_citation()
    assert cite.title == (
        "Exploring reinforcement learning techniques for discrete and continuous control tasks "
        "in the MuJoCo environment"
    )
    assert cite.title == paper().title  # paper.toml's title is the source's
    assert cite.authors == (
        Author("Vaddadi Sai Rahul", ("1",)),
        Author("Debajyoti Chakraborty", ("1",)),
    )
    assert cite.affiliations == (
        Affiliation(
            "1",
            (
                "Northeastern University",
                "360 Huntington Avenue",
                "Boston, Massachusetts 02115",
                "vaddadi.s@northeastern.edu,",
                "chakraborty.de@northeastern.edu",
            ),
        ),
    )
    shipped = static_assets()[PAPER_SOURCE]  # the site ships the source it links
    tex = _paper_tex()
    if tex is None:
        pytest.skip("paper.tex is not beside the repository: the shipped copy was not compared")
    assert shipped == tex.read_bytes()


def test_citation_reads_nested_braces_marks_and_several_affiliations():
    tex = r"""\title{A {\em nested}\\title}
\author{ Ann One \textsuperscript{\rm 1,2}, Bo Two\textsuperscript{2} \\ }
\affiliations{ \textsuperscript{\rm 1}Uni A\\ Street 1\\ \textsuperscript{2}Lab B\\ }"""
    cite = citation(tex)
    assert cite.title == r"A {\em nested} title"
    assert cite.authors == (Author("Ann One", ("1,2",)), Author("Bo Two", ("2",)))
    assert cite.affiliations == (
        Affiliation("1", ("Uni A", "Street 1")),
        Affiliation("2", ("Lab B",)),
    )
    with pytest.raises(ValueError, match="affiliations"):
        citation(r"\title{x}\author{y}")


def test_the_paper_page_cites_the_paper_and_links_its_source():
    source = paper()
    bench = load_benchmarks(Path("/nonexistent-results"), None)
    tabular, ddpg = paper_rows(bench, source)
    page = render(
        "site/paper.md.j2",
        cheetah=None,
        tabular=tabular,
        ddpg=ddpg,
        judged=claims.judge_paper(bench, source),
        title=source.title,
        cite=paper_citation(),
    )
    assert (
        '!!! quote "The paper"\n'
        "    By Vaddadi Sai Rahul<sup>1</sup>, Debajyoti Chakraborty<sup>1</sup>. *Exploring "
        "reinforcement learning techniques for discrete and continuous control tasks in the "
        "MuJoCo environment*. [Its LaTeX source (`paper.tex`)](assets/mjinspect/paper.tex), "
        "from which this citation is read.\n\n"
        "    <sup>1</sup>Northeastern University<br>360 Huntington Avenue<br>Boston, "
        "Massachusetts 02115<br>vaddadi.s@northeastern.edu,<br>chakraborty.de@northeastern.edu\n\n"
        '!!! note "Which numbers are whose"\n'
    ) in page
