"""The one verdict rule of every results page, applied to a declared family (``protocol.Protocol``).

Each (comparison, metric) of the family is a pair of seed samples. Two hypotheses are tested on
it, each corrected over the whole family with Holm-Bonferroni at the protocol's alpha:

- a difference: Welch's two-sided test; adjusted p < alpha gives **higher** or **lower**;
- an equivalence within the metric's margin: two one-sided Welch tests (TOST); adjusted p < alpha
  gives **equivalent**.

Otherwise the verdict is **not decided**, with its interval. A comparison that cannot be tested
(fewer than two seeds on a side, a seed whose curve never passed halfway) is **not tested** and
still counts in the family (as p = 1: the family's size is what was declared, not what came out).

Beside Welch's p each test shows an exact permutation p where the splits are few enough to
enumerate, and says when no exact test at its seed counts could reach the level Holm asked of it:
such a decision rests on Welch's normal approximation alone. The smallest difference the seeds
could detect is computed for the real (n_a, n_b), at the family's strictest Holm level, alpha / m.
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

from marl_switch.experiments.power import POWER, detectable_difference
from marl_switch.experiments.protocol import METRICS, Comparison, Protocol
from marl_switch.experiments.stats import Comparison as Welch
from marl_switch.experiments.stats import Permutation, bracketed, holm, permutation_test, tost, welch

Word = Literal["higher", "lower", "equivalent", "not decided", "not tested", "outside the family"]
Answer = Literal["yes", "no", "not decided"]


@dataclass(frozen=True, kw_only=True)
class Test:
    """One (comparison, metric): the seed values of each arm (None: a seed without a value)."""

    comparison: Comparison
    metric: str
    a: tuple[float | None, ...]
    b: tuple[float | None, ...]

    @property
    def untested(self) -> str:
        """Why the test cannot be made ('' when it can)."""
        if None in self.a or None in self.b:
            return "a seed has no value (its curve never passed halfway, or it has no evaluation)"
        if len(self.a) < 2 or len(self.b) < 2:
            return f"fewer than 2 seeds on a side ({len(self.a)} and {len(self.b)})"
        return ""

    @property
    def x(self) -> list[float]:
        return [float(v) for v in self.a if v is not None]

    @property
    def y(self) -> list[float]:
        return [float(v) for v in self.b if v is not None]

    @cached_property
    def welch(self) -> Welch | None:
        return None if self.untested else welch(self.x, self.y)

    def equivalence_p(self, margin: float) -> float:
        return 1.0 if self.untested else tost(self.x, self.y, margin)

    @cached_property
    def exact(self) -> Permutation | None:
        return None if self.untested else permutation_test(self.x, self.y)


@dataclass(frozen=True, kw_only=True)
class Verdict:
    """A test's verdict under the protocol, with every number it rests on."""

    test: Test
    word: Word
    margin: float
    p: float
    p_holm: float
    equivalence_p: float
    equivalence_holm: float
    holm_level: float
    """The level Holm held this test's difference to (alpha / (m - rank)); alpha where not in the family."""
    detectable: float | None
    """The smallest true difference these seeds detect with 80 % power at alpha / m (None: no spread or untested)."""
    conditions: str = ""
    """'' when the arms ran under matched conditions; otherwise what differs (``matching``)."""

    @property
    def metric(self) -> str:
        return self.test.metric

    @property
    def exact_out_of_reach(self) -> bool:
        """No exact permutation test at these seed counts could reach the level Holm held this test to."""
        exact = self.test.exact
        return exact is not None and exact.floor >= self.holm_level

    def phrase(self) -> str:
        """The verdict in words, 'switching higher than head' or 'equivalent within ±0.020 m'."""
        c, spec = self.test.comparison, METRICS[self.metric]
        if self.word in ("higher", "lower"):
            return f"{c.first} {self.word} than {c.second}"
        if self.word == "equivalent":
            return f"{c.first} equivalent to {c.second} within ±{spec.value(self.margin)}"
        return self.word

    def evidence(self) -> str:
        """The numbers behind the verdict, for a verdict line."""
        spec, test = METRICS[self.metric], self.test
        if test.untested or test.welch is None:
            return f"not tested: {test.untested}"
        w = test.welch
        unit = f" {spec.unit}" if spec.unit else ""
        parts = [
            bracketed(w.difference, w.low, w.high, f"+.{spec.digits}f") + unit,
            f"Welch p {self.p:.2g}" + ("" if self.word == "outside the family" else f" (Holm {self.p_holm:.2g})"),
        ]
        if test.exact is not None:
            parts.append(f"exact p {test.exact.p_value:.2g}")
        parts.append(
            f"TOST ±{spec.value(self.margin)} p {self.equivalence_p:.2g}"
            + ("" if self.word == "outside the family" else f" (Holm {self.equivalence_holm:.2g})")
        )
        parts.append(f"{len(test.x)} and {len(test.y)} seeds")
        if self.detectable is not None:
            parts.append(f"{spec.value(self.detectable)} detectable")
        text = "; ".join(parts)
        if self.word in ("higher", "lower") and self.exact_out_of_reach:
            floor = test.exact.floor if test.exact is not None else float("nan")
            text += (
                f"; **rests on Welch's approximation alone**: no exact test at {len(test.x)} and {len(test.y)} seeds "
                f"goes below p {floor:.2g}, above the {self.holm_level:.2g} Holm asked"
            )
        if self.conditions:
            text += f"; **{self.conditions}**"
        return text

    def line(self) -> str:
        """A bullet of a page's verdict list."""
        label = METRICS[self.metric].label
        return f"- {self.test.comparison.name}, {label}: **{self.phrase()}**; {self.evidence()}"

    def beats(self) -> Answer:
        """'Is first above second?' yes iff higher; no iff lower or equivalent; otherwise not decided."""
        return "yes" if self.word == "higher" else "no" if self.word in ("lower", "equivalent") else "not decided"

    def reaches(self) -> Answer:
        """'Does first come back to second's level?' yes iff higher or equivalent; no iff lower."""
        return "yes" if self.word in ("higher", "equivalent") else "no" if self.word == "lower" else "not decided"


