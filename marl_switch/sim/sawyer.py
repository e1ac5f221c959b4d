"""The Sawyer arm: its seven controlled joints, named poses, forward kinematics.

Joint limits are read back from the URDF as loaded (``ARM_JOINT_LIMITS`` repeats them so
configs can be validated without starting a simulator; a test checks the two agree).
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from marl_switch.sim.types import FloatArray

if TYPE_CHECKING:  # the simulator is passed in; importing this module does not load pybullet
    from marl_switch.sim.bullet import BulletSim, JointInfo

N_ARM_JOINTS = 7
"""The arm's controlled joints (the env's joint agents and the joint vector's length)."""
ARM_JOINTS: tuple[str, ...] = tuple(f"right_j{i}" for i in range(N_ARM_JOINTS))
"""The seven controlled joints, base to wrist."""

ARM_JOINT_LIMITS: tuple[tuple[float, float], ...] = (
    (-3.0503, 3.0503),
    (-3.8095, 2.2736),
    (-3.0426, 3.0426),
    (-3.0439, 3.0439),
    (-2.9761, 2.9761),
    (-2.9761, 2.9761),
    (-4.7124, 4.7124),
)
"""(lower, upper) of right_j0..right_j6 in rad (sawyer_base.urdf.xacro)."""

ARM_VELOCITY_LIMITS: tuple[float, ...] = (1.74, 1.328, 1.957, 1.957, 3.485, 3.485, 4.545)
"""Velocity limits of right_j0..right_j6 in rad/s (sawyer_base.urdf.xacro)."""

MAX_FLANGE_DISTANCE = 1.4
"""An upper bound (m) on the distance from any arm joint axis to the flange.

The largest distance of ``right_hand`` from the base origin is 1.356 m (facts sheet
section 7), so no joint axis is further than this from the flange. Used to bound how
far one step of joint increments can move the end point.
"""

NAMED_POSES: dict[str, tuple[float, ...]] = {
    "zero": (0.0,) * N_ARM_JOINTS,
    "neutral": (0.0, -1.18, 0.0, 2.18, 0.0, 0.57, 3.3161),
    "shipping": (0.0, -1.57, 0.0, 2.79, 0.0, -2.79, 3.3161),
    # neutral with the wrist (right_j5) turned by -pi/2: the hand camera looks straight
    # down at the table from 0.47 m above its top and the flange points forward.
    "camera_down": (0.0, -1.18, 0.0, 2.18, 0.0, round(0.57 - math.pi / 2, 4), 3.3161),
}
"""Joint angles (rad) of the poses in Rethink's named_poses.yaml, plus marl-switch's start pose."""

EndEffector = Literal["gripper_tip", "flange"]
END_EFFECTOR_LINKS: dict[str, str] = {"gripper_tip": "right_gripper_tip", "flange": "right_hand"}
"""The URDF frame of each end point whose distance to the cube defines reward and success."""
GRIPPER_TIP_OFFSET = 0.13562
"""right_gripper_tip lies this far (m) along the flange's +z from right_hand (facts sheet 5)."""

HEAD_PAN_JOINT = "head_pan"
HEAD_PAN_LIMITS = (-5.0952, 0.9064)
"""(lower, upper) of head_pan in rad (sawyer_base.urdf.xacro)."""


def urdf_path() -> Path:
    """Path of the packaged Sawyer URDF (the bare arm, flange without a tool)."""
    return Path(str(resources.files("marl_switch.sim") / "assets" / "sawyer.urdf"))


def gripper_fragment_path() -> Path:
    """Path of the electric gripper's links and joints, to be appended to the arm."""
    return Path(str(resources.files("marl_switch.sim") / "assets" / "electric_gripper.urdf"))


def _body_of(urdf: str) -> str:
    """What lies between a URDF's <robot ...> and </robot> tags."""
    start = urdf.index(">", urdf.index("<robot")) + 1
    return urdf[start : urdf.rindex("</robot>")]


