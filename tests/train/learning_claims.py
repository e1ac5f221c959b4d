"""What the learning tests claim, defined once for the suite and for the margin script.

A learning test trains a small run and asserts something a user needs of the learner: more
reward than a reference it names, or the closed-loop verdict. The suite runs each claim at
seed 0; ``python -m benchmarks.learning_test_margins`` runs it on more seeds and prints each
seed's margin, so that a test's docstring can say how far from its threshold the worst seed
was (a claim whose worst margin is thin is a test that fails on the next machine).

A claim is a conjunction of ``Outcome``s, each "a figure above a threshold". Its margin is
how far above, as a share of the threshold: (figure - threshold) / |threshold|.

The setting is simpler than the default so that the runs fit the suite: marl-switch v0's task
(the ``v0`` preset: bare flange, centre-crop images, the open table, one start distribution)
with a static cube, 40 x 40 images, kinematic joints and smaller heads. Runs are seeded, but
float rounding differs between CPUs: the runs of two CPUs part at the first greedy action the
rounding flips (after about 50 updates) and are then two draws of one random process. So a run's
outcome is fixed only per platform, and the margins are measured over seeds and numerics paths
(``numerics_paths.py``).

The learner averages its policy (``policy_average`` 0.01): a DQN's greedy policy churns from
update to update, and which policy the last update leaves is a draw that the CPU's rounding
decides; without the average the switching claim failed on 4 of 10 seeds on an AVX-512 CPU and
on none on AVX2 kernels (docs/learning.md section 11). Training is the same with or without it.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.envs.presets import task_preset
from marl_switch.train import TrainConfig, evaluate, train
from marl_switch.train.closed_loop import CLOSED_LOOP, ClosedLoopCriteria
from marl_switch.train.trainer import CHECKPOINT, Evaluation
from tests.train.numerics_paths import PATHS, kernels

SIMPLE = TrainConfig(
    episodes=100,
    seed=0,
    tensorboard=False,
    checkpoint_every=1000,
    env=task_preset(
        "v0",
        image_size=(40, 40),
        cube=dataclasses.replace(task_preset("v0").cube, model="static"),
        sim=dataclasses.replace(task_preset("v0").sim, control="kinematic"),
    ),
    network=NetworkConfig(head_hidden=(64, 32)),
    learner=LearnerConfig(epsilon_decay=0.97, policy_average=0.01),
)
EVALUATION_EPISODES = 10
"""Held-out episodes (the same for every run: evaluation seeds do not depend on the run's seed)."""
REFERENCE_EPISODES = 1
"""The random reference is a ``random`` run: it learns nothing, so one training episode does."""


@dataclass(frozen=True)
class Outcome:
    """One part of a claim: ``figure`` must be above ``threshold`` (at or above when ``inclusive``)."""

    name: str
    figure: float
    threshold: float
    inclusive: bool = False

    @property
    def holds(self) -> bool:
        return self.figure >= self.threshold if self.inclusive else self.figure > self.threshold

    @property
    def margin(self) -> float:
        """(figure - threshold) / |threshold|: 0.2 means 20 % above the threshold."""
        return (self.figure - self.threshold) / abs(self.threshold)

    def describe(self) -> str:
        return f"{self.name} {self.figure:.4g} against {self.threshold:.4g} (margin {self.margin:+.0%})"


@dataclass(frozen=True)
class Claim:
    """A training run and what its greedy evaluation must show, against the random policy's."""

    name: str
    config: TrainConfig
    """The run at seed 0; ``at(seed)`` gives other seeds."""
    judge: Callable[[Evaluation, Evaluation], list[Outcome]]
    """(learned, random reference) -> the outcomes that must all hold."""

    def at(self, seed: int, path: str = "native") -> TrainConfig:
        """The run at ``seed``, with the learner fields numerics ``path`` changes (numerics_paths.py)."""
        changes = PATHS[path].learner_changes
        learner = dataclasses.replace(self.config.learner, **changes) if changes else self.config.learner
        return dataclasses.replace(self.config, seed=seed, learner=learner)


def trained(config: TrainConfig, folder: Path) -> Evaluation:
    """Train ``config`` in ``folder`` and evaluate its checkpoint greedily on the held-out episodes."""
    train(config, folder, progress=False)
    return evaluate(folder / CHECKPOINT, episodes=EVALUATION_EPISODES, progress=False)


def random_reference(folder: Path) -> Evaluation:
    """The random policy (seed 0) on the same held-out episodes. It is the same at every learner
    seed: what a seed stands in for is another platform's rounding of the learner's updates, and
    the random policy's actions involve no float arithmetic."""
    return trained(dataclasses.replace(SIMPLE, variant="random", episodes=REFERENCE_EPISODES, seed=0), folder)


def outcomes(claim: Claim, seed: int, folder: Path, path: str = "native") -> list[Outcome]:
    """Train and judge ``claim`` at ``seed`` (its run and the reference in sub-folders of ``folder``),
    with numerics ``path``'s learner fields; its environment variables are the caller's to set
    (``numerics_paths.run_claim`` runs a path in a process of its own)."""
    return claim.judge(trained(claim.at(seed, path), folder / claim.name), random_reference(folder / "random"))


def reward_gain(minimum: float) -> Callable[[Evaluation, Evaluation], list[Outcome]]:
    """The learned policy's mean return exceeds the random policy's by more than ``minimum`` (m)."""

    def judge(learned: Evaluation, reference: Evaluation) -> list[Outcome]:
        return [Outcome("return above random (m)", learned.mean_return - reference.mean_return, minimum)]

    return judge


def closes_the_loop(min_return: float) -> Callable[[Evaluation, Evaluation], list[Outcome]]:
    """The closed-loop verdict (its two thresholds, as the check applies them) and a return above ``min_return``."""
    criteria = ClosedLoopCriteria()

    def judge(learned: Evaluation, reference: Evaluation) -> list[Outcome]:
        figures = learned.closed_loop
        assert figures is not None, "the claim needs the closed-loop check"
        verdict = [
            Outcome("action divergence", figures.action_divergence, criteria.min_action_divergence, inclusive=True),
            Outcome("follow gain", figures.follow_gain, criteria.min_follow_gain, inclusive=True),
        ]
        closed = all(outcome.holds for outcome in verdict)
        assert closed == (figures.verdict == CLOSED_LOOP), f"the outcomes disagree with the check: {figures.verdict}"
        return [*verdict, Outcome("return (m)", learned.mean_return, min_return)]

    return judge


REPLAY_4 = dataclasses.replace(SIMPLE.learner, updates_per_trigger=4)
REPLAY_8 = dataclasses.replace(SIMPLE.learner, updates_per_trigger=8)
"""4 or 8 gradient steps per D new transitions (8: the ``replay`` preset's, the default learner's).
With the paper's one step, head-only at 250 episodes failed on 3 of 10 seeds and switching at 500
episodes on seed 0 (results/learning/test-margins.md has every trial)."""

HEAD_REWARD = Claim(
    "head-reward",
    dataclasses.replace(SIMPLE, variant="head", episodes=200, learner=REPLAY_8),
    reward_gain(0.25),
)
SWITCHING_REWARD = Claim(
    "switching-reward",
    dataclasses.replace(SIMPLE, variant="switching", episodes=300, learner=REPLAY_4),
    reward_gain(0.25),
)
STATE_CLOSED_LOOP = Claim(
    "state-closed-loop",
    dataclasses.replace(SIMPLE, variant="state", episodes=150, learner=REPLAY_4),
    closes_the_loop(0.1),
)
CLAIMS = {claim.name: claim for claim in (HEAD_REWARD, SWITCHING_REWARD, STATE_CLOSED_LOOP)}


def main(arguments: list[str]) -> None:
    """``python -m tests.train.learning_claims CLAIM SEED PATH FOLDER``: one claim's outcomes and the
    kernels that computed them, as one JSON line (what ``numerics_paths.run_claim`` reads). For a
    learner with ``policy_average`` it also judges the same run's final online weights
    (``online_outcomes``, not part of the claim): what the claim would say without the average."""
    name, seed, path, where = arguments
    claim, folder = CLAIMS[name], Path(where)
    config = claim.at(int(seed), path)
    reference = random_reference(folder / "random")
    found = claim.judge(trained(config, folder / claim.name), reference)
    result: dict[str, object] = {"outcomes": [dataclasses.asdict(outcome) for outcome in found], "kernels": kernels()}
    if config.learner.policy_average > 0:
        checkpoint = folder / claim.name / CHECKPOINT
        online = evaluate(checkpoint, episodes=EVALUATION_EPISODES, progress=False, online_weights=True)
        result["online_outcomes"] = [dataclasses.asdict(outcome) for outcome in claim.judge(online, reference)]
    print(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
