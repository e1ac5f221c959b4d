"""Observation spaces and observations, derived from the config alone.

All agents see the same image, joint angles and camera index; only the optional one-hot
agent id differs. The image (and the joint vector) is one read-only array shared by
every agent's observation rather than eight copies: copy it before writing into it.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.sim.types import FloatArray

Observation = Any
"""A dict of arrays (``dict`` layout) or one array (``flat`` / ``image`` layouts)."""


def frame_channels(config: SawyerSwitchConfig) -> int:
    """Channels of one frame: one per camera in ``both`` mode (head, hand by default), else one."""
    return len(config.camera_names) if config.cameras == "both" else 1


def image_shape(config: SawyerSwitchConfig) -> tuple[int, int, int]:
    height, width = config.image_size
    channels = frame_channels(config) * config.frame_stack
    return (channels, height, width) if config.channels_first else (height, width, channels)


def image_space(config: SawyerSwitchConfig) -> spaces.Box:
    if config.float_images:
        return spaces.Box(0.0, 1.0, image_shape(config), np.float32)
    return spaces.Box(0, 255, image_shape(config), np.uint8)


def has_camera_field(config: SawyerSwitchConfig) -> bool:
    """``both`` mode has no single active camera, so no ``camera`` entry."""
    return config.cameras != "both"


def _read_only(array: NDArray[Any]) -> NDArray[Any]:
    array.flags.writeable = False
    return array


class FrameStack:
    """The last ``depth`` frames, oldest first, stacked along the channel axis."""

    def __init__(self, depth: int) -> None:
        self._frames: deque[NDArray[np.uint8]] = deque(maxlen=depth)
        self._depth = depth

    def reset(self, frame: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """Start over: the first frame fills every slot."""
        self._frames.clear()
        self._frames.extend([frame] * self._depth)
        return self.stacked()

    def push(self, frame: NDArray[np.uint8]) -> NDArray[np.uint8]:
        self._frames.append(frame)
        return self.stacked()

    def frames(self) -> tuple[NDArray[np.uint8], ...]:
        return tuple(self._frames)

    def restore(self, frames: tuple[NDArray[np.uint8], ...]) -> None:
        if frames and len(frames) != self._depth:
            raise ValueError(f"the frame stack holds {self._depth} frames (frame_stack), got {len(frames)}")
        self._frames.clear()
        self._frames.extend(frames)

    def stacked(self) -> NDArray[np.uint8]:
        if self._depth == 1:
            return self._frames[0]
        return np.concatenate(list(self._frames), axis=-1)


class ObservationBuilder:
    """Turns (frame (H, W, c), joint angles, camera index) into every agent's observation."""

    def __init__(
        self, config: SawyerSwitchConfig, agents: tuple[str, ...], joint_low: FloatArray, joint_high: FloatArray
    ):
        self._config = config
        self._agents = agents
        self._joint_low = joint_low.astype(np.float32)
        self._joint_high = joint_high.astype(np.float32)
        self._stack = FrameStack(config.frame_stack)
        self._ids = {
            agent: _read_only(np.eye(len(agents), dtype=np.float32)[index]) for index, agent in enumerate(agents)
        }
        self.spaces: dict[str, spaces.Space[Any]] = {agent: self._space(agent) for agent in agents}

    # -- spaces ----------------------------------------------------------------------------
    def _dict_entries(self) -> dict[str, spaces.Space[Any]]:
        entries: dict[str, spaces.Space[Any]] = {
            "image": image_space(self._config),
            "joints": spaces.Box(self._joint_low, self._joint_high, dtype=np.float32),
        }
        if has_camera_field(self._config):
            entries["camera"] = spaces.Discrete(len(self._config.camera_names))
        if self._config.agent_id:
            entries["agent_id"] = spaces.Box(0.0, 1.0, (len(self._agents),), np.float32)
        return entries

    def _space(self, agent: str) -> spaces.Space[Any]:
        layout = self._config.obs_layout
        if layout == "image":
            return image_space(self._config)
        entries = self._dict_entries()
        if layout == "dict":
            return spaces.Dict(entries)
        lows, highs = [], []
        for entry in entries.values():
            if isinstance(entry, spaces.Discrete):
                lows.append(np.zeros(1, np.float32))
                highs.append(np.full(1, int(entry.n) - 1, np.float32))
            else:
                assert isinstance(entry, spaces.Box)
                lows.append(entry.low.astype(np.float32).ravel())
                highs.append(entry.high.astype(np.float32).ravel())
        return spaces.Box(np.concatenate(lows), np.concatenate(highs), dtype=np.float32)

    # -- observations ------------------------------------------------------------------------
    def reset(self, frame: NDArray[np.uint8], joints: FloatArray, camera: int) -> dict[str, Observation]:
        return self._observe(self._stack.reset(frame), joints, camera)

    def step(self, frame: NDArray[np.uint8], joints: FloatArray, camera: int) -> dict[str, Observation]:
        return self._observe(self._stack.push(frame), joints, camera)

    def frames(self) -> tuple[NDArray[np.uint8], ...]:
        """The stacked frames, oldest first (empty before the first reset)."""
        return self._stack.frames()

    def restore_frames(self, frames: tuple[NDArray[np.uint8], ...]) -> None:
        self._stack.restore(frames)

    def _format_image(self, stacked: NDArray[np.uint8]) -> NDArray[Any]:
        image: NDArray[Any] = stacked
        if self._config.channels_first:
            image = np.ascontiguousarray(np.moveaxis(image, -1, 0))
        if self._config.float_images:
            image = image.astype(np.float32) * np.float32(1.0 / 255.0)
        return image

    def _observe(self, stacked: NDArray[np.uint8], joints: FloatArray, camera: int) -> dict[str, Observation]:
        config = self._config
        # Position control can overshoot a limit by a fraction of a mrad; the space is the limits.
        joint_obs = np.clip(joints.astype(np.float32), self._joint_low, self._joint_high)
        # Frames are fresh arrays from the renderer, so sharing them needs no copy.
        image = _read_only(self._format_image(stacked))
        if config.obs_layout == "image":
            return dict.fromkeys(self._agents, image)
        if config.obs_layout == "dict":
            common: dict[str, Any] = {"image": image}
            common["joints"] = _read_only(joint_obs)
            if has_camera_field(config):
                common["camera"] = np.int64(camera)
            if config.agent_id:
                return {agent: {**common, "agent_id": self._ids[agent]} for agent in self._agents}
            return {agent: dict(common) for agent in self._agents}
        parts = [image.ravel().astype(np.float32), joint_obs]
        if has_camera_field(config):
            parts.append(np.array([camera], np.float32))
        prefix = np.concatenate(parts)
        if not config.agent_id:
            shared = _read_only(prefix)
            return dict.fromkeys(self._agents, shared)
        rows = np.empty((len(self._agents), prefix.size + len(self._agents)), np.float32)
        rows[:, : prefix.size] = prefix
        rows[:, prefix.size :] = np.eye(len(self._agents), dtype=np.float32)
        _read_only(rows)
        return {agent: rows[index] for index, agent in enumerate(self._agents)}
