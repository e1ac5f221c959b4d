"""Infos keep one structure from reset to the last step, in every camera setup and on both faces.

Libraries that stack infos into arrays (Tianshou's buffers, a DataFrame of steps) need the
same keys, types and shapes at every step; the structure is read off each info independently
of the env's own code and compared with the one at the first reset.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import SWITCHER
from marl_switch.envs.faults import CameraFaults, FaultConfig

FAULTS = FaultConfig(
    head=CameraFaults(kind="blackout", mean_steps_between=5, mean_outage=3),
    hand=CameraFaults(kind="freeze", mean_steps_between=4, mean_outage=3),
)

SETUPS: dict[str, dict[str, Any]] = {
    "switch": {},
    "head": {"cameras": "head"},
    "hand": {"cameras": "hand"},
    "both": {"cameras": "both"},
    "switch_all_cameras": {"render_all_cameras": True},
    "switch_numeric": {"info_format": "numeric"},
    "switch_faults": {"faults": FAULTS},
    "switch_faults_all_cameras_numeric": {"faults": FAULTS, "render_all_cameras": True, "info_format": "numeric"},
}
STEPS = 200
MAX_CYCLES = 40  # several episodes, so terminal steps and resets are among the 200


def structure(value: Any) -> Any:
    """Keys, types and shapes of a (nested) info value, without its numbers."""
    if isinstance(value, dict):
        return {key: structure(item) for key, item in value.items()}
    if isinstance(value, np.ndarray):
        return ("ndarray", value.dtype.str, value.shape)
    return type(value).__name__


def parallel_infos(overrides: dict[str, Any], rng: np.random.Generator) -> list[dict[str, Any]]:
    env = sawyer_switch_v0.parallel_env(max_cycles=MAX_CYCLES, **overrides)
    _, infos = env.reset(seed=0)
    seen = [*infos.values()]
    for _ in range(STEPS):
        if not env.agents:
            _, infos = env.reset()
            seen.extend(infos.values())
        actions = {agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.agents}
        *_, infos = env.step(actions)
        seen.extend(infos.values())
    env.close()
    return seen


def aec_infos(overrides: dict[str, Any], rng: np.random.Generator) -> list[dict[str, Any]]:
    env = sawyer_switch_v0.env(max_cycles=MAX_CYCLES, **overrides)
    env.reset(seed=0)
    seen = [env.infos[agent] for agent in env.agents]
    for _ in range(STEPS * len(env.possible_agents)):
        if not env.agents:
            env.reset()
        agent = env.agent_selection
        done = env.terminations[agent] or env.truncations[agent]
        env.step(None if done else int(rng.integers(int(env.action_space(agent).n))))
        seen.extend(env.infos[name] for name in env.agents)
    env.close()
    return seen


@pytest.mark.parametrize("face", ["parallel", "aec"])
@pytest.mark.parametrize("setup", sorted(SETUPS))
def test_every_info_has_the_structure_it_had_at_reset(setup, face):
    rng = np.random.default_rng(7)
    infos = (parallel_infos if face == "parallel" else aec_infos)(SETUPS[setup], rng)
    first = structure(infos[0])
    assert all(structure(info) == first for info in infos)
    cameras = {info["camera"] for info in infos}
    if setup.startswith("switch") and face == "parallel":  # the random switcher really switched
        assert len(cameras) == 2
    assert any(info["tracking_error"] >= 0 for info in infos)  # some episode ended
    if SETUPS[setup].get("info_format") != "numeric":
        per_camera = (first["cube_visible"], first["cube_rendered"], first["cube_pixels"], first["cube_centroid"])
        assert all(set(entry) == {"head", "hand"} for entry in per_camera)


def test_rich_infos_hold_no_nan():
    """Tianshou's collectors refuse NaN anywhere in the buffer, infos included."""
    for info in parallel_infos({"render_all_cameras": True}, np.random.default_rng(1)):
        for value in (info["tracking_error"], *info["cube_centroid"].values(), info["end_effector"]):
            assert np.isfinite(value).all()


def test_numeric_infos_hold_no_nan_and_say_not_yet_with_minus_one():
    """NaN != NaN: a NaN "not yet" value makes two runs of one seed look different (PettingZoo's seed test)."""
    infos = parallel_infos({"info_format": "numeric"}, np.random.default_rng(1))
    for info in infos:
        for value in info.values():
            assert np.isfinite(np.asarray(value, dtype=np.float64)).all()
    assert infos[0]["tracking_error"] == -1 and infos[0]["action"] == -1
    assert any(info["tracking_error"] >= 0 for info in infos)


def test_not_yet_values_at_reset_and_where_a_camera_is_not_rendered():
    env = sawyer_switch_v0.parallel_env(max_cycles=3)
    _, infos = env.reset(seed=0, options={"cube_position": (0.5, 0.0)})
    info = infos["joint_0"]
    assert info["action"] == -1 and info["tracking_error"] == -1
    assert info["camera"] == "head" and info["cube_rendered"] == {"head": True, "hand": False}
    assert info["cube_pixels"]["hand"] == -1 and (info["cube_centroid"]["hand"] == -1).all()
    assert info["cube_pixels"]["head"] > 0
    row, column = info["cube_centroid"]["head"]
    assert 0 < row < 80 and 0 < column < 80  # a pixel position inside the 80 x 80 image
    actions = {agent: 1 for agent in env.agents}
    *_, infos = env.step({**actions, SWITCHER: 2})  # to the hand camera
    assert infos["joint_0"]["cube_rendered"] == {"head": False, "hand": True}
    assert infos["joint_0"]["cube_pixels"]["head"] == -1 and infos["joint_0"]["action"] == 1
    env.close()
