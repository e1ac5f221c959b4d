"""The verdict rule (experiments/verdicts.py, stats.py, protocol.py) against hand-worked cases and
independent computations: TOST that passes and one that fails, Holm's order, exact permutation
p-values at 5 against 3 seeds, the family's verdicts, matched conditions, and the protocol file."""

from __future__ import annotations

import json
import math
from itertools import combinations
from typing import Any

import numpy as np
import pytest
from scipy import stats as scipy_stats

from marl_switch.experiments import aggregate, protocol, verdicts
from marl_switch.experiments.protocol import Comparison, Protocol
from marl_switch.experiments.stats import holm, permutation_test, tost

# The decisive study's faults-task seeds (results/decisive/summary.csv), as the verdict issue quotes them.
SWITCHING = [0.38385, 0.37270, 0.42073, 0.42173, 0.39138]
HAND = [0.35183, 0.44531, 0.45741, 0.37394, 0.41055]


def scipy_tost(a: list[float], b: list[float], margin: float) -> float:
    """TOST from SciPy's one-sided Welch tests of shifted samples: an independent implementation."""
    x, y = np.asarray(a), np.asarray(b)
    lower = scipy_stats.ttest_ind(x + margin, y, equal_var=False, alternative="greater").pvalue
    upper = scipy_stats.ttest_ind(x - margin, y, equal_var=False, alternative="less").pvalue
    return max(float(lower), float(upper))


def test_an_equivalence_that_passes_by_hand():
    a, b = [0.50, 0.51, 0.49, 0.50], [0.50, 0.49, 0.51, 0.50]
    # difference 0, each variance 0.0002 / 3, se = sqrt(2 * 0.0002 / 3 / 4), Welch df = 6
    se = math.sqrt(2 * (0.0002 / 3) / 4)
    by_hand = float(scipy_stats.t.sf(0.02 / se, 6))
    assert tost(a, b, 0.02) == pytest.approx(by_hand, rel=1e-9)
    assert tost(a, b, 0.02) < 0.01  # shown inside +-0.02
    assert tost(a, b, 0.02) == pytest.approx(scipy_tost(a, b, 0.02), rel=1e-9)


def test_an_equivalence_that_fails_the_issues_figures():
    """The verdict issue's table: switching against hand on the faults task, TOST p 0.34 at +-0.02 m
    and 0.062 at +-0.05 m (a tie that no equivalence test supports)."""
    assert tost(SWITCHING, HAND, 0.02) == pytest.approx(0.34, abs=0.01)
    assert tost(SWITCHING, HAND, 0.05) == pytest.approx(0.062, abs=0.002)
    for margin in (0.02, 0.05, 0.1):
        assert tost(SWITCHING, HAND, margin) == pytest.approx(scipy_tost(SWITCHING, HAND, margin), rel=1e-9)
    with pytest.raises(ValueError, match="margin must be > 0"):
        tost(SWITCHING, HAND, 0.0)


def test_holm_in_order():
    # sorted: 0.005 x 4 = 0.02, 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 0.04 x 1 = 0.04 -> carried up to 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # capped at 1
    assert holm([]) == []


def test_exact_permutation_p_by_hand_and_at_5_against_3_seeds():
    # {1, 2} against {3, 4}: of the 6 splits only it and its mirror reach |difference| 2
    small = permutation_test([1.0, 2.0], [3.0, 4.0])
    assert small is not None
    assert small.p_value == pytest.approx(2 / 6) and small.floor == pytest.approx(2 / 6) and small.splits == 6
    # 5 against 3, every a above every b: the observed split is the only one as extreme: 1 / C(8, 3)
    separated = permutation_test([5.0, 6.0, 7.0, 8.0, 9.0], [1.0, 2.0, 3.0])
    assert separated is not None
    assert separated.p_value == pytest.approx(1 / 56)
    assert separated.floor == pytest.approx(1 / 56)  # 0.018: no 5-vs-3 exact test reaches p < 0.01
    a, b = [0.41, 0.38, 0.44, 0.40, 0.39], [0.42, 0.37, 0.43]
    pooled = a + b
    observed = abs(np.mean(a) - np.mean(b))
    count = sum(
        abs(np.mean([pooled[i] for i in split]) - np.mean([pooled[i] for i in range(8) if i not in split]))
        >= observed - 1e-12
        for split in combinations(range(8), 5)
    )
    found = permutation_test(a, b)
    assert found is not None
    assert found.p_value == pytest.approx(count / 56)


