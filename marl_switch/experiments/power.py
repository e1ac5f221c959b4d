"""How many seeds a comparison needs: a power analysis for Welch's two-sample t-test.

A learned agent's score is one number per seed (its mean greedy reward over the held-out
evaluation episodes), so two agents are compared by Welch's t-test over seeds
(``stats.welch``). Given the seed-level standard deviations of the two agents and the
difference worth detecting, ``seeds_needed`` is the smallest number of seeds per variant at
which a two-sided test at level ``alpha`` rejects with probability ``power``. The
probability is computed exactly for the t statistic under the alternative: with n seeds
each, T is noncentral t with noncentrality delta / sqrt((s_a^2 + s_b^2) / n) and the
Welch-Satterthwaite degrees of freedom (treating the standard deviations as known, the
usual planning approximation), and both tails count.

The difference to detect is max(0.05 m, half the switching headroom), the
headroom being the reward the reference controllers of ``marl-switch diagnose`` leave
between the best single camera and the oracle (``switching_headroom``).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from scipy import stats as scipy_stats

from marl_switch.experiments.stats import ALPHA

MIN_DIFFERENCE = 0.05
"""Smallest reward difference (m) worth detecting, whatever the headroom."""
POWER = 0.8
MAX_SEEDS = 10_000
"""Search limit of ``seeds_needed`` (a larger answer means: not feasible by seeds)."""


def welch_df(sd_a: float, sd_b: float, n: int, n_b: int | None = None) -> float:
    """Welch-Satterthwaite degrees of freedom of samples of n (and ``n_b``, default n) with these
    standard deviations."""
    n_b = n if n_b is None else n_b
    va, vb = sd_a**2 / n, sd_b**2 / n_b
    if va + vb == 0:
        return float(n + n_b - 2)
    return (va + vb) ** 2 / (va**2 / (n - 1) + vb**2 / (n_b - 1))


def welch_power(
    difference: float, sd_a: float, sd_b: float, n: int, alpha: float = ALPHA, *, n_b: int | None = None
) -> float:
    """Probability that a two-sided Welch test at ``alpha`` with n seeds of a and ``n_b`` of b
    (default: n of each) rejects when the true difference of means is ``difference``."""
    n_b = n if n_b is None else n_b
    if n < 2 or n_b < 2:
        raise ValueError(f"n must be >= 2 seeds per variant, got {n} and {n_b}")
    scale = math.sqrt(sd_a**2 / n + sd_b**2 / n_b)
    if scale == 0:
        return 1.0 if difference != 0 else alpha
    df = welch_df(sd_a, sd_b, n, n_b)
    critical = float(scipy_stats.t.ppf(1 - alpha / 2, df))
    shift = abs(difference) / scale
    upper = float(scipy_stats.nct.sf(critical, df, shift))
    lower = float(scipy_stats.nct.cdf(-critical, df, shift))
    return upper + lower


def seeds_needed(difference: float, sd_a: float, sd_b: float, *, alpha: float = ALPHA, power: float = POWER) -> int:
    """Smallest n (seeds per variant, >= 2) with ``welch_power`` >= ``power``; MAX_SEEDS + 1 if none."""
    if difference <= 0:
        raise ValueError(f"difference must be > 0, got {difference!r}")
    if sd_a < 0 or sd_b < 0:
        raise ValueError(f"standard deviations must be >= 0, got {sd_a!r}, {sd_b!r}")
    if not (0 < alpha < 1 and 0 < power < 1):
        raise ValueError(f"alpha and power must be in (0, 1), got {alpha!r}, {power!r}")
    low, high = 2, 2
    while welch_power(difference, sd_a, sd_b, high, alpha) < power:  # power grows with n: bracket, then bisect
        if high > MAX_SEEDS:
            return MAX_SEEDS + 1
        low, high = high, high * 2
    while low < high:
        middle = (low + high) // 2
        if welch_power(difference, sd_a, sd_b, middle, alpha) >= power:
            high = middle
        else:
            low = middle + 1
    return high


def detectable_difference(
    n: int,
    sd_a: float,
    sd_b: float,
    *,
    n_b: int | None = None,
    alpha: float = ALPHA,
    power: float = POWER,
    tolerance: float = 1e-6,
) -> float:
    """Smallest true difference of means that ``n`` seeds of a and ``n_b`` of b (default: n of each)
    detect with probability ``power`` (two-sided Welch at ``alpha``): what a "no difference" at these
    seeds rules out. ``welch_power`` grows with the difference, so it is found by bisection."""
    n_b = n if n_b is None else n_b
    if n < 2 or n_b < 2:
        raise ValueError(f"n must be >= 2 seeds per variant, got {n} and {n_b}")
    if sd_a < 0 or sd_b < 0 or sd_a + sd_b == 0:
        raise ValueError(f"standard deviations must be >= 0 and not both 0, got {sd_a!r}, {sd_b!r}")
    low, high = 0.0, math.sqrt(sd_a**2 + sd_b**2)
    while welch_power(high, sd_a, sd_b, n, alpha, n_b=n_b) < power:
        low, high = high, 2 * high
    while high - low > tolerance * high:
        middle = (low + high) / 2
        if welch_power(middle, sd_a, sd_b, n, alpha, n_b=n_b) >= power:
            high = middle
        else:
            low = middle
    return high


def normal_approximation(
    difference: float, sd_a: float, sd_b: float, *, alpha: float = ALPHA, power: float = POWER
) -> float:
    """The textbook n = (z_(1-alpha/2) + z_power)^2 (s_a^2 + s_b^2) / delta^2 (a cross-check: the
    t-based answer is this plus one or two seeds for small n)."""
    z = float(scipy_stats.norm.ppf(1 - alpha / 2) + scipy_stats.norm.ppf(power))
    return z**2 * (sd_a**2 + sd_b**2) / difference**2


def switching_headroom(reference_rewards: Mapping[str, float], cameras: Sequence[str] = ("head", "hand")) -> float:
    """Reward (m) between the best single-camera reference controller and the oracle: what a
    switch between the cameras could at most add to the best camera. Keys are the reference
    controllers' names (``oracle`` and each of ``cameras``, the perception controllers)."""
    return reference_rewards["oracle"] - max(reference_rewards[name] for name in cameras)


