"""The paper's findings judged against the run records: each one *supported*, *not supported* or
*not tested here*, by a rule stated on the paper page and computed from the records alone.

**The rules.** A finding is reduced to differences of means over seeds (one number per run: its
final training return unless the finding says otherwise), each with a two-sided Welch interval
(Student's t with the Welch–Satterthwaite degrees of freedom; runs of different seeds are
independent samples, so no pairing is assumed):

- *A scores more than B* is supported when the 95% interval of mean(A) − mean(B) lies above 0.
- A finding made of several such comparisons that must all hold (*both* algorithms, *every* step
  of the learning-rate grid) is supported when each one's 95% interval is on its claimed side
  (an intersection–union test: no correction is needed, each must hold on its own).
- *A over the α grid* (Q-learning against SARSA, not at one α) compares the mean over the α grid of
  the per-α differences, each α weighted equally, with the Welch interval of that average.
- *Stable across the α grid* (no difference between learning rates) is not supported when some
  pair of learning rates differs: an interval, Bonferroni-adjusted for the number of pairs
  (family-wise 95%), excludes 0; it is supported when none does. With few seeds only large
  differences show: the widest interval says how large a difference could go unseen.
- *A figure the paper prints* (one run's number, the paper gives no spread) is reproduced when it
  lies inside the 95% prediction interval of one new seed of ours, mean ± t·sd·√(1 + 1/n). The
  paper's "average reward" does not say over what; each figure is compared both as an episode
  return and as a mean reward per step (the return over the episode's length) and is matched if
  either interval holds it.

A finding whose runs are not all recorded with at least two seeds each is *not tested here*, and
says which `mjinspect bench` commands record them.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import TYPE_CHECKING, Any

from mjinspect.render import fmt
from mjinspect.site.tasks import task_version

if TYPE_CHECKING:
    from mjinspect.bench import RunRecord
    from mjinspect.site.benchmarks import Benchmarks
    from mjinspect.site.paper import Paper

LEVEL = 0.95  # every interval's level (family-wise for the Bonferroni-adjusted ones)
MIN_SEEDS = 2  # the fewest runs of a setting that give a standard deviation
# The paper's budgets (its Experiments section): 500 episodes of tabular learning, 10 of DDPG.
TABULAR_EPISODES = 500
DDPG_EPISODES = 10
PAPER_ENV_FAMILY = "HalfCheetah"
DEFAULT_ENV = "HalfCheetah-v5"


class Verdict(enum.StrEnum):
    """What the records say of one of the paper's findings."""

    SUPPORTED = "supported"
    NOT_SUPPORTED = "not supported"
    NOT_TESTED = "not tested here"


# --------------------------------------------------------------------------- statistics


def _betainc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b) (Lentz's continued fraction)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    if x > (a + 1.0) / (a + b + 2.0):  # the fraction converges fast on this side only
        return 1.0 - _betainc(b, a, 1.0 - x)
    front = math.exp(
        math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    )
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        for num in (
            m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1)),
        ):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return front * h / a