def family(*pairs: tuple[str, str], **overrides: Any) -> Protocol:
    return Protocol(declared="in a test", family=tuple(Comparison(first=a, second=b) for a, b in pairs), **overrides)


def test_the_family_decides_each_comparison_under_holm():
    rng = np.random.default_rng(0)
    base = [float(v) for v in rng.normal(0.40, 0.01, 5)]
    values = {
        "switching": {"reward": [v + 0.10 for v in base], "success": [0.5, 0.52, 0.49, 0.51, 0.5]},
        "head": {"reward": base, "success": [0.5, 0.49, 0.51, 0.50, 0.51]},
        "hand": {"reward": [0.30, 0.55, 0.42, 0.61, 0.35], "success": [0.1, 0.9, 0.5, 0.7, 0.2]},
    }
    rule = family(("switching", "head"), ("switching", "hand"), secondary=("success",))
    found = verdicts.decide(rule, lambda arm, metric: values.get(arm, {}).get(metric))
    by = {(v.test.comparison.second, v.metric): v for v in found}
    assert len(found) == 4
    assert by[("head", "reward")].word == "higher"  # 0.10 m apart with 0.01 m of spread
    assert by[("head", "success")].word == "equivalent"  # within +-0.05, shown by TOST after Holm
    assert by[("hand", "reward")].word == "not decided"  # wide spread: neither
    assert by[("head", "reward")].beats() == "yes"
    assert by[("head", "success")].beats() == "no"
    assert by[("head", "success")].reaches() == "yes"
    raw = [v.p for v in found]
    assert [v.p_holm for v in found] == pytest.approx(holm(raw))
    # a test whose arms the page lacks still counts in the family: the others' Holm p grow
    wider = family(("switching", "head"), ("switching", "hand"), ("switching", "front"), secondary=("success",))
    grown = verdicts.decide(wider, lambda arm, metric: values.get(arm, {}).get(metric))
    assert len(grown) == 4
    assert grown[0].p_holm > found[0].p_holm or grown[0].p_holm == 1.0


def test_significant_alone_is_not_decided_after_the_correction():
    """p 0.02 on its own is below alpha 0.05; with a second test of p 0.9 in the family, Holm makes it 0.04,
    and with ten tests 0.2: the family's size decides."""
    a = [0.46, 0.44, 0.47, 0.45, 0.48]
    b = [0.42, 0.44, 0.43, 0.40, 0.45]
    p = scipy_stats.ttest_ind(a, b, equal_var=False).pvalue
    assert 0.005 < p < 0.05
    values = {"x": {"reward": a}, "y": {"reward": b}}
    alone = verdicts.decide(family(("x", "y"), secondary=()), lambda arm, metric: values.get(arm, {}).get(metric))
    assert alone[0].word == "higher"
    many = family(*(("x", f"z{i}") for i in range(int(0.05 / p) + 1)), ("x", "y"), secondary=())
    corrected = verdicts.decide(many, lambda arm, metric: values.get(arm, {}).get(metric))
    assert [v.word for v in corrected] == ["not decided"]


