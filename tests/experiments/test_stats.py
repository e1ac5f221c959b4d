"""Confidence intervals and Welch's test against values worked out by hand."""

from __future__ import annotations

import math

import pytest

from marl_switch.experiments.stats import mean_ci, welch


def test_mean_ci_matches_the_t_interval():
    interval = mean_ci([1.0, 2.0, 3.0])
    # s = 1, n = 3, t(0.975, 2) = 4.302653
    half = 4.302653 / math.sqrt(3)
    assert interval.mean == 2.0
    assert interval.low == pytest.approx(2.0 - half, abs=1e-6)
    assert interval.high == pytest.approx(2.0 + half, abs=1e-6)
    assert mean_ci([5.0]).low == mean_ci([5.0]).high == 5.0
    with pytest.raises(ValueError, match="at least one value"):
        mean_ci([])


def test_welch_matches_a_hand_computed_case():
    a, b = [1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0, 10.0]
    # means 2.5 and 6; variances 1.6667 and 10; se^2 = 0.41667 + 2 = 2.41667
    result = welch(a, b)
    assert result.difference == pytest.approx(-3.5)
    assert result.t == pytest.approx(-3.5 / math.sqrt(2.416667), rel=1e-5)
    assert result.dof == pytest.approx(2.416667**2 / (0.416667**2 / 3 + 2.0**2 / 4), rel=1e-4)
    # two-sided tail of Student's t with 5.5208 dof beyond |t| = 2.2514, by numerical
    # integration of the t density (mpmath, 15 digits): 0.0691336
    assert result.p_value == pytest.approx(0.0691336, abs=1e-6)
    assert not result.clear()
    assert result.low < result.difference < result.high


def test_welch_is_clear_for_well_separated_groups_and_not_for_equal_ones():
    assert welch([10.0, 10.1, 9.9, 10.05], [1.0, 1.1, 0.9, 1.05]).clear()
    same = welch([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert same.difference == 0.0 and same.p_value == pytest.approx(1.0)
    with pytest.raises(ValueError, match="at least 2 values per group"):
        welch([1.0], [1.0, 2.0])
