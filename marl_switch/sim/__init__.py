"""Simulation layer: the only part of marl-switch that touches PyBullet."""

from marl_switch.sim.camera_set import FixedCamera, HeadCamera, WristCamera
from marl_switch.sim.cameras import CAMERA_NAMES, CameraName, CameraSpec, HandCameraMount, camera_specs
from marl_switch.sim.cube_motion import CubeMotion, CubeMotionConfig, Workspace, sample_start
from marl_switch.sim.sawyer import ARM_JOINT_LIMITS, ARM_JOINTS, NAMED_POSES
from marl_switch.sim.scene import SceneColors
from marl_switch.sim.world import SawyerWorld, SimConfig

__all__ = [
    "ARM_JOINTS",
    "ARM_JOINT_LIMITS",
    "CAMERA_NAMES",
    "NAMED_POSES",
    "CameraName",
    "CameraSpec",
    "CubeMotion",
    "CubeMotionConfig",
    "FixedCamera",
    "HandCameraMount",
    "HeadCamera",
    "SawyerWorld",
    "SceneColors",
    "SimConfig",
    "Workspace",
    "WristCamera",
    "camera_specs",
    "sample_start",
]
