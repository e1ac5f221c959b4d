"""The verdict rule a results folder declares before its runs: ``protocol.json``.

Every results page (``compare``'s, the study's, the transfer's) decides its comparisons by one
rule, and the rule is data: which metric is primary, which are secondary, the family of
comparisons whose p-values are corrected together (Holm-Bonferroni), the familywise level alpha,
an equivalence margin per metric with its reason, and the seed of the bootstrap that the
aggregate intervals draw. ``compare``, ``study`` and ``transfer`` write the default protocol
into a folder that has none *before* its first run, and never rewrite one: a rule changed after
the results were seen is no rule. A folder whose runs predate its protocol says so in
``declared``, and every page prints it.

Only what a user chooses is stored; each metric's label, unit and digits are derived here
(``METRICS``), so a protocol file names metrics, not their formatting.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from marl_switch.results import atomic_write_text


@dataclass(frozen=True, kw_only=True)
class MetricSpec:
    """How a metric is named and written (derived, never stored)."""

    label: str
    unit: str
    digits: int

    def value(self, number: float, *, sign: bool = False) -> str:
        """``number`` with this metric's digits (and a sign for differences) and unit."""
        text = f"{number:{'+' if sign else ''}.{self.digits}f}"
        return f"{text} {self.unit}" if self.unit else text


METRICS: dict[str, MetricSpec] = {
    "reward": MetricSpec(label="held-out reward", unit="m", digits=3),
    "success": MetricSpec(label="success", unit="", digits=2),
    "area": MetricSpec(label="area under the training curve", unit="m", digits=3),
    "halfway": MetricSpec(label="episodes to halfway", unit="episodes", digits=0),
}
"""Every metric a protocol may name. reward: a seed's mean greedy return over the held-out episodes;
success: its share of them reached; area: the mean training reward over all its episodes; halfway:
the episode at which its trailing 50-episode training mean first passes halfway from the blind reach
to head-perception (``scores.learning_speed``)."""

DEFAULT_MARGINS: dict[str, tuple[float, str]] = {
    "reward": (
        0.02,
        "0.02 m, fixed (the verdict issue's example): below what the reference controllers say switching adds "
        "on the faults task's 100 held-out episodes over either camera alone (switching-perception +0.024 m "
        "over head-perception, +0.060 m over hand-perception), so a difference inside it is smaller than the "
        "gain the task was made to show",
    ),
    "success": (0.05, "0.05: five of the 100 held-out episodes"),
    "area": (0.02, "0.02 m, as the reward's: the area is the training curve's mean reward per episode"),
    "halfway": (100.0, "100 episodes: two trailing windows of the curve, 5 % of a 2000-episode run"),
}
"""The project's margins, each with its reason, as every protocol written by default holds them."""
DEFAULT_ALPHA = 0.05


def default_margins() -> dict[str, Margin]:
    return {name: Margin(value=value, reason=reason) for name, (value, reason) in DEFAULT_MARGINS.items()}


DEFAULT_BOOTSTRAP_REPS = 1000
"""Stratified-bootstrap resamples for rliable's intervals. rliable calls SciPy once per resample (about
3 s per probability of improvement at 2000), and a compare page makes a dozen; at 3-5 seeds the Monte
Carlo error of an interval's ends at 1000 resamples is far below the interval's width."""


@dataclass(frozen=True, kw_only=True)
class Comparison:
    """One declared comparison: ``first`` against ``second`` on ``metrics`` (empty: every metric of
    the protocol). Arms are variant names, or a transfer group (``finetune``, ``scratch``, ``source``)."""

    first: str
    second: str
    metrics: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return f"{self.first} - {self.second}"


@dataclass(frozen=True, kw_only=True)
class Margin:
    value: float
    reason: str