def all_of(answers: Sequence[Answer]) -> Answer:
    """A claim made of several (beats head AND beats hand): yes iff every part is yes, no iff any
    part is no, otherwise not decided."""
    if not answers:
        return "not decided"
    if "no" in answers:
        return "no"
    return "yes" if all(a == "yes" for a in answers) else "not decided"


Values = Callable[[str, str], Sequence[float | None] | None]
"""(arm, metric) -> that arm's seed values, None where the page has no such arm."""


def decide(
    protocol: Protocol,
    values: Values,
    extra: Sequence[Comparison] = (),
    conditions: Mapping[str, Sequence[str]] | None = None,
) -> list[Verdict]:
    """Every test of the family, decided under ``protocol``, then the ``extra`` comparisons (outside
    the family: shown, never decided). Comparisons whose arms the page lacks are left out of the
    lines but still count in the family. ``conditions``: per arm, each seed's condition (code and
    numerics) for ``matching``."""
    declared = protocol.tests()
    tests: list[tuple[Test | None, float]] = []
    for comparison, metric in declared:
        a, b = values(comparison.first, metric), values(comparison.second, metric)
        if a is None or b is None:
            tests.append((None, protocol.margin(metric)))
            continue
        tests.append((Test(comparison=comparison, metric=metric, a=tuple(a), b=tuple(b)), protocol.margin(metric)))
    m = len(tests)
    raw = [test.welch.p_value if test is not None and test.welch is not None else 1.0 for test, _ in tests]
    equivalence = [test.equivalence_p(margin) if test is not None else 1.0 for test, margin in tests]
    adjusted, equivalence_adjusted = holm(raw), holm(equivalence)
    order = sorted(range(m), key=lambda i: raw[i])
    level = {index: protocol.alpha / (m - rank) for rank, index in enumerate(order)}
    verdicts = []
    for index, (test, margin) in enumerate(tests):
        if test is None:
            continue
        verdicts.append(
            _verdict(
                test,
                margin=margin,
                p=raw[index],
                p_holm=adjusted[index],
                equivalence_p=equivalence[index],
                equivalence_holm=equivalence_adjusted[index],
                holm_level=level[index],
                alpha=protocol.alpha,
                strictest=protocol.alpha / max(1, m),
                conditions=conditions,
            )
        )
    declared_names = {comparison.name for comparison, _ in declared}
    for comparison in extra:
        if comparison.name in declared_names:
            continue
        for metric in comparison.metrics or protocol.metrics:
            a, b = values(comparison.first, metric), values(comparison.second, metric)
            if a is None or b is None:
                continue
            test = Test(comparison=comparison, metric=metric, a=tuple(a), b=tuple(b))
            margin = protocol.margin(metric)
            p = test.welch.p_value if test.welch is not None else 1.0
            e = test.equivalence_p(margin)
            verdicts.append(
                _verdict(
                    test,
                    margin=margin,
                    p=p,
                    p_holm=p,
                    equivalence_p=e,
                    equivalence_holm=e,
                    holm_level=protocol.alpha,
                    alpha=protocol.alpha,
                    strictest=protocol.alpha,
                    conditions=conditions,
                    in_family=False,
                )
            )
    return verdicts


