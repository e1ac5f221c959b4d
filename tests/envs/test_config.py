"""Config validation: every bad value is refused with a message naming field and value."""

from __future__ import annotations

import pytest

from marl_switch.envs.config import SawyerSwitchConfig, make_config
from marl_switch.sim.cube_motion import CubeMotionConfig, Workspace
from marl_switch.sim.world import SimConfig


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"cameras": "depth"}, r"cameras must be one of .* got 'depth'"),
        ({"switcher_actions": "quaternary"}, r"switcher_actions must be one of"),
        ({"obs_layout": "tuple"}, r"obs_layout must be one of"),
        ({"initial_camera": "tail"}, r"initial_camera must be one of"),
        ({"missing_actions": "ignore"}, r"missing_actions must be one of"),
        ({"image_size": (80,)}, r"image_size must be \(height, width\)"),
        ({"image_size": 4}, r"image_size must be .* got \(4, 4\)"),
        ({"frame_stack": 0}, r"frame_stack must be an integer in \[1, 16\], got 0"),
        ({"max_cycles": 0}, r"max_cycles must be an integer >= 1, got 0"),
        ({"max_cycles": 2.5}, r"max_cycles must be an integer"),
        ({"success_radius": 0.0}, r"success_radius must be in \(0, 1\) m, got 0.0"),
        ({"joint_step": -0.1}, r"joint_step must be in \(0, 0.5\] rad, got -0.1"),
        ({"joint_step": float("nan")}, r"joint_step must be in"),
        ({"joint_step": 0.12}, r"allows \|r_ext\| up to 1.295 m per step, above the paper's 1.0 m"),
        ({"start_pose": (0.0,) * 6}, r"start_pose must have 7 angles, got 6"),
        ({"start_pose": (0.0, 3.0, 0, 0, 0, 0, 0)}, r"start_pose\[1\]=3.0 rad is outside right_j1's limits"),
        ({"start_joint_noise": 1.0}, r"start_joint_noise must be in \[0, 0.5\] rad"),
        ({"workspace": Workspace(center=(0.6, 0.0), half_extents=(0.5, 0.1))}, r"workspace spans x in"),
        ({"cube": "random"}, r"cube must be a CubeMotionConfig"),
    ],
)
def test_bad_values_are_refused_with_the_field_named(overrides, message):
    with pytest.raises((ValueError, TypeError), match=message):
        make_config(**overrides)


def test_joint_step_too_fast_for_the_velocity_limits_is_refused():
    slow_control = SimConfig(substeps=2)  # 2 / 240 s per step: 0.05 rad needs 6 rad/s
    with pytest.raises(ValueError, match=r"above the slowest joint's velocity limit 1.328 rad/s"):
        SawyerSwitchConfig(sim=slow_control)
    SawyerSwitchConfig(sim=SimConfig(substeps=2, control="kinematic"))  # kinematic mode has no such limit


def test_unknown_override_names_the_valid_fields():
    with pytest.raises(TypeError, match=r"unknown SawyerSwitchConfig field\(s\) \['max_steps'\]; valid fields are"):
        make_config(max_steps=10)


def test_sim_config_is_validated():
    with pytest.raises(ValueError, match=r"SimConfig.substeps must be an integer >= 1"):
        SimConfig(substeps=0)
    with pytest.raises(ValueError, match=r"SimConfig.control must be one of"):
        SimConfig(control="torque")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"head_pan must be within its limits"):
        SimConfig(head_pan=2.0)


def test_defaults_follow_the_paper_and_derive_the_reward_bound():
    config = SawyerSwitchConfig()
    assert config.max_cycles == 50
    assert config.image_size == (80, 80)
    assert config.has_switcher
    # 7 joints x (1.4 m + the gripper's 0.13562 m) x 0.05 rad + 0.05 m/s x 0.1 s
    assert config.extrinsic_reward_bound == pytest.approx(7 * (1.4 + 0.13562) * 0.05 + 0.005)
    flange = make_config(sim=SimConfig(gripper=False, end_effector="flange", hand_camera_mount="published"))
    assert flange.extrinsic_reward_bound == pytest.approx(7 * 1.4 * 0.05 + 0.005)
    assert make_config(image_size=64).image_size == (64, 64)
    assert make_config(config, cube=CubeMotionConfig(model="static")).cube.model == "static"
    assert config.replace(max_cycles=7).max_cycles == 7


def test_the_old_name_of_cameras_still_works_with_a_deprecation_warning():
    with pytest.warns(DeprecationWarning, match="'sensor_mode' is now called 'cameras'"):
        assert make_config(sensor_mode="hand") == SawyerSwitchConfig(cameras="hand")
    with pytest.raises(TypeError, match="'sensor_mode' is the old name of 'cameras'"):
        make_config(sensor_mode="hand", cameras="head")
