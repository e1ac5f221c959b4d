"""The rule that turns a Welch test into an answer: yes, no or not decided.

An answer never says more than the numbers: it is **yes** iff the difference is significant
(p < ``ALPHA``) in the claimed direction; **no** iff it is significant the other way, or the
95 % interval of the difference lies inside (-margin, +margin), the smallest difference worth
detecting (an equivalence shown with enough power); otherwise **not decided**.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

from marl_switch.experiments.stats import ALPHA, Comparison

Answer = Literal["yes", "no", "not decided"]
RULE = (
    f"yes iff the difference is significant (Welch p < {ALPHA:g}) in the claimed direction; no iff it is "
    "significant the other way, or its 95 % interval lies inside +-delta (the smallest difference worth "
    "detecting, from the power analysis: an equivalence); otherwise not decided"
)
"""The rule in words, printed on the results page."""


def _decide(comparison: Comparison | None, margin: float, alpha: float, if_equivalent: Answer) -> Answer:
    """yes / no by the sign of a significant a - b; ``if_equivalent`` when its 95 % interval lies
    inside +-margin; otherwise (or with too few seeds to test: None) not decided."""
    if comparison is None:
        return "not decided"
    if comparison.p_value < alpha:
        return "yes" if comparison.difference > 0 else "no"
    if -margin < comparison.low and comparison.high < margin:
        return if_equivalent
    return "not decided"


def answer(comparison: Comparison | None, margin: float, *, alpha: float = ALPHA) -> Answer:
    """The answer to 'is a - b > 0?' from the Welch test of a - b (None: too few seeds to test);
    an equivalence answers no."""
    return _decide(comparison, margin, alpha, if_equivalent="no")


def all_of(answers: Sequence[Answer]) -> Answer:
    """A claim made of several (beats head AND beats hand): yes iff every part is yes, no iff any
    part is no, otherwise not decided."""
    if not answers:
        return "not decided"
    if "no" in answers:
        return "no"
    return "yes" if all(a == "yes" for a in answers) else "not decided"


def reaches(comparison: Comparison | None, margin: float, *, alpha: float = ALPHA) -> Answer:
    """The answer to 'does a come back to b's level?' from the Welch test of a - b: yes iff a is
    significantly above b or equivalent to it (interval inside +-margin); no iff significantly
    below; otherwise not decided."""
    return _decide(comparison, margin, alpha, if_equivalent="yes")
