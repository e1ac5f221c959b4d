"""What the reference controllers compute with: a kinematic model of the arm, a greedy
reach towards a target, and a perfect detector's cube estimate from one camera.

The model is a second ``SawyerWorld`` in kinematic mode built from the env's own sim
config (same arm, gripper, end point, head pan and fields of view), so forward
kinematics and camera poses are exactly the env's, without physics. It is what a
calibrated robot knows about itself: where its end point and cameras are for given
joint angles.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.sim.cameras import CameraName, back_project, in_view
from marl_switch.sim.scene import CUBE_CENTER_Z
from marl_switch.sim.types import FloatArray
from marl_switch.sim.world import SawyerWorld


class ArmModel:
    """Forward kinematics of the env's arm: end point and camera poses for given joint angles."""

    def __init__(self, config: SawyerSwitchConfig) -> None:
        sim = dataclasses.replace(config.sim, control="kinematic", scene="open_table")
        self._world = SawyerWorld(sim)
        self.lower, self.upper = self._world.joint_lower, self._world.joint_upper
        self.height, self.width = config.image_size

    def end_point(self, joints: FloatArray) -> FloatArray:
        self._world.place_arm(joints)
        return self._world.end_effector_position()

    def estimate_cube(self, joints: FloatArray, camera: CameraName, pixel: tuple[float, float]) -> FloatArray | None:
        """The cube centre a perfect detector implies: the ray through the cube's pixel
        centroid, from the camera's pose at ``joints``, meeting the plane of cube centres."""
        self._world.place_arm(joints)
        pose = self._world.camera_pose(camera)
        aspect = self._world.projection_aspect(camera, height=self.height, width=self.width)
        return back_project(
            self._world.camera_spec(camera),
            pose,
            pixel,
            plane_z=CUBE_CENTER_Z,
            height=self.height,
            width=self.width,
            aspect=aspect,
        )

    def in_view(self, joints: FloatArray, camera: CameraName, point: FloatArray) -> bool:
        """Whether ``point`` lies in the camera's field of view at ``joints`` (occlusion aside)."""
        self._world.place_arm(joints)
        aspect = self._world.projection_aspect(camera, height=self.height, width=self.width)
        spec = self._world.camera_spec(camera)
        return bool(in_view(spec, self._world.camera_pose(camera), point[None, :], aspect)[0])

    def close(self) -> None:
        self._world.close()


class GreedyReacher:
    """Coordinate descent on joint increments towards a target point.

    Each step, for joint 0..6 in turn, it keeps the increment (-step, 0, +step) whose
    predicted end point is closest to the target, given the joints already chosen.
    """

    def __init__(self, model: ArmModel, joint_step: float) -> None:
        self._model = model
        self._step = joint_step

    def deltas(self, joints: FloatArray, target: FloatArray) -> FloatArray:
        lower, upper = self._model.lower, self._model.upper
        plan = np.asarray(joints, dtype=np.float64).copy()
        for joint in range(plan.size):
            best_delta, best_distance = 0.0, np.inf
            for delta in (-self._step, 0.0, self._step):
                trial = plan.copy()
                trial[joint] = np.clip(trial[joint] + delta, lower[joint], upper[joint])
                gap = float(np.linalg.norm(self._model.end_point(trial) - target))
                if gap < best_distance:
                    best_delta, best_distance = delta, gap
            plan[joint] = np.clip(plan[joint] + best_delta, lower[joint], upper[joint])
        return np.asarray(plan - joints)
