"""The two switching controls: random-switch (the camera drawn at random) and extrinsic-switch
(the switcher trained on r_ext); both train, resume exactly and evaluate at tiny budgets."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from marl_switch.results import CHECKPOINT
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.train import config_io
from marl_switch.train.config import EVALUATION_SEED, TrainConfig
from marl_switch.train.trainer import evaluate, train
from tests.train.helpers import FAST, fast


def test_the_variants_set_the_learner_they_run():
    assert fast(variant="extrinsic-switch").run_learner.switcher_reward == "extrinsic"
    assert fast(variant="switching").run_learner.switcher_reward == "intrinsic"
    assert fast(variant="random-switch").run_learner.switcher_reward == "intrinsic"
    with pytest.raises(ValueError, match=r"learner.switcher_reward='extrinsic': a run sets this field itself"):
        TrainConfig(variant="switching", learner=FAST.learner.__class__(switcher_reward="extrinsic"))
    # the choices hold no variant-derived value, so a config moves between variants by replacing the variant
    back = dataclasses.replace(fast(variant="extrinsic-switch"), variant="switching")
    assert back.run_learner.switcher_reward == "intrinsic" and back == fast(variant="switching")
    saved = config_io.from_dict(TrainConfig, fast(variant="extrinsic-switch").record())
    assert saved == fast(variant="extrinsic-switch")


def test_random_switch_looks_through_the_cameras_its_own_generator_draws(tmp_path):
    """The camera of step k + 1 is draw k of the policy's camera stream (spawned from the run's
    generator), whatever the switcher head says; each draw is uniform over the two cameras."""
    config = fast(variant="random-switch", episodes=2)
    train(config, tmp_path, progress=False)
    steps: list[dict] = []
    evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False, step_log=steps, closed_loop=False)
    draws = np.random.default_rng(EVALUATION_SEED + config.seed).spawn(1)[0]
    for episode in (0, 1):
        cameras = [row["camera"] for row in steps if row["episode"] == episode]
        expected = [CAMERA_NAMES[int(draws.integers(2))] for _ in cameras]  # one draw per step acted on
        assert cameras[1:] == expected[:-1]
    # the learned switcher would choose otherwise: switching with the same seed looks elsewhere
    train(fast(variant="switching", episodes=2), tmp_path / "learned", progress=False)
    learned: list[dict] = []
    evaluate(tmp_path / "learned" / CHECKPOINT, episodes=2, progress=False, step_log=learned, closed_loop=False)
    assert [row["camera"] for row in learned] != [row["camera"] for row in steps]


@pytest.mark.parametrize("agent", ["random-switch", "extrinsic-switch"])
def test_the_controls_resume_exactly_and_evaluate(tmp_path, agent):
    config = fast(variant=agent, episodes=4, checkpoint_every=2)
    train(config, tmp_path / "whole", progress=False)
    train(fast(variant=agent, episodes=2, checkpoint_every=2), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()
    first = evaluate(tmp_path / "whole" / CHECKPOINT, episodes=2, progress=False)
    again = evaluate(tmp_path / "split" / CHECKPOINT, episodes=2, progress=False)
    assert first.rows == again.rows
    assert first.closed_loop is not None
