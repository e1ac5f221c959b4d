"""PettingZoo's own conformance tests over a table of configurations."""

from __future__ import annotations

import functools
import types
from pathlib import Path
from typing import ClassVar

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
)
from pettingzoo.test.save_obs_test import check_save_obs
from pettingzoo.test.state_test import state_test
from PIL import Image

import marl_switch
from marl_switch.envs import sawyer_switch as env_module
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.faults import CameraFaults, FaultConfig
from marl_switch.sim.cube_motion import CubeMotionConfig
from marl_switch.sim.world import SimConfig
from tests.envs.camera_sets import THREE_CAMERAS

CONFIGS = {
    "default": {},
    "binary": {"switcher_actions": "binary"},
    "head": {"cameras": "head"},
    "hand": {"cameras": "hand"},
    "both": {"cameras": "both"},
    "flat_binary": {"obs_layout": "flat", "switcher_actions": "binary"},
    "image_chw_float": {"obs_layout": "image", "channels_first": True, "float_images": True},
    "image_uint8_small": {"obs_layout": "image", "image_size": (48, 64)},
    "both_stack3_noid": {"cameras": "both", "frame_stack": 3, "agent_id": False},
    "kinematic_bounce_allcams": {
        "sim": SimConfig(control="kinematic"),
        "cube": CubeMotionConfig(model="bounce"),
        "render_all_cameras": True,
    },
    "faults_every_kind": {
        "faults": FaultConfig(
            head=CameraFaults(kind="freeze", mean_steps_between=4, mean_outage=3),
            hand=CameraFaults(kind="noise", mean_steps_between=3, mean_outage=2, noise_level=60),
        ),
    },
    # the numeric infos (TorchRL, BenchMARL): the seed test compares infos value by value, so a
    # NaN "not yet" value (NaN != NaN) would fail it
    "numeric_infos": {"info_format": "numeric"},
    "both_numeric_infos": {"cameras": "both", "info_format": "numeric"},
    "both_faults_blackout": {
        "cameras": "both",
        "faults": FaultConfig(hand=CameraFaults(kind="blackout", mean_steps_between=2, mean_outage=2)),
    },
    # three cameras (head, hand, a fixed front camera): both K-camera switcher action sets, all
    # three at once, the fixed camera alone, and the numeric infos with faults on the two others
    "three_cycle": {"sim": THREE_CAMERAS, "switcher_actions": "cycle"},
    "three_direct_flat": {"sim": THREE_CAMERAS, "switcher_actions": "direct", "obs_layout": "flat"},
    "three_both": {"sim": THREE_CAMERAS, "cameras": "both"},
    "three_front_only": {"sim": THREE_CAMERAS, "cameras": "front"},
    "three_numeric_faults": {
        "sim": THREE_CAMERAS,
        "switcher_actions": "cycle",
        "info_format": "numeric",
        "faults": FaultConfig(
            head=CameraFaults(kind="blackout", mean_steps_between=3, mean_outage=2),
            hand=CameraFaults(kind="freeze", mean_steps_between=3, mean_outage=2),
        ),
    },
}


def module_for(overrides) -> types.SimpleNamespace:
    """A stand-in for a PettingZoo env module with these config overrides baked in."""
    return types.SimpleNamespace(
        parallel_env=functools.partial(sawyer_switch_v0.parallel_env, **overrides),
        env=functools.partial(sawyer_switch_v0.env, **overrides),
        raw_env=functools.partial(sawyer_switch_v0.raw_env, **overrides),
    )


@pytest.fixture(params=sorted(CONFIGS), ids=sorted(CONFIGS))
def module(request):
    return module_for(CONFIGS[request.param])


# PettingZoo's API tests reset with options={"options": 1} to check reset takes options.
IGNORE_PROBE_OPTION = pytest.mark.filterwarnings("ignore:.*ignoring unknown reset option")


@IGNORE_PROBE_OPTION
def test_parallel_api(module):
    env = module.parallel_env()
    parallel_api_test(env, num_cycles=30)
    env.close()


@IGNORE_PROBE_OPTION
def test_aec_api_checks_observations_lie_in_their_spaces(module):
    env = module.env()
    api_test(env, num_cycles=8)
    env.close()


