"""Reference controllers notice faulty cameras from their own pixels, and diagnose reports faults."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from marl_switch.cli import main
from marl_switch.control.controllers import (
    RECHECK_STEPS,
    CameraEstimate,
    ImageCheck,
    make_controller,
    noise_level,
)
from marl_switch.control.reaching import ArmModel
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.domain import DomainConfig
from marl_switch.envs.faults import CameraFaults, FaultConfig
from marl_switch.experiments.diagnose import FAULT_TARGETS, run_diagnosis, summary_markdown, target_checks

SHORT: dict[str, Any] = {"max_cycles": 20}


def shaded(height: int = 80, width: int = 80, offset: int = 0) -> np.ndarray:
    """A live-looking frame: a smooth ramp, no noise."""
    ramp: np.ndarray = ((np.add.outer(np.arange(height), np.arange(width)) + offset) % 256).astype(np.uint8)
    return ramp


@pytest.mark.parametrize("sigma", [5.0, 20.0, 60.0])
def test_the_noise_estimate_recovers_the_noise_level(sigma):
    rng = np.random.default_rng(0)
    flat = np.full((80, 80), 128.0)
    noisy = np.clip(np.rint(flat + rng.normal(0, sigma, flat.shape)), 0, 255).astype(np.uint8)
    assert noise_level(noisy) == pytest.approx(sigma, rel=0.15)
    assert noise_level(shaded()) < 2


def test_the_image_check_calls_each_fault_by_its_look():
    check = ImageCheck(SawyerSwitchConfig())
    rng = np.random.default_rng(1)
    assert check("head", shaded()) == "ok"
    assert check("head", shaded()) == "frozen"  # the same frame again
    assert check("hand", shaded()) == "ok"  # each camera is judged against its own last frame
    assert check("head", np.zeros((80, 80), np.uint8)) == "blank"
    noisy = np.clip(shaded(offset=3) + rng.normal(0, 30, (80, 80)), 0, 255).astype(np.uint8)
    assert check("head", noisy) == "noisy"
    assert check("head", shaded(offset=7)) == "ok"


def test_the_nominal_noise_of_the_domain_is_not_a_fault():
    config = SawyerSwitchConfig(domain=DomainConfig(image_noise=10.0))
    noisy = np.clip(shaded() + np.random.default_rng(2).normal(0, 10, (80, 80)), 0, 255).astype(np.uint8)
    assert ImageCheck(config)("head", noisy) == "ok"
    assert ImageCheck(SawyerSwitchConfig())("head", noisy) == "noisy"


@pytest.fixture
def model():
    arm = ArmModel(SawyerSwitchConfig())
    yield arm
    arm.close()


def test_a_faulty_image_leaves_the_estimate_where_it_was(model):
    config = SawyerSwitchConfig()
    estimate = CameraEstimate(model, np.array([0.6, 0.0, -0.13]), ("head",), ImageCheck(config))
    joints = np.array(config.start_pose)
    seen = {"camera": "head", "cube_centroid": {"head": (40.0, 30.0)}, "step": 0}
    estimate.reset(joints, shaded(), seen)
    assert estimate.sightings == 1
    where = estimate.estimate.copy()
    moved = {"camera": "head", "cube_centroid": {"head": (20.0, 60.0)}, "step": 1}
    estimate.update(joints, np.zeros((80, 80), np.uint8), moved)  # blank: the centroid is not read
    assert estimate.faulty_last_step and estimate.sightings == 1
    np.testing.assert_array_equal(estimate.estimate, where)
    estimate.update(joints, shaded(offset=1), moved)  # a live frame again
    assert estimate.sightings == 2 and not np.allclose(estimate.estimate, where)


def test_switching_looks_elsewhere_and_stays_away_from_a_faulty_camera(model):
    config = SawyerSwitchConfig()
    controller = make_controller("switching", config, model)
    joints = np.array(config.start_pose)
    blank = {"joints": joints, "image": np.zeros((80, 80, 1), np.uint8)}
    nothing = {"head": (-1.0, -1.0), "hand": (-1.0, -1.0)}
    actions = controller.decide(blank, {"camera": "head", "cube_centroid": nothing, "step": 0})
    assert actions[-1] == 2  # the ternary switcher's "hand"
    steps = []
    for step in range(1, RECHECK_STEPS + 2):  # the wrist camera sees nothing; the head camera was faulty
        live = {"joints": joints, "image": shaded(offset=step)[..., None]}
        steps.append(controller.decide(live, {"camera": "hand", "cube_centroid": nothing, "step": step})[-1])
    assert steps[: RECHECK_STEPS - 1] == [1] * (RECHECK_STEPS - 1)  # keep the wrist camera a while
    assert steps[-1] == 0  # then look through the head camera again


def test_head_perception_through_a_dead_head_camera_is_the_blind_reach():
    """With the head camera always blacked out, head-perception never sees the cube, so it
    reaches for the prior mean, step for step the blind controller's reach."""
    dead = FaultConfig(head=CameraFaults(kind="blackout", mean_outage=math.inf))
    config = SawyerSwitchConfig(faults=dead, **SHORT)
    rows = run_diagnosis(config, episodes=3, seed=0, controllers=("blind", "head"), progress=False)
    blind = [r for r in rows if r["controller"] == "blind"]
    head = [r for r in rows if r["controller"] == "head"]
    for a, b in zip(blind, head, strict=True):
        assert a["reward"] == b["reward"] and a["final_distance"] == b["final_distance"]
        assert b["faulty_fraction"] == 1.0 and a["faulty_fraction"] == 1.0  # blind looks through it too