def difference_to_detect(headroom: float | None) -> float:
    """max(MIN_DIFFERENCE, headroom / 2); MIN_DIFFERENCE when no headroom is known."""
    return MIN_DIFFERENCE if headroom is None else max(MIN_DIFFERENCE, headroom / 2)


@dataclass(frozen=True, kw_only=True)
class PowerPlan:
    """The calculation, with its inputs, as the results page prints it."""

    seed_scores: dict[str, list[float]]
    """Per variant, one score per seed (mean greedy reward over its evaluation episodes)."""
    pooled_over: tuple[str, ...]
    """The agents whose variances are pooled."""
    pooled_sd: float
    """sqrt of the mean of those agents' seed-level variances (each with n - 1)."""
    headroom: float | None
    difference: float
    seeds: int
    """Seeds per agent at ``alpha`` and ``power`` for ``difference`` with ``pooled_sd`` on both sides."""
    normal_seeds: float
    pooled_df: int
    """Degrees of freedom of ``pooled_sd``: the sum over the pooled agents of seeds - 1."""
    sd_interval: tuple[float, float]
    """95 % interval of the true seed-level standard deviation given ``pooled_sd`` (chi-square)."""
    seeds_interval: tuple[int, int]
    """``seeds`` at the two ends of ``sd_interval``: how uncertain the seed count itself is."""
    alpha: float = ALPHA
    power: float = POWER
    source: str = ""
    """Where the seed scores come from (said on the page)."""
    difference_source: str = ""
    """What a given ``difference`` is (said on the page); empty: max(MIN_DIFFERENCE, headroom / 2)."""

    def markdown(self) -> str:
        lines = [
            f"Seed-level spread from {self.source}:",
            "",
            "| variant | seeds | reward per seed (m) | standard deviation over seeds (m) "
            "| seeds needed with this spread on both sides |",
            "|---|---|---|---|---|",
        ]
        for agent, scores in self.seed_scores.items():
            sd = statistics.stdev(scores)
            alone = seeds_needed(self.difference, sd, sd, alpha=self.alpha, power=self.power) if sd > 0 else 2
            values = ", ".join(f"{v:.3f}" for v in scores)
            lines.append(f"| {agent} | {len(scores)} | {values} | {sd:.4f} | {alone} |")
        headroom = "not known (no reference rows)" if self.headroom is None else f"{self.headroom:.4f} m"
        lines += [
            "",
            f"- pooled seed-level standard deviation s = sqrt(mean of the variances of {', '.join(self.pooled_over)}) "
            f"= {self.pooled_sd:.4f} m",
            f"- switching headroom (oracle minus the best single-camera reference controller) = {headroom}",
            f"- difference to detect delta = {self.difference_source or f'max({MIN_DIFFERENCE} m, headroom / 2)'} "
            f"= {self.difference:.4f} m",
            f"- two-sided Welch t-test at alpha = {self.alpha}, power {self.power:.0%}, s on both sides: "
            "the smallest n "
            f"with P(|T| > t_crit) >= {self.power} for T noncentral t (noncentrality delta / sqrt(2 s^2 / n), "
            "Welch-Satterthwaite degrees of freedom)",
            f"- **seeds needed per agent: {self.seeds}** (normal approximation "
            f"(z_{1 - self.alpha / 2:g} + z_{self.power:g})^2 2 s^2 / delta^2 = {self.normal_seeds:.1f})",
            f"- s itself is uncertain: with {self.pooled_df} degrees of freedom its 95 % interval is "
            f"[{self.sd_interval[0]:.4f}, {self.sd_interval[1]:.4f}] m (s^2 df / sigma^2 is chi-square), so the "
            f"seeds needed lie in **[{self.seeds_interval[0]}, {self.seeds_interval[1]}]**",
        ]
        return "\n".join(lines) + "\n"


