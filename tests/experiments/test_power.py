"""The power analysis, against textbook values and hand-built tests (the verdict rule: test_verdicts.py)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
from scipy import stats as scipy_stats

from marl_switch.experiments import power
from marl_switch.experiments.loading import load_runs
from marl_switch.experiments.page import POWER_VARIANTS, seed_scores
from marl_switch.experiments.profiles import PROFILES
from marl_switch.results import ResultsDir

ROOT = Path(__file__).resolve().parents[2]


def test_seeds_needed_matches_the_textbook_two_sample_t_test():
    """Cohen's tables: effect size 0.5 needs 64 per group, 0.8 needs 26, 1.0 needs 17 (two-sided,
    alpha 0.05, power 0.8); with equal spreads and n Welch's degrees of freedom are Student's."""
    assert power.seeds_needed(0.5, 1.0, 1.0) == 64
    assert power.seeds_needed(0.8, 1.0, 1.0) == 26
    assert power.seeds_needed(1.0, 1.0, 1.0) == 17
    assert power.seeds_needed(0.05, 0.1, 0.1) == 64  # only the ratio matters


def test_the_answer_is_the_smallest_n_with_enough_power_and_beats_the_normal_approximation():
    n = power.seeds_needed(0.05, 0.04, 0.06)
    assert power.welch_power(0.05, 0.04, 0.06, n) >= 0.8 > power.welch_power(0.05, 0.04, 0.06, n - 1)
    assert n >= power.normal_approximation(0.05, 0.04, 0.06) > n - 3
    assert power.welch_power(0.0, 1.0, 1.0, 10) == pytest.approx(0.05, abs=1e-9)  # no difference: alpha
    with pytest.raises(ValueError, match="difference"):
        power.seeds_needed(0.0, 1.0, 1.0)


def test_the_detectable_difference_inverts_the_seed_count():
    """Cohen's tables backwards: 64 per group detect effect size 0.5, 26 detect 0.8 (alpha 0.05,
    power 0.8); at p < 0.01 the same seeds detect only a larger one."""
    assert power.detectable_difference(64, 1.0, 1.0) == pytest.approx(0.5, abs=0.005)
    assert power.detectable_difference(26, 1.0, 1.0) == pytest.approx(0.8, abs=0.01)
    found = power.detectable_difference(5, 0.02, 0.03, alpha=0.01)
    assert power.welch_power(found, 0.02, 0.03, 5, 0.01) >= 0.8 > power.welch_power(found * 0.99, 0.02, 0.03, 5, 0.01)
    assert found > power.detectable_difference(5, 0.02, 0.03)
    with pytest.raises(ValueError, match="n must be >= 2"):
        power.detectable_difference(1, 1.0, 1.0)


def test_a_measured_difference_replaces_the_headroom_rule_and_the_page_says_what_it_is():
    scores = {"switching": [0.36, 0.33], "head": [0.30, 0.34]}
    given = power.plan(
        scores, 0.04, source="a pilot", difference=0.024, difference_source="switching-perception - head"
    )
    assert given.difference == 0.024
    assert given.seeds == power.seeds_needed(0.024, given.pooled_sd, given.pooled_sd)
    assert "switching-perception - head = 0.0240 m" in given.markdown()
    assert "max(0.05 m, headroom / 2) = 0.0500 m" in power.plan(scores, 0.04, source="a pilot").markdown()
    with pytest.raises(ValueError, match="difference must be > 0"):
        power.plan(scores, 0.04, source="a pilot", difference=0.0)


def test_difference_to_detect_and_headroom():
    assert power.switching_headroom({"oracle": 0.5, "head": 0.3, "hand": 0.4}) == pytest.approx(0.1)
    assert power.difference_to_detect(0.011) == power.MIN_DIFFERENCE
    assert power.difference_to_detect(0.3) == pytest.approx(0.15)
    assert power.difference_to_detect(None) == power.MIN_DIFFERENCE


def test_the_medium_target_is_the_power_analysis_of_the_committed_quick_runs():
    quick = ROOT / "results" / "quick"
    table = ROOT / "docs" / "sensor-value" / "sensor_value.csv"
    if not quick.is_dir() or not table.is_file():
        pytest.skip("no committed quick results or sensor-value table in this checkout")
    groups = load_runs(ResultsDir(quick))
    with open(table, newline="") as file:
        rewards = {row["controller"]: float(row["reward_mean"]) for row in csv.DictReader(file)}
    plan = power.plan(
        {name: seed_scores(groups, name) for name in POWER_VARIANTS},
        power.switching_headroom(rewards),
        source="results/quick",
    )
    assert plan.seeds == PROFILES["medium"].target_seeds
    assert "seeds needed per agent: " in plan.markdown()


def test_the_detectable_difference_is_for_the_real_seed_counts():
    """With equal spreads 5 seeds against 3 detect less than 5 against 5 and more than 3 against 3; at the
    answer the power is the noncentral t's for se = sqrt(s_a^2 / 5 + s_b^2 / 3) and the Welch-Satterthwaite
    df. With the wider spread on the 3-seed side, 5 against 3 detects *less* than 3 against 3 (fewer degrees
    of freedom): the 3-vs-3 figure is no bound either way, so the real counts are used."""
    equal = power.detectable_difference(5, 0.03, 0.03, n_b=3, alpha=0.01)
    assert power.detectable_difference(5, 0.03, 0.03, alpha=0.01) < equal
    assert equal < power.detectable_difference(3, 0.03, 0.03, alpha=0.01)
    sd_a, sd_b = 0.02, 0.03
    five_three = power.detectable_difference(5, sd_a, sd_b, n_b=3, alpha=0.01)
    assert five_three > power.detectable_difference(3, sd_a, sd_b, alpha=0.01)
    va, vb = sd_a**2 / 5, sd_b**2 / 3
    df = (va + vb) ** 2 / (va**2 / 4 + vb**2 / 2)
    critical = scipy_stats.t.ppf(1 - 0.01 / 2, df)
    shift = five_three / math.sqrt(va + vb)
    by_hand = scipy_stats.nct.sf(critical, df, shift) + scipy_stats.nct.cdf(-critical, df, shift)
    assert by_hand == pytest.approx(power.POWER, abs=1e-4)
    assert power.welch_power(0.05, sd_a, sd_b, 4) == power.welch_power(0.05, sd_a, sd_b, 4, n_b=4)


def test_the_sd_interval_is_the_chi_square_one_from_the_tables():
    """With 4 degrees of freedom chi2_0.975 = 11.143 and chi2_0.025 = 0.4844 (printed tables):
    sigma lies in [s sqrt(4 / 11.143), s sqrt(4 / 0.4844)] = [0.599 s, 2.874 s]."""
    low, high = power.sd_interval(1.0, 4)
    assert low == pytest.approx(0.5991, abs=2e-4) and high == pytest.approx(2.8736, abs=2e-3)
    with pytest.raises(ValueError, match="df >= 1"):
        power.sd_interval(1.0, 0)


def test_the_plan_reports_the_interval_of_its_seed_count():
    """Two agents of 3 seeds pool 4 degrees of freedom; the seed counts at the interval's ends
    bracket the point answer and are the answers for those standard deviations."""
    plan = power.plan({"a": [0.1, 0.2, 0.3], "b": [0.2, 0.25, 0.3]}, headroom=0.2, source="test")
    assert plan.pooled_df == 4
    low, high = plan.sd_interval
    assert low < plan.pooled_sd < high
    assert plan.seeds_interval == (
        power.seeds_needed(plan.difference, low, low),
        power.seeds_needed(plan.difference, high, high),
    )
    assert plan.seeds_interval[0] <= plan.seeds <= plan.seeds_interval[1]
    assert f"[{plan.seeds_interval[0]}, {plan.seeds_interval[1]}]" in plan.markdown()