def test_faulty_fraction_counts_the_steps_on_a_faulty_camera():
    faults = FaultConfig(head=CameraFaults(kind="freeze", mean_steps_between=4, mean_outage=4))
    config = SawyerSwitchConfig(faults=faults, **SHORT)
    logs: dict[str, list[dict]] = {"head": []}
    rows = run_diagnosis(config, episodes=3, seed=0, controllers=("head",), progress=False, step_logs=logs)
    assert 0 < np.mean([r["faulty_fraction"] for r in rows]) < 1
    clean = run_diagnosis(SawyerSwitchConfig(**SHORT), episodes=3, seed=0, controllers=("head",), progress=False)
    assert all(r["faulty_fraction"] == 0.0 for r in clean)


def test_the_report_names_the_faults_and_the_fault_targets():
    faults = FaultConfig(hand=CameraFaults(kind="noise", mean_steps_between=5, mean_outage=2, noise_level=40))
    config = SawyerSwitchConfig(faults=faults, **SHORT)
    rows = run_diagnosis(config, episodes=3, seed=0, controllers=("head", "hand", "switching"), progress=False)
    text = summary_markdown(rows, config=config, targets=FAULT_TARGETS)
    assert "- hand camera: noise every 5 steps for 2 on average (29% of steps), noise 40 gray levels" in text
    assert "- head camera: no faults" in text and "| faulty camera |" in text
    statements = [statement for statement, _, _ in target_checks(rows, FAULT_TARGETS)]
    assert "switching beats head-perception by at least 0.05 m in reward (p < 0.01)" in statements


def test_diagnose_takes_fault_flags(tmp_path, capsys):
    out = tmp_path / "faults"
    argv = ["diagnose", "--episodes", "2", "--controllers", "head,switching", "--out", str(out), "--no-progress"]
    argv += ["--env.max-cycles", "10", "--env.faults.head.kind", "blackout", "--env.faults.head.mean-outage", "inf"]
    assert main(argv) == 0
    table = (out / "sensor_value.md").read_text()
    assert "- head camera: blackout always" in table
    assert "| head-perception | 0.000 | 0.000 | 1.000 |" in table  # no wrist, no cube seen through a dead camera