def sd_interval(sd: float, df: int, confidence: float = 0.95) -> tuple[float, float]:
    """Interval of a normal population's standard deviation from a sample one with ``df`` degrees
    of freedom: s sqrt(df / chi2_(1 - a/2)) to s sqrt(df / chi2_(a/2))."""
    if df < 1:
        raise ValueError(f"the interval needs df >= 1, got {df}")
    tail = (1 - confidence) / 2
    return (
        sd * math.sqrt(df / float(scipy_stats.chi2.ppf(1 - tail, df))),
        sd * math.sqrt(df / float(scipy_stats.chi2.ppf(tail, df))),
    )


def plan(
    seed_scores: Mapping[str, Sequence[float]],
    headroom: float | None,
    *,
    source: str,
    pooled_over: Sequence[str] | None = None,
    difference: float | None = None,
    difference_source: str = "",
    alpha: float = ALPHA,
    power: float = POWER,
) -> PowerPlan:
    """The power calculation from per-agent seed scores (agents with fewer than 2 seeds are left
    out); the spread is pooled over ``pooled_over`` (default: every agent given). ``difference``:
    the effect to detect, when a measured one is given (for instance what switching-perception
    earns over head-perception); by default ``difference_to_detect(headroom)``."""
    if difference is not None and not difference > 0:
        raise ValueError(f"difference must be > 0 (m), got {difference!r}")
    scores = {agent: list(values) for agent, values in seed_scores.items() if len(values) >= 2}
    pooled_agents = tuple(agent for agent in (pooled_over or scores) if agent in scores)
    if not pooled_agents:
        raise ValueError("the power analysis needs at least one pooled agent with 2 or more seeds")
    pooled = math.sqrt(statistics.fmean(statistics.variance(scores[agent]) for agent in pooled_agents))
    difference = difference_to_detect(headroom) if difference is None else difference
    df = sum(len(scores[agent]) - 1 for agent in pooled_agents)
    low, high = sd_interval(pooled, df)

    def needed(sd: float) -> int:
        return seeds_needed(difference, sd, sd, alpha=alpha, power=power) if sd > 0 else 2

    return PowerPlan(
        seed_scores=scores,
        pooled_over=pooled_agents,
        pooled_sd=pooled,
        headroom=headroom,
        difference=difference,
        seeds=seeds_needed(difference, pooled, pooled, alpha=alpha, power=power),
        normal_seeds=normal_approximation(difference, pooled, pooled, alpha=alpha, power=power),
        pooled_df=df,
        sd_interval=(low, high),
        seeds_interval=(needed(low), needed(high)),
        alpha=alpha,
        power=power,
        source=source,
        difference_source=difference_source if difference is not None else "",
    )
