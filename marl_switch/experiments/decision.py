"""A results folder's decision: its protocol applied to its runs, with rliable's aggregates.

Every page that decides (a ``compare`` folder's, each task of a study, the transfer questions)
builds one ``Decision`` from its arms (variants and transfer groups, each a list of runs) and its
reference rows, so that a comparison reads the same on every page that shows it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

from marl_switch.experiments import aggregate, protocol, scores, verdicts
from marl_switch.experiments.loading import Run
from marl_switch.experiments.protocol import METRICS, Comparison, Protocol
from marl_switch.experiments.verdicts import Verdict
from marl_switch.results import ResultsDir
from marl_switch.train import provenance

NO_PROTOCOL = (
    "no protocol.json declared here: the project's default rule (marl_switch/experiments/protocol.py), applied "
    "after the runs, with every comparison this page makes as its family"
)
NOT_RECORDED = "not recorded"


def run_condition(run: Run) -> str:
    """The code and numerics a run trained under (``train.provenance``), its sessions' in order."""
    conditions = provenance.conditions(run.path.path)
    return " then ".join(conditions) if conditions else NOT_RECORDED


@dataclass(frozen=True, kw_only=True)
class Decision:
    """The verdicts of a folder's family, and the aggregates beside them."""

    protocol: Protocol
    arms: Mapping[str, Sequence[Run]]
    reference: Mapping[str, list[dict[str, float]]]
    extra: tuple[Comparison, ...] = ()
    """Comparisons a page makes beyond the declared family (shown, never decided)."""

    @cached_property
    def halfway(self) -> float | None:
        return scores.halfway(dict(self.reference))

    def values(self, arm: str, metric: str) -> list[float | None] | None:
        """The arm's seed values of a metric (its evaluated seeds for the held-out metrics); None without the arm."""
        return self._values.get((arm, metric))

    @cached_property
    def _values(self) -> dict[tuple[str, str], list[float | None]]:
        """Every arm's values of every metric, computed once (a learning speed walks a whole training curve)."""
        table = {}
        for arm, runs in self.arms.items():
            for metric in METRICS:
                chosen = [run for run in runs if run.evaluation] if metric in ("reward", "success") else list(runs)
                if chosen:
                    table[arm, metric] = [scores.seed_value(run, metric, self.halfway) for run in chosen]
        return table

    @cached_property
    def conditions(self) -> dict[str, list[str]] | None:
        """Per arm, each seed's condition; None when no run of the folder has a record."""
        found = {arm: [run_condition(run) for run in runs] for arm, runs in self.arms.items()}
        if all(condition == NOT_RECORDED for seeds in found.values() for condition in seeds):
            return None
        return found

    @cached_property
    def verdicts(self) -> list[Verdict]:
        return verdicts.decide(self.protocol, self.values, self.extra, self.conditions)

    def verdict(self, first: str, second: str, metric: str) -> Verdict | None:
        name = f"{first} - {second}"
        return next((v for v in self.verdicts if v.test.comparison.name == name and v.metric == metric), None)

    @cached_property
    def improvement(self) -> dict[str, aggregate.Estimate]:
        """Per comparison tested on the primary metric, rliable's probability of improvement."""
        found = {}
        for verdict in self.verdicts:
            if verdict.metric != self.protocol.primary or verdict.test.untested:
                continue
            found[verdict.test.comparison.name] = aggregate.probability_of_improvement(
                verdict.test.x, verdict.test.y, reps=self.protocol.bootstrap_reps, seed=self.protocol.bootstrap_seed
            )
        return found

    @cached_property
    def aggregates(self) -> dict[str, dict[str, aggregate.Estimate]]:
        """Per arm and held-out metric, rliable's interquartile mean with its stratified-bootstrap interval."""
        found: dict[str, dict[str, aggregate.Estimate]] = {}
        for arm in self.arms:
            for metric in ("reward", "success"):
                values = self.values(arm, metric)
                if values is None or len(values) < 2 or None in values:
                    continue
                found.setdefault(arm, {})[metric] = aggregate.iqm(
                    [float(v) for v in values if v is not None],
                    reps=self.protocol.bootstrap_reps,
                    seed=self.protocol.bootstrap_seed,
                )
        return found

    def profile_scores(self) -> dict[str, list[float]]:
        """Per arm with two or more evaluated seeds, its seeds' primary metric (the performance profile's)."""
        found = {}
        for arm in self.arms:
            values = self.values(arm, self.protocol.primary)
            if values is not None and len(values) >= 2 and None not in values:
                found[arm] = [float(v) for v in values if v is not None]
        return found

    def conditions_line(self) -> str:
        """Once per page: whether its arms' conditions are known, and which comparisons they spoil."""
        if self.conditions is None:
            return (
                "No run here records the code and numerics it trained under (provenance.json): whether the arms "
                "ran under matched conditions is not known."
            )
        flagged = sorted({v.test.comparison.name for v in self.verdicts if v.conditions})
        distinct = sorted({c for seeds in self.conditions.values() for c in seeds})
        if not flagged:
            if len(distinct) == 1:
                return f"Every run trained under one condition: {distinct[0]} (provenance.json)."
            return "Every comparison's arms ran under the same conditions in the same shares (provenance.json)."
        return (
            f"**Arms that ran under different code or numerics** (provenance.json; conditions: {'; '.join(distinct)}): "
            f"{', '.join(flagged)}. Each of their verdict lines says so."
        )


def load_protocol(folder: ResultsDir, family: tuple[Comparison, ...]) -> Protocol:
    """The folder's declared protocol; without one, the default rule over ``family`` (and the page says so)."""
    declared = protocol.load(folder.path)
    return declared if declared is not None else Protocol(declared=NO_PROTOCOL, family=family)