def robot_urdf(*, gripper: bool) -> Path:
    """The URDF to load: the bare arm, or the arm with the electric gripper on its flange.

    The composed file (as sawyer.urdf.xacro composes the arm and gripper xacros) is
    written once per content into the temp folder, atomically, and reused.
    """
    arm = urdf_path()
    if not gripper:
        return arm
    arm_text = arm.read_text()
    composed = arm_text[: arm_text.rindex("</robot>")] + _body_of(gripper_fragment_path().read_text()) + "</robot>\n"
    digest = hashlib.sha256(composed.encode()).hexdigest()[:16]
    target = Path(tempfile.gettempdir()) / f"marl_switch_sawyer_gripper_{digest}.urdf"
    if not target.exists():
        handle, temporary = tempfile.mkstemp(dir=target.parent, suffix=".urdf.tmp")
        with os.fdopen(handle, "w") as file:
            file.write(composed)
        os.replace(temporary, target)
    return target


class SawyerArm:
    """The arm inside a ``BulletSim``: joint commands in, angles and link frames out."""

    BODY = "sawyer"

    def __init__(
        self,
        sim: BulletSim,
        *,
        position_gain: float,
        head_pan: float,
        gripper: bool = False,
        end_effector: EndEffector = "flange",
    ) -> None:
        if end_effector == "gripper_tip" and not gripper:
            raise ValueError("end_effector='gripper_tip' needs the gripper (gripper=True)")
        self._sim = sim
        sim.load_urdf(self.BODY, robot_urdf(gripper=gripper), fixed_base=True)
        self.joints: tuple[JointInfo, ...] = sim.revolute_joints(self.BODY, ARM_JOINTS)
        (self._head,) = sim.revolute_joints(self.BODY, (HEAD_PAN_JOINT,))
        self._indices = [joint.index for joint in self.joints]
        self._forces = [joint.max_force for joint in self.joints]
        self._velocities = [joint.max_velocity for joint in self.joints]
        self._position_gain = position_gain
        self._head_pan = head_pan
        self.lower = np.array([joint.lower for joint in self.joints])
        self.upper = np.array([joint.upper for joint in self.joints])
        self._ee_link = sim.link_index(self.BODY, END_EFFECTOR_LINKS[end_effector])
        self._targets = np.zeros(len(self.joints))

    @property
    def targets(self) -> FloatArray:
        """The joint angles the controller is driving to (a copy)."""
        return self._targets.copy()

    def reset(self, angles: FloatArray) -> None:
        """Place the arm at ``angles`` at rest, and hold it there."""
        self._targets = np.clip(angles, self.lower, self.upper)
        self._sim.reset_joints(self.BODY, self._indices, self._targets)
        self._sim.reset_joints(self.BODY, [self._head.index], np.array([self._head_pan]))
        self._hold()

    def teleport(self, angles: FloatArray) -> None:
        """Set the joints to ``angles`` (clipped) without touching the controller targets."""
        self._sim.reset_joints(self.BODY, self._indices, np.clip(angles, self.lower, self.upper))

    def restore_targets(self, targets: FloatArray) -> None:
        """Drive to ``targets`` again, as after a saved state (motor targets are not in PyBullet's state)."""
        self._targets = np.clip(np.asarray(targets, dtype=np.float64), self.lower, self.upper)
        self._hold()

    def move_by(self, deltas: FloatArray, *, kinematic: bool) -> None:
        """Shift the joint targets by ``deltas`` (clipped at the limits).

        With ``kinematic`` the joints jump to the new targets at once; otherwise the
        position controller drives them there while the physics steps.
        """
        self._targets = np.clip(self._targets + deltas, self.lower, self.upper)
        if kinematic:
            self._sim.reset_joints(self.BODY, self._indices, self._targets)
        self._hold()

    def _hold(self) -> None:
        self._sim.command_positions(
            self.BODY,
            self._indices,
            self._targets,
            max_forces=self._forces,
            max_velocities=self._velocities,
            position_gain=self._position_gain,
        )
        self._sim.command_positions(
            self.BODY,
            [self._head.index],
            np.array([self._head_pan]),
            max_forces=[self._head.max_force],
            max_velocities=[self._head.max_velocity],
            position_gain=self._position_gain,
        )

    def angles(self) -> FloatArray:
        return self._sim.joint_angles(self.BODY, self._indices)

    def end_effector_position(self) -> FloatArray:
        """World position of the end point's frame (the gripper tip or the flange)."""
        return self._sim.link_position(self.BODY, self._ee_link)

    def link_frame(self, link: str) -> tuple[FloatArray, FloatArray]:
        return self._sim.link_frame(self.BODY, self._sim.link_index(self.BODY, link))
