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


def welch(a: Sequence[float], b: Sequence[float], confidence: float = 0.95) -> Comparison:
    """Welch's t-test and interval for mean(a) - mean(b); needs two values per group."""
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if x.size < 2 or y.size < 2:
        raise ValueError(f"Welch's test needs at least 2 values per group, got {x.size} and {y.size}")
    var_x, var_y = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    difference = float(x.mean() - y.mean())
    standard_error = math.sqrt(var_x + var_y)
    if standard_error == 0:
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