def _verdict(
    test: Test,
    *,
    margin: float,
    p: float,
    p_holm: float,
    equivalence_p: float,
    equivalence_holm: float,
    holm_level: float,
    alpha: float,
    strictest: float,
    conditions: Mapping[str, Sequence[str]] | None,
    in_family: bool = True,
) -> Verdict:
    """The verdict from the test's numbers: ``strictest`` is the level its detectable difference is
    sized at; a comparison outside the family is shown, never decided."""
    word: Word
    if not in_family:
        word = "outside the family"
    elif test.untested or test.welch is None:
        word = "not tested"
    elif p_holm < alpha:
        word = "higher" if test.welch.difference > 0 else "lower"
    elif equivalence_holm < alpha:
        word = "equivalent"
    else:
        word = "not decided"
    return Verdict(
        test=test,
        word=word,
        margin=margin,
        p=p,
        p_holm=p_holm,
        equivalence_p=equivalence_p,
        equivalence_holm=equivalence_holm,
        holm_level=holm_level,
        detectable=_detectable(test, strictest),
        conditions=matching(test.comparison, conditions),
    )


def _detectable(test: Test, alpha: float) -> float | None:
    if test.untested:
        return None
    sds = (statistics.stdev(test.x), statistics.stdev(test.y))
    if sum(sds) == 0:
        return None
    return detectable_difference(len(test.x), *sds, n_b=len(test.y), alpha=alpha, power=POWER)


def matching(comparison: Comparison, conditions: Mapping[str, Sequence[str]] | None) -> str:
    """'' when both arms' seeds ran under the same condition (code and numerics: ``train.provenance``),
    or under the same mix of conditions in the same shares (balanced across arms); otherwise what
    differs, in words. Seeds without a record count as 'not recorded'."""
    if conditions is None:
        return ""
    first, second = conditions.get(comparison.first), conditions.get(comparison.second)
    if not first or not second:
        return ""
    shares = [{k: v / len(seeds) for k, v in Counter(seeds).items()} for seeds in (first, second)]
    if shares[0] == shares[1]:
        return ""

    def described(arm: str, seeds: Sequence[str]) -> str:
        counted = Counter(seeds)
        return f"{arm} " + ", ".join(f"{n} at {condition}" for condition, n in sorted(counted.items()))

    return (
        "arms ran under different conditions: "
        + described(comparison.first, first)
        + "; "
        + described(comparison.second, second)
    )