@dataclass(frozen=True, kw_only=True)
class Protocol:
    """A folder's declared rule. ``family``: the comparisons corrected together; each is tested on
    ``primary`` and every ``secondary`` metric (or its own ``metrics``)."""

    declared: str
    """Where and when the rule was declared, as the page says it: 'protocol.json, declared before the
    first run (...)', or why it was not."""
    family: tuple[Comparison, ...]
    primary: str = "reward"
    secondary: tuple[str, ...] = ("success", "area", "halfway")
    alpha: float = DEFAULT_ALPHA
    margins: Mapping[str, Margin] = field(default_factory=lambda: default_margins())
    bootstrap_reps: int = DEFAULT_BOOTSTRAP_REPS
    bootstrap_seed: int = 0

    def __post_init__(self) -> None:
        for name in (self.primary, *self.secondary):
            if name not in METRICS:
                raise ValueError(f"unknown metric {name!r} in the protocol; expected one of {sorted(METRICS)}")
            if name not in self.margins:
                raise ValueError(f"the protocol gives no equivalence margin for its metric {name!r}")
            if not self.margins[name].value > 0:
                raise ValueError(f"the margin of {name!r} must be > 0, got {self.margins[name].value!r}")
        if self.primary in self.secondary:
            raise ValueError(f"the primary metric {self.primary!r} is also listed as secondary")
        if not 0 < self.alpha < 1:
            raise ValueError(f"alpha must be in (0, 1), got {self.alpha!r}")
        if self.bootstrap_reps < 100:
            raise ValueError(f"bootstrap_reps must be >= 100, got {self.bootstrap_reps!r}")
        for comparison in self.family:
            if comparison.first == comparison.second:
                raise ValueError(f"a comparison of {comparison.first!r} with itself in the family")
            for name in comparison.metrics:
                if name not in self.metrics:
                    raise ValueError(
                        f"comparison {comparison.name} names metric {name!r}, not one of the protocol's {self.metrics}"
                    )
        names = [comparison.name for comparison in self.family]
        if len(set(names)) != len(names):
            raise ValueError(f"the family lists a comparison twice: {names}")

    @property
    def metrics(self) -> tuple[str, ...]:
        return (self.primary, *self.secondary)

    def tests(self) -> list[tuple[Comparison, str]]:
        """Every (comparison, metric) of the family, in declared order: the hypotheses Holm corrects."""
        return [(c, metric) for c in self.family for metric in (c.metrics or self.metrics)]

    def margin(self, metric: str) -> float:
        return self.margins[metric].value

    def markdown(self) -> list[str]:
        """The rule as a page prints it."""
        primary = METRICS[self.primary]
        lines = [
            f"**The rule** ({self.declared}). Primary metric: {primary.label}; "
            f"secondary: {', '.join(METRICS[name].label for name in self.secondary)}. Each comparison of the "
            f"family ({plural(len(self.family), 'comparison')}, {plural(len(self.tests()), 'test')}) gets one of "
            "four verdicts: "
            "**higher** or **lower** (Welch's two-sided test, Holm-adjusted p < alpha), **equivalent** within "
            "the metric's margin (two one-sided Welch tests, TOST, Holm-adjusted over the family at the same "
            f"alpha), or **not decided**, with its 95 % interval. alpha = {self.alpha:g} over the family. "
            "Margins:",
            "",
        ]
        for name in self.metrics:
            lines.append(
                f"- {METRICS[name].label}: ±{METRICS[name].value(self.margin(name))} ({self.margins[name].reason})"
            )
        return lines

    def to_dict(self) -> dict[str, Any]:
        return {
            "declared": self.declared,
            "primary": self.primary,
            "secondary": list(self.secondary),
            "alpha": self.alpha,
            "margins": {name: {"value": m.value, "reason": m.reason} for name, m in self.margins.items()},
            "family": [
                {"first": c.first, "second": c.second, **({"metrics": list(c.metrics)} if c.metrics else {})}
                for c in self.family
            ],
            "bootstrap": {"reps": self.bootstrap_reps, "seed": self.bootstrap_seed},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Protocol:
        known = {"declared", "primary", "secondary", "alpha", "margins", "family", "bootstrap"}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown protocol keys {sorted(unknown)}; expected {sorted(known)}")
        bootstrap = data.get("bootstrap", {})
        return cls(
            declared=str(data["declared"]),
            primary=str(data.get("primary", "reward")),
            secondary=tuple(data.get("secondary", ("success", "area", "halfway"))),
            alpha=float(data.get("alpha", DEFAULT_ALPHA)),
            margins={
                name: Margin(value=float(m["value"]), reason=str(m["reason"]))
                for name, m in data.get("margins", {}).items()
            }
            or default_margins(),
            family=tuple(
                Comparison(first=str(c["first"]), second=str(c["second"]), metrics=tuple(c.get("metrics", ())))
                for c in data["family"]
            ),
            bootstrap_reps=int(bootstrap.get("reps", DEFAULT_BOOTSTRAP_REPS)),
            bootstrap_seed=int(bootstrap.get("seed", 0)),
        )


def plural(count: int, noun: str) -> str:
    return f"{count} {noun}{'' if count == 1 else 's'}"


PROTOCOL_FILE = "protocol.json"


def load(folder: Path) -> Protocol | None:
    """The protocol a folder declares, None without one; a clear error for a file that does not parse."""
    path = folder / PROTOCOL_FILE
    if not path.is_file():
        return None
    try:
        return Protocol.from_dict(json.loads(path.read_text()))
    except (ValueError, KeyError, TypeError) as error:  # json.JSONDecodeError is a ValueError
        raise ValueError(f"{path} is not a valid protocol: {error}") from error


def write(folder: Path, protocol: Protocol) -> Path:
    path = folder / PROTOCOL_FILE
    atomic_write_text(path, json.dumps(protocol.to_dict(), indent=2) + "\n")
    return path


TRANSFER_COMPARISONS = (
    Comparison(first="finetune", second="scratch", metrics=("reward", "success")),
    Comparison(first="finetune", second="source", metrics=("reward", "success")),
)
"""The transfer experiment's questions (does fine-tuning help; does it come back to the source's
level), on the held-out metrics only: their training curves run in another domain."""


def default_family(variants: Iterable[str], pairs: Sequence[tuple[str, str]], transfer: bool) -> tuple[Comparison, ...]:
    """The comparisons among ``variants`` of ``pairs`` (``figures.comparison_pairs``), then the transfer's."""
    present = set(variants)
    family = [Comparison(first=a, second=b) for a, b in pairs if a in present and b in present]
    return (*family, *(TRANSFER_COMPARISONS if transfer else ()))


def ensure(folder: Path, family: tuple[Comparison, ...], declared: str) -> tuple[Protocol, list[str]]:
    """The folder's protocol, written with ``family`` first when it has none (before any run: the
    caller's job); with the comparisons of ``family`` the existing one lacks, as warnings."""
    existing = load(folder)
    if existing is None:
        protocol = Protocol(declared=declared, family=family)
        write(folder, protocol)
        return protocol, []
    declared_names = {c.name for c in existing.family}
    missing = [c.name for c in family if c.name not in declared_names]
    warnings = (
        [
            f"{folder / PROTOCOL_FILE} does not declare {', '.join(missing)}: those comparisons are shown outside "
            "the family (descriptive, not decided). Add them to its family before their runs to have them decided."
        ]
        if missing
        else []
    )
    return existing, warnings
