"""The one simulator wrapper: the only module in marl-switch that imports pybullet.

Everything above this layer speaks numpy and body names, never pybullet ids or flags,
so the env can be read without knowing PyBullet and another backend is one class away
(the shape of panda-gym's ``PyBullet`` class). Each ``BulletSim`` owns its own physics
client in ``DIRECT`` mode (headless), so several instances live side by side in one
process, and rendering uses the CPU TinyRenderer, which needs no display or GPU.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet
from numpy.typing import NDArray
from pybullet_utils.bullet_client import BulletClient

from marl_switch.sim import render_watch
from marl_switch.sim.types import FloatArray, Light


@contextlib.contextmanager
def _quiet_native_stdout() -> Iterator[None]:
    """Hide what PyBullet's C code prints to fd 1 when a client connects ("argv[0]=")."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real file descriptor (notebooks)
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            try:
                yield
            finally:
                os.dup2(saved, fd)
    finally:
        os.close(saved)


@dataclass(frozen=True, kw_only=True)
class JointInfo:
    """Limits of one revolute joint, as the loaded URDF declares them."""

    name: str
    index: int
    lower: float
    upper: float
    max_force: float
    max_velocity: float


class BulletSim:
    """A headless PyBullet world addressed by body name.

    Args:
        timestep: physics step in seconds.
        gravity: gravitational acceleration along -z in m/s^2.
    """

    def __init__(self, *, timestep: float, gravity: float = 9.81) -> None:
        with _quiet_native_stdout():
            self._client: BulletClient | None = BulletClient(connection_mode=pybullet.DIRECT)
        self._client.setTimeStep(timestep)
        self._client.setGravity(0.0, 0.0, -gravity)
        self._bodies: dict[str, int] = {}
        self._links: dict[tuple[str, str], int] = {}

    # -- lifecycle -------------------------------------------------------------------
    @property
    def client(self) -> BulletClient:
        if self._client is None:
            raise RuntimeError("this simulation was closed; create a new one")
        return self._client

    @property
    def closed(self) -> bool:
        return self._client is None

    def close(self) -> None:
        """Disconnect the physics client. Safe to call more than once."""
        if self._client is not None:
            with contextlib.suppress(pybullet.error):  # already gone with its server
                self._client.disconnect()
            self._client = None

    def save_state(self) -> int:
        """Snapshot positions, velocities and contacts of the whole world in memory."""
        return int(self.client.saveState())

    def restore_state(self, state_id: int) -> None:
        self.client.restoreState(stateId=state_id)

    def snapshot(self) -> bytes:
        """The whole world (positions, velocities, contacts) as bytes that outlive this client.

        PyBullet's ``saveBullet`` file, read back: unlike ``save_state``'s in-memory id it
        pickles and restores into another client that holds the same bodies.
        """
        with tempfile.TemporaryDirectory(prefix="marl-switch-state-") as folder:
            path = Path(folder) / "world.bullet"
            self.client.saveBullet(str(path))
            return path.read_bytes()

    def restore_snapshot(self, snapshot: bytes) -> None:
        """Put back a world saved by ``snapshot`` (this client must hold the same bodies)."""
        with tempfile.TemporaryDirectory(prefix="marl-switch-state-") as folder:
            path = Path(folder) / "world.bullet"
            path.write_bytes(snapshot)
            self.client.restoreState(fileName=str(path))

    # -- bodies ----------------------------------------------------------------------
    def load_urdf(self, name: str, path: Path, *, fixed_base: bool) -> None:
        flags = pybullet.URDF_USE_INERTIA_FROM_FILE
        body = self.client.loadURDF(str(path), useFixedBase=fixed_base, flags=flags)
        self._bodies[name] = body
        for index in range(self.client.getNumJoints(body)):
            link_name = self.client.getJointInfo(body, index)[12].decode()
            self._links[(name, link_name)] = index

    def create_box(
        self,
        name: str,
        *,
        half_extents: tuple[float, float, float],
        position: tuple[float, float, float],
        rgba: tuple[float, float, float, float],
        collides: bool = True,
    ) -> None:
        """A static box (mass 0): tables, floors, and kinematically moved targets."""
        client = self.client
        visual = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half_extents, rgbaColor=rgba)
        collision = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half_extents) if collides else -1
        self._bodies[name] = client.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=collision,
            baseVisualShapeIndex=visual,
            basePosition=position,
        )

    def body_id(self, name: str) -> int:
        try:
            return self._bodies[name]
        except KeyError:
            raise KeyError(f"no body named {name!r}; bodies are {sorted(self._bodies)}") from None

    def link_index(self, body: str, link: str) -> int:
        try:
            return self._links[(body, link)]
        except KeyError:
            known = sorted(link_name for (b, link_name) in self._links if b == body)
            raise KeyError(f"body {body!r} has no link {link!r}; links are {known}") from None

    def disable_collisions(self, body_a: str, body_b: str) -> None:
        """Let two bodies pass through each other (all link pairs)."""
        a, b = self.body_id(body_a), self.body_id(body_b)
        links_a = [-1, *range(self.client.getNumJoints(a))]
        links_b = [-1, *range(self.client.getNumJoints(b))]
        for link_a in links_a:
            for link_b in links_b:
                self.client.setCollisionFilterPair(a, b, link_a, link_b, enableCollision=0)

    def set_base_position(self, body: str, position: FloatArray) -> None:
        self.client.resetBasePositionAndOrientation(self.body_id(body), position.tolist(), (0.0, 0.0, 0.0, 1.0))

    def base_position(self, body: str) -> FloatArray:
        position, _ = self.client.getBasePositionAndOrientation(self.body_id(body))
        return np.asarray(position, dtype=np.float64)

    # -- joints ----------------------------------------------------------------------
    def revolute_joints(self, body: str, names: tuple[str, ...]) -> tuple[JointInfo, ...]:
        """Joint limits read back from the loaded model, in the order of ``names``."""
        body_id = self.body_id(body)
        by_name = {}
        for index in range(self.client.getNumJoints(body_id)):
            info = self.client.getJointInfo(body_id, index)
            by_name[info[1].decode()] = JointInfo(
                name=info[1].decode(),
                index=index,
                lower=float(info[8]),
                upper=float(info[9]),
                max_force=float(info[10]),
                max_velocity=float(info[11]),
            )
        missing = [name for name in names if name not in by_name]
        if missing:
            raise KeyError(f"body {body!r} has no joints {missing}")
        return tuple(by_name[name] for name in names)

    def reset_joints(self, body: str, indices: list[int], angles: FloatArray) -> None:
        """Teleport joints to ``angles`` with zero velocity (no dynamics)."""
        body_id = self.body_id(body)
        for index, angle in zip(indices, angles.tolist(), strict=True):
            self.client.resetJointState(body_id, index, angle, 0.0)

    def joint_angles(self, body: str, indices: list[int]) -> FloatArray:
        states = self.client.getJointStates(self.body_id(body), indices)
        return np.fromiter((state[0] for state in states), dtype=np.float64, count=len(indices))

    def command_positions(
        self,
        body: str,
        indices: list[int],
        targets: FloatArray,
        *,
        max_forces: list[float],
        max_velocities: list[float],
        position_gain: float,
    ) -> None:
        """Position-control targets, honouring each joint's force and velocity limit."""
        body_id = self.body_id(body)
        control = self.client.setJointMotorControl2
        for index, target, force, velocity in zip(indices, targets.tolist(), max_forces, max_velocities, strict=True):
            control(
                body_id,
                index,
                pybullet.POSITION_CONTROL,
                targetPosition=target,
                force=force,
                maxVelocity=velocity,
                positionGain=position_gain,
            )

    def step(self, substeps: int) -> None:
        step = self.client.stepSimulation
        for _ in range(substeps):
            step()

    # -- frames, rendering, rays --------------------------------------------------------
    def link_frame(self, body: str, link: int) -> tuple[FloatArray, FloatArray]:
        """World position and 3x3 rotation (columns = link axes) of a link's URDF frame."""
        state = self.client.getLinkState(self.body_id(body), link, computeForwardKinematics=True)
        position = np.asarray(state[4], dtype=np.float64)
        rotation = np.asarray(self.client.getMatrixFromQuaternion(state[5]), dtype=np.float64).reshape(3, 3)
        return position, rotation

    def link_position(self, body: str, link: int) -> FloatArray:
        state = self.client.getLinkState(self.body_id(body), link, computeForwardKinematics=True)
        return np.asarray(state[4], dtype=np.float64)

    def render(
        self,
        *,
        eye: FloatArray,
        forward: FloatArray,
        up: FloatArray,
        vertical_fov_deg: float,
        near: float,
        far: float,
        width: int,
        height: int,
        light: Light,
        aspect: float | None = None,
        describe: Callable[[], str] | None = None,
    ) -> tuple[NDArray[np.uint8], NDArray[np.int32]]:
        """Render RGBA (H, W, 4) uint8 and the segmentation mask (H, W) of body ids.

        ``aspect`` is tan(horizontal fov / 2) / tan(vertical fov / 2); the default,
        width / height, gives square pixels. ``describe`` names what is rendered (camera and
        pose) for ``render_watch``, which a parent process reads if this render never returns.
        """
        client = self.client
        view = client.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), up.tolist())
        ratio = width / height if aspect is None else aspect
        projection = client.computeProjectionMatrixFOV(vertical_fov_deg, ratio, near, far)
        render_watch.begin(
            describe or (lambda: f"a {width} x {height} view from eye {eye.tolist()} along {forward.tolist()}")
        )
        try:
            _, _, rgba, _, segmentation = client.getCameraImage(
                width,
                height,
                view,
                projection,
                lightDirection=light.direction,
                lightColor=light.color,
                lightAmbientCoeff=light.ambient,
                lightDiffuseCoeff=light.diffuse,
                lightSpecularCoeff=light.specular,
                shadow=0,
                renderer=pybullet.ER_TINY_RENDERER,
            )
        finally:
            render_watch.end()
        image = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        mask = np.asarray(segmentation, dtype=np.int32).reshape(height, width)
        return image, mask

    def first_hits(self, starts: FloatArray, ends: FloatArray) -> NDArray[np.int64]:
        """For each ray (start -> end), the body id it hits first, or -1 for none."""
        results = self.client.rayTestBatch(starts.tolist(), ends.tolist())
        return np.fromiter((hit[0] for hit in results), dtype=np.int64, count=len(results))