def test_a_5_against_3_decision_says_it_rests_on_welch_alone():
    a, b = [0.60, 0.61, 0.59, 0.60, 0.62], [0.40, 0.41, 0.39]
    values = {"x": {"reward": a}, "y": {"reward": b}}
    rule = family(("x", "y"), ("x", "w"), secondary=())  # two tests: Holm asks 0.025 of the smaller p
    (verdict,) = verdicts.decide(rule, lambda arm, metric: values.get(arm, {}).get(metric))
    assert verdict.word == "higher"
    assert verdict.holm_level == pytest.approx(0.025)
    assert not verdict.exact_out_of_reach  # 1/56 = 0.018 < 0.025: an exact test could reach it
    assert "rests on Welch" not in verdict.line()
    strict = family(("x", "y"), ("x", "w"), ("x", "v"), secondary=())  # 0.05 / 3 = 0.0167 < 0.018
    (verdict,) = verdicts.decide(strict, lambda arm, metric: values.get(arm, {}).get(metric))
    assert verdict.exact_out_of_reach
    assert "rests on Welch's approximation alone" in verdict.line()


def test_a_seed_that_never_passed_halfway_is_not_tested_but_counts():
    values: dict[str, dict[str, list[float | None]]] = {
        "x": {"halfway": [300.0, None, 500.0]},
        "y": {"halfway": [900.0, 800.0, 950.0]},
    }
    rule = Protocol(declared="t", family=(Comparison(first="x", second="y"),), primary="halfway", secondary=())
    (verdict,) = verdicts.decide(rule, lambda arm, metric: values.get(arm, {}).get(metric))
    assert verdict.word == "not tested"
    assert "never passed halfway" in verdict.line()


def test_matched_balanced_and_mismatched_conditions():
    pair = Comparison(first="switching", second="head")
    same = {"switching": ["A"] * 3, "head": ["A"] * 5}
    assert verdicts.matching(pair, same) == ""
    balanced = {"switching": ["A", "B"], "head": ["A", "B", "A", "B"]}
    assert verdicts.matching(pair, balanced) == ""
    other = {"switching": ["A"] * 5, "head": ["B"] * 3}
    assert verdicts.matching(pair, other) == "arms ran under different conditions: switching 5 at A; head 3 at B"
    assert verdicts.matching(pair, None) == ""


def test_the_protocol_file_round_trips_and_refuses_bad_rules(tmp_path):
    rule = family(("switching", "head"))
    assert protocol.load(tmp_path) is None
    protocol.write(tmp_path, rule)
    assert protocol.load(tmp_path) == rule
    written, warnings = protocol.ensure(tmp_path, (Comparison(first="switching", second="hand"),), "later")
    assert written == rule  # never rewritten
    assert warnings and "switching - hand" in warnings[0]
    with pytest.raises(ValueError, match="unknown metric 'speed'"):
        Protocol(declared="t", family=(), secondary=("speed",))
    with pytest.raises(ValueError, match="alpha must be in"):
        family(("a", "b"), alpha=1.5)
    with pytest.raises(ValueError, match="lists a comparison twice"):
        family(("a", "b"), ("a", "b"))
    (tmp_path / "protocol.json").write_text(json.dumps({"declared": "x"}))
    with pytest.raises(ValueError, match="is not a valid protocol"):
        protocol.load(tmp_path)


def test_rliable_estimates_are_seeded_and_leave_numpys_generator_alone():
    np.random.seed(123)  # noqa: NPY002
    expected_next = np.random.random()  # noqa: NPY002
    np.random.seed(123)  # noqa: NPY002
    first = aggregate.iqm([0.38, 0.37, 0.42, 0.42, 0.39], reps=200, seed=0)
    assert np.random.random() == expected_next  # noqa: NPY002 (the caller's draws are undisturbed)
    aggregate._iqm.cache_clear()
    again = aggregate.iqm([0.38, 0.37, 0.42, 0.42, 0.39], reps=200, seed=0)
    assert again == first
    assert first.point == pytest.approx(np.mean([0.38, 0.39, 0.42]))  # the middle three of five
    assert first.low <= first.point <= first.high
    chance = aggregate.probability_of_improvement([1.0, 2.0, 3.0], [0.0, 0.5, 0.7], reps=200, seed=0)
    assert chance.point == pytest.approx(1.0)