def t_cdf(t: float, df: float) -> float:
    """P(T ≤ t) for Student's t with ``df`` degrees of freedom (any real df > 0)."""
    if math.isinf(df):
        return NormalDist().cdf(t)
    tail = 0.5 * _betainc(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t > 0 else tail


def t_quantile(p: float, df: float) -> float:
    """The ``p`` quantile of Student's t with ``df`` degrees of freedom (0 < p < 1)."""
    if math.isinf(df):
        return NormalDist().inv_cdf(p)
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < p:
        hi *= 2.0
    for _ in range(200):
        mid = (lo + hi) / 2.0
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2.0


@dataclass(frozen=True)
class Sample:
    """One setting's runs: one number per seed, and what they are."""

    label: str  # "Q-learning, α = 0.5"
    env_id: str
    setting: str  # preset and overrides
    episodes: int | None  # training episodes of each run (None if they differ)
    discretization: dict[str, Any] | None  # k_obs, k_act, obs_bounds, obs_clip; None: DDPG
    seeds: tuple[int, ...]
    values: tuple[float, ...]

    @property
    def n(self) -> int:
        """Runs (seeds)."""
        return len(self.values)

    @property
    def mean(self) -> float:
        """The mean over seeds."""
        return math.fsum(self.values) / len(self.values)

    @property
    def sd(self) -> float | None:
        """The sample standard deviation over seeds (None for one seed)."""
        if self.n < 2:
            return None
        m = self.mean
        return math.sqrt(math.fsum((v - m) ** 2 for v in self.values) / (self.n - 1))

    @property
    def var_of_mean(self) -> float:
        """sd² / n, the squared standard error of the mean."""
        return (self.sd or 0.0) ** 2 / self.n


@dataclass(frozen=True)
class Difference:
    """mean(a) − mean(b) (or the mean of several such over strata) with its Welch interval."""

    label: str
    pairs: tuple[tuple[Sample, Sample], ...]  # (a, b) per stratum; one pair for a plain difference
    estimate: float
    low: float
    high: float
    df: float
    level: float  # the interval's own level (above LEVEL when Bonferroni-adjusted)
    claimed: str  # "> 0", "< 0" or "= 0": the side the finding claims

    @property
    def holds(self) -> bool:
        """Whether the interval is on the claimed side (contains 0, for "= 0")."""
        if self.claimed == "> 0":
            return self.low > 0
        if self.claimed == "< 0":
            return self.high < 0
        return self.low <= 0 <= self.high

    @property
    def side(self) -> str:
        """Where the interval lies: ``above 0``, ``below 0`` or ``contains 0``."""
        if self.low > 0:
            return "above 0"
        if self.high < 0:
            return "below 0"
        return "contains 0"

    @property
    def seeds(self) -> tuple[int, ...]:
        """The runs behind each side: a's and b's seed counts, stratum by stratum."""
        return tuple(n for a, b in self.pairs for n in (a.n, b.n))


def difference(
    label: str,
    pairs: Sequence[tuple[Sample, Sample]],
    *,
    claimed: str,
    level: float = LEVEL,
) -> Difference:
    """The mean over ``pairs`` of mean(a) − mean(b), each pair weighted equally, with a two-sided
    Welch interval at ``level`` (Welch–Satterthwaite degrees of freedom over every sample)."""
    k = len(pairs)
    estimate = math.fsum(a.mean - b.mean for a, b in pairs) / k
    parts = [(s.var_of_mean, s.n) for pair in pairs for s in pair]
    var = math.fsum(v for v, _ in parts) / k**2
    denominator = math.fsum(v**2 / (n - 1) for v, n in parts)
    df = math.fsum(v for v, _ in parts) ** 2 / denominator if denominator > 0 else math.inf
    half = t_quantile(0.5 + level / 2.0, df) * math.sqrt(var) if var > 0 else 0.0
    return Difference(
        label, tuple(pairs), estimate, estimate - half, estimate + half, df, level, claimed
    )


@dataclass(frozen=True)
class FigureCheck:
    """One number the paper prints against our runs' 95% prediction interval for one seed."""

    label: str  # "first episode"
    printed: str  # the paper's number, verbatim
    reading: str  # "episode return" or "mean reward per step"
    sample: Sample
    low: float
    high: float

    @property
    def value(self) -> float:
        """The printed number."""
        return float(self.printed)

    @property
    def holds(self) -> bool:
        """Whether the paper's number lies inside the interval."""
        return self.low <= self.value <= self.high


def prediction_interval(sample: Sample, *, level: float = LEVEL) -> tuple[float, float]:
    """Where one new seed's value falls with probability ``level``: mean ± t·sd·√(1 + 1/n)."""
    sd = sample.sd or 0.0
    half = t_quantile(0.5 + level / 2.0, sample.n - 1) * sd * math.sqrt(1.0 + 1.0 / sample.n)
    return sample.mean - half, sample.mean + half


# --------------------------------------------------------------------------- findings


@dataclass(frozen=True)
class Finding:
    """One of the paper's findings, as the paper states it and as our records judge it."""

    key: str
    phrase: str  # the finding in the paper's words (part of the quote)
    quote: str  # the paper's sentence, from mjinspect/data/paper.toml (verbatim)
    where: str  # where in the paper: its section and line of paper.tex
    claim: str  # what is tested, in our words
    measure: str  # the number taken from each run
    rule: str  # the rule that decides the verdict
    env_id: str
    verdict: Verdict
    differences: tuple[Difference, ...] = ()
    figures: tuple[FigureCheck, ...] = ()
    missing: tuple[str, ...] = ()  # the runs it needs that are not recorded (with ≥ 2 seeds)
    commands: tuple[str, ...] = ()  # what records them

    @property
    def fewest_seeds(self) -> int | None:
        """The fewest seeds of a setting it compares (None if it compares none)."""
        return min((s.n for s in self.samples), default=None)

    @property
    def most_seeds(self) -> int | None:
        """The most seeds of a setting it compares (None if it compares none)."""
        return max((s.n for s in self.samples), default=None)

    @property
    def samples(self) -> tuple[Sample, ...]:
        """Every sample it compares, once each, in order."""
        seen: dict[tuple[str, str], Sample] = {}
        for d in self.differences:
            for pair in d.pairs:
                for s in pair:
                    seen.setdefault((s.label, s.setting), s)
        for f in self.figures:
            seen.setdefault((f.sample.label, f.sample.setting), f.sample)
        return tuple(seen.values())


@dataclass(frozen=True)
class Spec:
    """How one finding is found in paper.toml and located in paper.tex."""

    key: str
    phrase: str  # the finding's words, verbatim: picks the one quote of paper.toml holding them
    section: str  # the LaTeX section the sentence is in ("abstract" for the abstract)
    line: int  # its line in paper.tex
    detail: str  # where in the section


SPECS = (
    Spec(
        "stochastic",
        "Q-learning has extremely stochastic behavior, whereas SARSA exhibits "
        "more stable behavior over time",
        "Experiments",
        822,
        "the observations on Figure 10, 1st item",
    ),
    Spec(
        "alpha-one",
        "for a learning rate of 1 they perform poorly",
        "Experiments",
        823,
        "the observations on Figure 10, 2nd item",
    ),
    Spec(
        "q-rises",
        "Q-learning performance improves as the learning rate rises until the "
        "learning rate reaches one",
        "Experiments",
        824,
        "the observations on Figure 10, 3rd item",
    ),
    Spec(
        "sarsa-stable",
        "SARSA's performance is rather stable across all learning rates",
        "Experiments",
        824,
        "the observations on Figure 10, 3rd item",
    ),
    Spec(
        "q-beats-sarsa",
        "Over a large number of episodes, Q-learning outscored SARSA",
        "abstract",
        63,
        "its 4th sentence",
    ),
    Spec(
        "ddpg-beats-both",
        "DDPG outperformed both in a small number of episodes",
        "abstract",
        63,
        "its 4th sentence",
    ),
    Spec(
        "ddpg-figures-32-16",
        "the average rewards begin with -1200 and after 10 episodes amounted to -300",
        "Experiments",
        897,
        "the paragraph after the DDPG parameters",
    ),
    Spec(
        "ddpg-figures-deep",
        "an initial average reward of -0.621 and converged to -0.401",
        "Experiments",
        897,
        "the paragraph after the DDPG parameters",
    ),
    Spec(
        "ddpg-deep-better",
        "The latter architecture [32, 64, 32, 16] comparatively performed much better",
        "Experiments",
        897,
        "the paragraph after the DDPG parameters",
    ),
)

ALGO_NAMES = {"qlearning": "Q-learning", "sarsa": "SARSA", "ddpg": "DDPG"}
_DISCRETIZATION = ("k_obs", "k_act", "obs_bounds", "obs_clip")


def quote_for(spec: Spec, source: Paper) -> str:
    """The one quote of ``source`` that contains the spec's phrase.

    Raises:
        ValueError: none or several do (paper.toml and this module disagree).
    """
    quotes = [*source.tabular_quotes, *(d.quote for d in source.ddpg)]
    found = [q for q in quotes if spec.phrase in q]
    if len(found) != 1:
        raise ValueError(f"{len(found)} quotes of paper.toml contain {spec.phrase!r}, not 1")
    return found[0]


def where_text(spec: Spec) -> str:
    """``Experiments, the observations on Figure 10, 1st item (paper.tex line 822)``."""
    section = "Abstract" if spec.section == "abstract" else f"Section {spec.section}"
    return f"{section}, {spec.detail} (paper.tex line {spec.line})"


def final_training_return(record: RunRecord) -> float | None:
    """The mean return of the last 10% of training episodes (`mjinspect.bench`'s)."""
    from mjinspect.bench import final_train_return

    return final_train_return(record)


def final_training_spread(record: RunRecord) -> float | None:
    """The standard deviation of the returns of the last 10% of training episodes: how much one
    episode's return differs from the next once exploration is at its floor."""
    from mjinspect.bench.summary import FINAL_FRACTION

    returns = record.episodes.returns
    n = max(2, math.ceil(FINAL_FRACTION * len(returns)))
    if len(returns) < n:
        return None
    tail = returns[-n:]
    m = math.fsum(tail) / n
    return math.sqrt(math.fsum((v - m) ** 2 for v in tail) / (n - 1))


def episode_return(index: int, *, per_step: bool = False) -> Callable[[RunRecord], float | None]:
    """The return of training episode ``index`` (0-based), or its mean reward per step."""

    def value(record: RunRecord) -> float | None:
        ep = record.episodes
        if len(ep.returns) <= index:
            return None
        return ep.returns[index] / ep.lengths[index] if per_step else ep.returns[index]

    return value


class _Runs:
    """The HalfCheetah groups of one env id that repeat the paper's settings, by what they are."""

    def __init__(self, bench: Benchmarks, env_id: str) -> None:
        task = bench.tasks.get(env_id)
        self.env_id = env_id
        self.groups = [] if task is None else [r.group for r in task.rows if not r.group.env_kwargs]

    def tabular(self, algo: str, alpha: float) -> Any:
        """The `paper` preset's group of ``algo`` at ``alpha`` (500 episodes), or None."""
        for g in self.groups:
            if (
                g.algo == algo
                and g.preset == "paper"
                and set(g.overrides) <= {"alpha"}
                and g.budget.episodes == TABULAR_EPISODES
                and g.budget.steps is None
                and float(g.records[0].config.get("alpha", math.nan)) == alpha
            ):
                return g
        return None

    def ddpg(self, preset: str) -> Any:
        """The DDPG group of ``preset`` with no overrides over the paper's 10 episodes, or None."""
        for g in self.groups:
            if (
                g.algo == "ddpg"
                and g.preset == preset
                and not g.overrides
                and g.budget.episodes == DDPG_EPISODES
                and g.budget.steps is None
            ):
                return g
        return None


def _sample(label: str, group: Any, value: Callable[[RunRecord], float | None]) -> Sample | None:
    """``group``'s runs measured by ``value``; None without a group or with fewer than 2 values."""
    if group is None:
        return None
    pairs = [(r.seed, value(r)) for r in group.records]
    pairs = [(s, v) for s, v in pairs if v is not None and math.isfinite(v)]
    if len(pairs) < MIN_SEEDS:
        return None
    episodes = {len(r.episodes.returns) for r in group.records}
    config = group.records[0].config
    disc = {k: config[k] for k in _DISCRETIZATION} if "k_obs" in config else None
    return Sample(
        label=label,
        env_id=group.env_id,
        setting=group.setting,
        episodes=episodes.pop() if len(episodes) == 1 else None,
        discretization=disc,
        seeds=tuple(s for s, _ in pairs),
        values=tuple(v for _, v in pairs),
    )


def _alpha_text(alpha: float) -> str:
    return f"α = {fmt.num(alpha)}"


@dataclass(frozen=True)
class PaperJudgement:
    """The paper's findings judged, and the constants of the rules, for the page to state."""

    findings: tuple[Finding, ...]
    level: float = LEVEL
    min_seeds: int = MIN_SEEDS
    tabular_episodes: int = TABULAR_EPISODES
    ddpg_episodes: int = DDPG_EPISODES

    def count(self, verdict: str) -> int:
        """How many findings have ``verdict``."""
        return sum(f.verdict == verdict for f in self.findings)


def judge_paper(bench: Benchmarks, source: Paper) -> PaperJudgement:
    """Every finding of the paper judged against the records (`paper_findings`)."""
    return PaperJudgement(paper_findings(bench, source))


def paper_findings(bench: Benchmarks, source: Paper) -> tuple[Finding, ...]:
    """Every finding of ``SPECS`` judged on each HalfCheetah env id with records of the paper's
    settings (HalfCheetah-v5 when there are none, where they are then not tested)."""
    env_ids = sorted(
        env_id
        for env_id in bench.tasks
        if (task_version(env_id) or ("",))[0] == PAPER_ENV_FAMILY
        and any(
            _Runs(bench, env_id).tabular(a, x) is not None
            for a in ("qlearning", "sarsa")
            for x in source.tabular_alphas
        )
        | any(_Runs(bench, env_id).ddpg(d.preset) is not None for d in source.ddpg)
    ) or [DEFAULT_ENV]
    return tuple(judge(spec, source, _Runs(bench, e)) for e in env_ids for spec in SPECS)


_FINAL = "final training return (the mean return of a run's last 10% of training episodes)"
Measure = Callable[["RunRecord"], float | None]


@dataclass(frozen=True)
class _Judged:
    """What one finding's function returns: the claim as tested, and what it compared."""

    claim: str
    measure: str
    rule: str
    differences: tuple[Difference, ...] = ()
    figures: tuple[FigureCheck, ...] = ()


class _Context:
    """The runs of one env id, the paper's grid, and the settings a finding found missing."""

    def __init__(self, source: Paper, runs: _Runs) -> None:
        self.source = source
        self.runs = runs
        self.alphas = tuple(sorted(source.tabular_alphas))
        self.missing: list[str] = []

    def tab(self, algo: str, alpha: float, value: Measure = final_training_return) -> Any:
        """``algo``'s runs at ``alpha`` measured by ``value`` (None, and noted, if missing)."""
        label = f"{ALGO_NAMES[algo]}, {_alpha_text(alpha)}"
        s = _sample(label, self.runs.tabular(algo, alpha), value)
        if s is None:
            self.missing.append(f"{label} ({TABULAR_EPISODES} episodes)")
        return s

    def ddpg(self, d: Any, value: Measure = final_training_return, what: str = "") -> Any:
        """The runs of the paper's DDPG architecture ``d`` measured by ``value``."""
        s = _sample(f"DDPG {list(d.hidden)}{what}", self.runs.ddpg(d.preset), value)
        if s is None:
            self.missing.append(f"DDPG {d.preset} ({DDPG_EPISODES} episodes)")
        return s

    def commands(self, *, tabular: bool, ddpg: bool) -> tuple[str, ...]:
        """The commands that record the paper's tabular sweep and/or its DDPG runs."""
        env = self.runs.env_id
        out = []
        if tabular:
            grid = ",".join(fmt.num(a) for a in self.alphas)
            out += [
                f"mjinspect bench --algo {algo} --env {env} --preset paper --grid alpha={grid} "
                "--seeds 0,1,2"
                for algo in ("qlearning", "sarsa")
            ]
        if ddpg:
            out += [
                f"mjinspect bench --algo ddpg --env {env} --preset {d.preset} "
                f"--episodes {DDPG_EPISODES} --seeds 0,1,2"
                for d in self.source.ddpg
            ]
        return tuple(out)


def _over_grid(c: _Context, value: Measure, claim: str, measure: str) -> _Judged:
    """Q-learning − SARSA, the mean over the α grid, claimed above 0."""
    pairs = [(c.tab("qlearning", a, value), c.tab("sarsa", a, value)) for a in c.alphas]
    rule = (
        "supported if the 95% Welch interval of the mean over the α grid of "
        "[Q-learning − SARSA] (each α weighted equally) lies above 0"
    )
    if c.missing:
        return _Judged(claim, measure, rule)
    d = difference("Q-learning − SARSA, mean over the α grid", pairs, claimed="> 0")
    return _Judged(claim, measure, rule, (d,))


def _stochastic(c: _Context) -> _Judged:
    claim = (
        "Q-learning's return varies more from one episode to the next than SARSA's, over the "
        "paper's α grid"
    )
    measure = (
        "the standard deviation of a run's returns over its last 10% of training episodes, "
        "where ε has reached its floor"
    )
    return _over_grid(c, final_training_spread, claim, measure)


def _q_beats_sarsa(c: _Context) -> _Judged:
    claim = "Q-learning's return is higher than SARSA's, over the paper's α grid"
    return _over_grid(c, final_training_return, claim, _FINAL)


def _alpha_one(c: _Context) -> _Judged:
    claim = (
        "both algorithms score lower at α = 1 than at α = 0.5 (that α = 0.5 is sub-optimal "
        "cannot be tested: no optimum is known)"
    )
    rule = (
        "supported if, for each algorithm, the 95% Welch interval of [α = 1 − α = 0.5] lies below 0"
    )
    out = []
    for algo in ("qlearning", "sarsa"):
        one, half = c.tab(algo, 1.0), c.tab(algo, 0.5)
        if one is not None and half is not None:
            label = f"{ALGO_NAMES[algo]}: α = 1 − α = 0.5"
            out.append(difference(label, [(one, half)], claimed="< 0"))
    return _Judged(claim, _FINAL, rule, tuple(out))


def _q_rises(c: _Context) -> _Judged:
    below = [a for a in c.alphas if a < 1.0]
    top = fmt.num(below[-1]) if below else "-"
    claim = f"Q-learning's return rises with α from one α of the grid to the next, up to α = {top}"
    rule = (
        "supported if every step up the grid below α = 1 has a 95% Welch interval of "
        "[higher α − lower α] above 0"
    )
    samples = [c.tab("qlearning", a) for a in below]
    if c.missing:
        return _Judged(claim, _FINAL, rule)
    steps = zip(below, below[1:], samples, samples[1:], strict=False)
    out = tuple(
        difference(
            f"Q-learning: {_alpha_text(hi)} − {_alpha_text(lo)}", [(s_hi, s_lo)], claimed="> 0"
        )
        for lo, hi, s_lo, s_hi in steps
    )
    return _Judged(claim, _FINAL, rule, out)


def _sarsa_stable(c: _Context) -> _Judged:
    claim = "SARSA's return does not depend on α: no two learning rates of the grid differ"
    samples = [c.tab("sarsa", a) for a in c.alphas]
    m = len(c.alphas) * (len(c.alphas) - 1) // 2
    level = 1.0 - (1.0 - LEVEL) / max(1, m)
    rule = (
        f"not supported if any of the {m} pairwise differences between learning rates has a "
        f"Welch interval excluding 0 at level {fmt.num(level)} (Bonferroni: family-wise 95%); "
        "supported if none does"
    )
    if c.missing:
        return _Judged(claim, _FINAL, rule)
    out = tuple(
        difference(
            f"SARSA: {_alpha_text(b)} − {_alpha_text(a)}", [(sb, sa)], claimed="= 0", level=level
        )
        for i, (a, sa) in enumerate(zip(c.alphas, samples, strict=True))
        for b, sb in zip(c.alphas[i + 1 :], samples[i + 1 :], strict=True)
    )
    return _Judged(claim, _FINAL, rule, out)


def _ddpg_beats_both(c: _Context) -> _Judged:
    claim = (
        f"DDPG after the paper's {DDPG_EPISODES} episodes scores more than Q-learning and SARSA "
        f"after {TABULAR_EPISODES}, each at its best α of the grid (by mean; the choice favours "
        "the tabular agents), for each of the paper's two architectures"
    )
    measure = _FINAL + "; for DDPG over 10 episodes that is the 10th episode"
    rule = (
        "supported if every one of the four differences [DDPG architecture − best-α tabular "
        "agent] has a 95% Welch interval above 0"
    )
    tabular = [[c.tab(algo, a) for a in c.alphas] for algo in ("qlearning", "sarsa")]
    nets = [(d, c.ddpg(d)) for d in c.source.ddpg]
    if c.missing:
        return _Judged(claim, measure, rule)
    out = []
    for d, net in nets:
        for samples in tabular:
            best = max(samples, key=lambda s: s.mean)
            label = f"DDPG {list(d.hidden)} − {best.label}"
            out.append(difference(label, [(net, best)], claimed="> 0"))
    return _Judged(claim, measure, rule, tuple(out))


def _ddpg_figures(c: _Context, d: Any) -> _Judged:
    claim = (
        f"DDPG {list(d.hidden)}'s first training episode scores {d.first} and its 10th "
        f"{d.after_ten}"
    )
    measure = (
        "the return of the 1st and of the 10th training episode, and each over its length (the "
        "mean reward per step)"
    )
    rule = (
        "supported if each of the paper's two numbers lies inside our 95% prediction interval "
        "for one run, read as an episode return or as a mean reward per step"
    )
    checks = []
    numbers = (("1st episode", d.first, 0), ("10th episode", d.after_ten, DDPG_EPISODES - 1))
    for label, printed, index in numbers:
        for reading, per_step in (("episode return", False), ("mean reward per step", True)):
            s = c.ddpg(d, episode_return(index, per_step=per_step), f", {label}")
            if s is not None:
                low, high = prediction_interval(s)
                checks.append(FigureCheck(label, printed, reading, s, low, high))
    return _Judged(claim, measure, rule, figures=() if c.missing else tuple(checks))


def _ddpg_deep_better(c: _Context) -> _Judged:
    shallow, deep = c.source.ddpg[0], c.source.ddpg[-1]
    a_name, b_name = list(deep.hidden), list(shallow.hidden)
    claim = (
        f"DDPG {a_name} scores more than {b_name} at the end of the paper's {DDPG_EPISODES} "
        "episodes"
    )
    rule = f"supported if the 95% Welch interval of [{a_name} − {b_name}] lies above 0"
    last = episode_return(DDPG_EPISODES - 1)
    a, b = c.ddpg(deep, last, ", 10th episode"), c.ddpg(shallow, last, ", 10th episode")
    if a is None or b is None:
        return _Judged(claim, "the return of the 10th training episode", rule)
    d = difference(f"DDPG {a_name} − {b_name}", [(a, b)], claimed="> 0")
    return _Judged(claim, "the return of the 10th training episode", rule, (d,))


def judge(spec: Spec, source: Paper, runs: _Runs) -> Finding:
    """One finding of the paper judged on ``runs`` (one env id's groups)."""
    c = _Context(source, runs)
    quote = quote_for(spec, source)
    tabular, ddpg = True, False
    if spec.key == "stochastic":
        j = _stochastic(c)
    elif spec.key == "alpha-one":
        j = _alpha_one(c)
    elif spec.key == "q-rises":
        j = _q_rises(c)
    elif spec.key == "sarsa-stable":
        j = _sarsa_stable(c)
    elif spec.key == "q-beats-sarsa":
        j = _q_beats_sarsa(c)
    elif spec.key == "ddpg-beats-both":
        j, ddpg = _ddpg_beats_both(c), True
    elif spec.key in ("ddpg-figures-32-16", "ddpg-figures-deep"):
        arch = next(d for d in source.ddpg if d.quote == quote)
        j, tabular, ddpg = _ddpg_figures(c, arch), False, True
    elif spec.key == "ddpg-deep-better":
        j, tabular, ddpg = _ddpg_deep_better(c), False, True
    else:
        raise ValueError(f"no rule for the finding {spec.key!r}")
    if c.missing:
        verdict = Verdict.NOT_TESTED
    elif j.figures:
        matched: dict[str, bool] = {}
        for f in j.figures:  # a number is matched if either reading's interval holds it
            matched[f.label] = matched.get(f.label, False) or f.holds
        verdict = Verdict.SUPPORTED if all(matched.values()) else Verdict.NOT_SUPPORTED
    else:
        held = all(x.holds for x in j.differences)
        verdict = Verdict.SUPPORTED if held else Verdict.NOT_SUPPORTED
    return Finding(
        key=spec.key,
        phrase=spec.phrase,
        quote=quote,
        where=where_text(spec),
        claim=j.claim,
        measure=j.measure,
        rule=j.rule,
        env_id=runs.env_id,
        verdict=verdict,
        differences=() if c.missing else j.differences,
        figures=() if c.missing else j.figures,
        missing=tuple(dict.fromkeys(c.missing)),
        commands=c.commands(tabular=tabular, ddpg=ddpg) if c.missing else (),
    )
