"""The switching controls: random-switch (the camera drawn at random), extrinsic-switch (the switcher
trained on r_ext) and the diagnostic rule-switch (diagnose's switching rule picks the camera); they
train, resume exactly and evaluate at tiny budgets."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from marl_switch.envs.faults import CameraFaults, FaultConfig
from marl_switch.envs.system import SystemView
from marl_switch.results import CHECKPOINT
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.train import config_io
from marl_switch.train.config import EVALUATION_SEED, TrainConfig
from marl_switch.train.episode import run_episode
from marl_switch.train.policy import ControllerCameras, LearnedPolicy
from marl_switch.train.trainer import build_env, build_policy, evaluate, train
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


@pytest.mark.parametrize("agent", ["random-switch", "extrinsic-switch", "rule-switch"])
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


def test_rule_switch_looks_through_the_camera_the_switching_rule_picks(monkeypatch):
    """The camera of step k + 1 is the one diagnose's switching-perception controller, fed the same
    observations and infos afresh, picks at step k; the stored switcher action is that camera (the
    switcher head learns the rule's switches). Rejects the learned switcher's choice and a rule
    that keeps one controller's estimate across envs or episodes."""
    from marl_switch.control.controllers import make_controller
    from marl_switch.control.reaching import ArmModel

    blackouts = FaultConfig(head=CameraFaults(kind="blackout", mean_steps_between=6.0, mean_outage=4.0))
    config = fast(variant="rule-switch", episodes=2, env=dataclasses.replace(FAST.env, max_cycles=30, faults=blackouts))
    assert config.variant_spec.diagnostic and config.run_env.cameras == "switch"
    env = build_env(config)
    policy = build_policy(config, SystemView(env), np.random.default_rng(0))
    assert isinstance(policy, ControllerCameras)
    stored: list[np.ndarray] = []
    real_store = policy.learner.store

    def store(mode, t, **kw):
        stored.append(t.actions)
        return real_store(mode, t, **kw)

    monkeypatch.setattr(policy.learner, "store", store)
    seen: list[tuple[dict, dict]] = []
    real_reset, real_step = env.reset, env.step
    first = env.possible_agents[0]

    def recording_reset(**kwargs):
        observations, infos = real_reset(**kwargs)
        seen.append((observations[first], infos[first]))
        return observations, infos

    def recording_step(actions):
        result = real_step(actions)
        seen.append((result[0][first], result[4][first]))
        return result

    monkeypatch.setattr(env, "reset", recording_reset)
    monkeypatch.setattr(env, "step", recording_step)
    for episode in (0, 1):
        run_episode(
            SystemView(env), policy, episode=episode, env_seed=5 + episode, epsilon=0.0, learn=True, total_steps=0
        )
    rule = make_controller("switching", config.run_env, ArmModel(config.run_env))
    cameras = [info["camera"] for _, info in seen]
    picks = []
    for observation, info in seen:
        picks.append(CAMERA_NAMES[int(rule.decide(observation, info)[-1])])
    steps = [info["step"] for _, info in seen]
    for k in range(len(seen) - 1):
        if steps[k + 1] != 0:  # not across an episode's end
            assert cameras[k + 1] == picks[k], k
    assert [CAMERA_NAMES[int(actions[-1])] for actions in stored] == [
        pick for k, pick in enumerate(picks[:-1]) if steps[k + 1] != 0
    ]
    assert 5 < cameras.count("hand") < len(cameras) - 5  # the rule switches both ways on these episodes
    env.close()


def test_shared_switch_has_one_network_that_reads_the_observed_camera(monkeypatch):
    """One network and one buffer serve both cameras; its non-image input is the joint angles and a
    one-hot of the camera each observation came from (read here from the infos). Rejects a one-hot
    of the next camera, a missing camera input, and a network per mode."""
    config = fast(variant="shared-switch")
    assert config.modes == ("shared",) and not config.variant_spec.in_default_comparison
    env = build_env(config)
    policy = build_policy(config, SystemView(env), np.random.default_rng(0))
    assert isinstance(policy, LearnedPolicy)
    assert set(policy.learner.online) == {"shared"} and set(policy.learner.buffers) == {"shared"}
    kept: list = []
    monkeypatch.setattr(policy.learner, "store", lambda mode, t, **_: kept.append((mode, t)))
    cameras: list[str] = []
    real_reset, real_step = env.reset, env.step
    first = env.possible_agents[0]

    def recording_reset(**kwargs):
        observations, infos = real_reset(**kwargs)
        cameras.append(infos[first]["camera"])
        return observations, infos

    def recording_step(actions):
        result = real_step(actions)
        cameras.append(result[4][first]["camera"])
        return result

    monkeypatch.setattr(env, "reset", recording_reset)
    monkeypatch.setattr(env, "step", recording_step)
    run_episode(SystemView(env), policy, episode=0, env_seed=1, epsilon=1.0, learn=True, total_steps=0)
    env.close()
    assert {mode for mode, _ in kept} == {"shared"} and {"head", "hand"} <= set(cameras)
    for k, (_, stored) in enumerate(kept):
        assert stored.joints.shape == (9,) and stored.next_mode == 0
        np.testing.assert_array_equal(stored.joints[7:], [cameras[k] == "head", cameras[k] == "hand"])
        np.testing.assert_array_equal(stored.next_joints[7:], [cameras[k + 1] == "head", cameras[k + 1] == "hand"])
