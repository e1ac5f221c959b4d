"""Confidence intervals and significance tests for comparing agents over seeds.

The unit of replication is a training run (one seed): an agent's score is one number
per seed (e.g. its mean greedy evaluation return), and agents are compared on those.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, kw_only=True)
class Interval:
    """A mean and its confidence interval over ``n`` values."""

    mean: float
    low: float
    high: float
    n: int

    def text(self, spec: str) -> str:
        """'mean [low, high]', each number in the format ``spec`` (e.g. ``.3f``): the one way
        an interval is written in tables and pages."""
        return bracketed(self.mean, self.low, self.high, spec)


def bracketed(value: float, low: float, high: float, spec: str) -> str:
    return f"{value:{spec}} [{low:{spec}}, {high:{spec}}]"


def mean_ci(values: Sequence[float], confidence: float = 0.95) -> Interval:
    """Mean and Student-t confidence interval; a single value has an interval of itself."""
    data = np.asarray(values, dtype=np.float64)
    if data.size == 0:
        raise ValueError("mean_ci needs at least one value")
    mean = float(data.mean())
    if data.size == 1:
        return Interval(mean=mean, low=mean, high=mean, n=1)
    from scipy import stats  # on first use: the train command never needs scipy

    half = float(stats.t.ppf(0.5 + confidence / 2, data.size - 1) * data.std(ddof=1) / math.sqrt(data.size))
    return Interval(mean=mean, low=mean - half, high=mean + half, n=int(data.size))


ALPHA = 0.05
"""The significance level of every test of the results (verdicts, power, 'clear'); diagnose's
targets ask for more (``diagnose.ALPHA``)."""


@dataclass(frozen=True, kw_only=True)
class Comparison:
    """Welch's unequal-variance t-test of a - b."""

    difference: float
    t: float
    dof: float
    p_value: float
    low: float
    high: float
    """Welch confidence interval of the difference of means."""

    def clear(self, alpha: float = ALPHA) -> bool:
        return self.p_value < alpha

    def text(self, spec: str) -> str:
        """'difference [low, high]' in the format ``spec`` (e.g. ``+.3f``), as ``Interval.text``."""
        return bracketed(self.difference, self.low, self.high, spec)


@dataclass(frozen=True)
class _Samples:
    """Two groups as Welch's statistics see them: the difference of means, each mean's variance and
    their standard error."""

    x: np.ndarray
    y: np.ndarray
    var_x: float
    var_y: float
    difference: float
    standard_error: float

    @classmethod
    def of(cls, a: Sequence[float], b: Sequence[float], test: str) -> _Samples:
        x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        if x.size < 2 or y.size < 2:
            raise ValueError(f"{test} needs at least 2 values per group, got {x.size} and {y.size}")
        var_x, var_y = float(x.var(ddof=1) / x.size), float(y.var(ddof=1) / y.size)
        return cls(x, y, var_x, var_y, float(x.mean() - y.mean()), math.sqrt(var_x + var_y))

    @property
    def dof(self) -> float:
        """Welch-Satterthwaite degrees of freedom."""
        return (self.var_x + self.var_y) ** 2 / (self.var_x**2 / (self.x.size - 1) + self.var_y**2 / (self.y.size - 1))


def welch(a: Sequence[float], b: Sequence[float], confidence: float = 0.95) -> Comparison:
    """Welch's t-test and interval for mean(a) - mean(b); needs two values per group."""
    samples = _Samples.of(a, b, "Welch's test")
    x, y, difference = samples.x, samples.y, samples.difference
    if samples.standard_error == 0:
        p = 0.0 if difference != 0 else 1.0
        return Comparison(
            difference=difference,
            t=math.copysign(math.inf, difference) if difference else 0.0,
            dof=float(x.size + y.size - 2),
            p_value=p,
            low=difference,
            high=difference,
        )
    from scipy import stats  # on first use: the CLI's parser needs no scipy

    result = stats.ttest_ind(x, y, equal_var=False)
    interval = result.confidence_interval(confidence_level=confidence)
    return Comparison(
        difference=difference,
        t=float(result.statistic),
        dof=float(result.df),
        p_value=float(result.pvalue),
        low=float(interval.low),
        high=float(interval.high),
    )


def tost(a: Sequence[float], b: Sequence[float], margin: float) -> float:
    """The p of an equivalence test of mean(a) - mean(b) within (-margin, +margin): two one-sided
    Welch tests (Schuirmann's TOST), H0 d <= -margin and H0 d >= +margin, each at the same level;
    the larger of their p. Small p: the difference is shown to lie inside the margin. Needs two
    values per group, as ``welch``."""
    if not margin > 0:
        raise ValueError(f"the equivalence margin must be > 0, got {margin!r}")
    samples = _Samples.of(a, b, "the equivalence test")
    difference, standard_error = samples.difference, samples.standard_error
    if standard_error == 0:
        return 0.0 if abs(difference) < margin else 1.0
    from scipy import stats

    above_lower = float(stats.t.sf((difference + margin) / standard_error, samples.dof))
    below_upper = float(stats.t.cdf((difference - margin) / standard_error, samples.dof))
    return max(above_lower, below_upper)


EXACT_LIMIT = 250_000
"""Most splits an exact permutation test enumerates (10 seeds against 10 are 184 756)."""


@dataclass(frozen=True, kw_only=True)
class Permutation:
    """An exact two-sided permutation test of mean(a) - mean(b) over every split of the pooled values."""

    p_value: float
    floor: float
    """The smallest p any data could give at these group sizes: 1 / C(n_a + n_b, n_a), twice that when
    n_a = n_b (each split has a mirror with the same |difference|). A level below it cannot be reached."""
    splits: int


def permutation_test(a: Sequence[float], b: Sequence[float]) -> Permutation | None:
    """The exact permutation p: the share of the C(n_a + n_b, n_a) ways to split the pooled values
    into groups of n_a and n_b whose |difference of means| is at least the observed one (the observed
    split counts). None when there are more than ``EXACT_LIMIT`` splits or a group is empty."""
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if x.size == 0 or y.size == 0:
        return None
    splits = math.comb(x.size + y.size, x.size)
    if splits > EXACT_LIMIT:
        return None
    from itertools import combinations

    pooled = np.concatenate([x, y])
    members = np.array(list(combinations(range(pooled.size), x.size)), dtype=np.intp)
    sums = pooled[members].sum(axis=1)
    differences = sums / x.size - (pooled.sum() - sums) / y.size
    observed = abs(float(x.mean() - y.mean()))
    at_least = int(np.count_nonzero(np.abs(differences) >= observed - 1e-12 * max(1.0, observed)))
    floor = (2 if x.size == y.size else 1) / splits
    return Permutation(p_value=at_least / splits, floor=floor, splits=splits)


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm-Bonferroni adjusted p, in the order given: sort ascending, multiply the i-th smallest
    (from 0) by m - i, carry the running maximum, cap at 1. Rejecting where the adjusted p < alpha
    keeps the chance of any false rejection in the family at or below alpha."""
    m = len(p_values)
    order = sorted(range(m), key=lambda i: p_values[i])
    adjusted = [1.0] * m
    running = 0.0
    for rank, index in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[index]))
        adjusted[index] = running
    return adjusted
