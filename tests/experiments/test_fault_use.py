"""Scoring a run's camera use against the fault schedule of each episode's seed."""

from __future__ import annotations

from typing import Any

import numpy as np

from marl_switch.control.controllers import make_controller
from marl_switch.control.reaching import ArmModel
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.faults import CameraFaults, FaultConfig
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.envs.system import SystemView
from marl_switch.experiments.fault_use import faulty_shares, random_switching_shares
from marl_switch.train.episode import run_episode
from marl_switch.train.observers import StepLog

FAULTS = FaultConfig(
    head=CameraFaults(kind="blackout", mean_steps_between=6, mean_outage=6),
    hand=CameraFaults(kind="freeze", mean_steps_between=8, mean_outage=3),
)


class FaultSeen:
    """Whether each observation acted on came from a faulty camera, read off the infos."""

    def __init__(self) -> None:
        self.faulty: list[bool] = []

    def on_reset(self, system: Any, episode: int, observation: Any, info: dict[str, Any]) -> None:
        self._info = info

    def on_step(self, actions: Any, info: dict[str, Any], step: Any) -> None:
        self.faulty.append(info["camera_fault"][info["camera"]] != "none")


def test_the_schedule_scores_a_step_log_as_the_infos_say():
    config = SawyerSwitchConfig(faults=FAULTS, max_cycles=25)
    model = ArmModel(config)
    controller = make_controller("switching", config, model)
    env = SawyerSwitchEnv(config)
    system = SystemView(env)
    rows: list[dict[str, Any]] = []
    seeds = [11, 12, 13]
    expected = []
    for episode, seed in enumerate(seeds):
        seen = FaultSeen()
        run_episode(system, controller, episode=episode, env_seed=seed, epsilon=0.0, learn=False,
                    observers=[StepLog(rows), seen])  # fmt: skip
        expected.append(float(np.mean(seen.faulty)))
    env.close()
    model.close()
    assert faulty_shares(config, rows, seeds) == expected
    assert any(0 < share < 1 for share in expected)


def test_random_switching_looks_through_a_faulty_camera_about_half_as_often_as_it_fails():
    head_only = FaultConfig(head=CameraFaults(kind="blackout", mean_steps_between=10, mean_outage=10))
    config = SawyerSwitchConfig(faults=head_only)
    shares = random_switching_shares(config, list(range(400)))
    assert abs(np.mean(shares) - 0.5 * 0.5) < 0.03  # the camera is the head half the time, the head out half
