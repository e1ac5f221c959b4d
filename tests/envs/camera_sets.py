"""A three-camera world for the tests: the head and wrist cameras and a fixed camera facing the
robot from the far side of the table (as robosuite's ``frontview``)."""

from __future__ import annotations

from marl_switch.sim.camera_set import FixedCamera, HeadCamera, WristCamera
from marl_switch.sim.world import SimConfig

FRONT = FixedCamera(
    name="front", eye=(1.65, 0.0, 0.35), target=(0.7, 0.0, -0.15), vertical_fov_deg=50.0, horizontal_fov_deg=65.0
)
THREE_CAMERAS = SimConfig(cameras=(HeadCamera(), WristCamera(), FRONT))
"""Cameras 0 head, 1 hand, 2 front."""