def test_seeding(module):
    parallel_seed_test(module.parallel_env, num_cycles=8)
    seed_test(module.env, num_cycles=4)


def test_max_cycles(module):
    max_cycles_test(module)


def test_state(module):
    aec, parallel = module.env(), module.parallel_env()
    state_test(aec, parallel, num_cycles=5)
    aec.close()
    parallel.close()


class RecordingViewer:
    """Stands in for the matplotlib window so ``human`` mode runs headless."""

    frames: ClassVar[list[np.ndarray]] = []

    def __init__(self, title: str, fps: float) -> None:
        self.fps = fps

    def show(self, frame: np.ndarray) -> None:
        RecordingViewer.frames.append(frame)

    def close(self) -> None:
        pass


@pytest.mark.parametrize("name", ["default", "both", "three_cycle"])
def test_render_headless(name, monkeypatch):
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(env_module, "HumanViewer", RecordingViewer)
    RecordingViewer.frames = []

    def three_channel_frame(frame) -> bool:
        return bool(frame.ndim == 3 and frame.shape[2] == 3 and frame.shape[0] == env_module.RENDER_HEIGHT)

    render_test(module_for(CONFIGS[name]).env, custom_tests={"rgb_array": three_channel_frame})
    assert RecordingViewer.frames, "human mode showed no frame"
    assert all(three_channel_frame(frame) for frame in RecordingViewer.frames)


def test_render_test_passes_headless(monkeypatch):
    """PettingZoo's render_test builds every listed mode, ``human`` included, on a machine with no display."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    monkeypatch.setattr(env_module, "HumanViewer", RecordingViewer)
    RecordingViewer.frames = []
    with pytest.warns(UserWarning, match="no display was found"):
        render_test(module_for(CONFIGS["default"]).env)
    assert RecordingViewer.frames == []  # nothing was drawn


def test_save_obs_equivalent_on_the_image(tmp_path: Path):
    """PettingZoo's test_save_obs, checked for real: the saved PNG reads back as the observation."""
    env = sawyer_switch_v0.env(obs_layout="image")
    env.reset(seed=0)
    check_save_obs(env)
    for agent in env.agents:
        observation = env.observe(agent)
        path = tmp_path / f"{agent}.png"
        Image.fromarray(observation[:, :, 0]).save(path)
        assert np.array_equal(np.asarray(Image.open(path))[:, :, None], observation)
    env.close()


def test_registered_with_pettingzoo():
    parallel = pettingzoo.make("parallel", marl_switch.ENV_ID, max_cycles=3)
    aec = pettingzoo.make("aec", marl_switch.ENV_ID, cameras="head")
    assert isinstance(parallel, env_module.SawyerSwitchEnv)
    assert parallel.config.max_cycles == 3
    assert aec.unwrapped.config.cameras == "head"
    parallel.close()
    aec.close()


def test_make_builds_either_api_without_pettingzoos_registry(monkeypatch):
    monkeypatch.delattr(pettingzoo, "make", raising=False)  # as in PettingZoo 1.26 (AgileRL's pin)
    parallel = marl_switch.make("parallel", max_cycles=3)
    aec = marl_switch.make("aec", cameras="head")
    assert isinstance(parallel, env_module.SawyerSwitchEnv) and parallel.config.max_cycles == 3
    assert aec.unwrapped.config.cameras == "head"
    assert isinstance(aec, pettingzoo.AECEnv)
    parallel.close()
    aec.close()
    with pytest.raises(ValueError, match=r"api must be one of \('parallel', 'aec'\), got 'gym'"):
        marl_switch.make("gym")


def test_metadata_follows_pettingzoo_conventions():
    env = sawyer_switch_v0.parallel_env()
    assert env.metadata["name"] == "sawyer_switch_v0"
    assert env.metadata["is_parallelizable"] is True
    assert set(env.metadata["render_modes"]) == {"human", "rgb_array"}
    assert env.metadata["render_fps"] == pytest.approx(10.0)
    assert env_module.SawyerSwitchEnv.metadata["render_fps"] == 10  # the class attribute is never written
    fast = sawyer_switch_v0.parallel_env(sim=SimConfig(substeps=12))
    assert fast.metadata["render_fps"] == pytest.approx(20.0)
    env.close()
    fast.close()
