"""A small CNN for the env's default Dict observation, shared by the library adapters.

Libraries' stock networks want one array (Tianshou's ``Net``) or build CNNs only for a
plain image Box (RLlib's catalog). This encoder reads the Dict as the env gives it: a
strided CNN on ``image`` (uint8 (H, W, C) scaled to [0, 1], or float), concatenated with
``joints``, the one-hot ``camera`` and ``agent_id`` where present, then one hidden layer.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

DEFAULT_CHANNELS = (16, 32, 32)
"""Output channels of the three 3 x 3 stride-2 conv layers (80 x 80 -> 10 x 10)."""
DEFAULT_HIDDEN = 256
"""Width of the layer after the concatenation."""


class DictObservationEncoder(nn.Module):
    """Dict observation (batched tensors or arrays) -> (batch, ``hidden``) features."""

    def __init__(
        self,
        space: gym.spaces.Dict,
        *,
        channels: Sequence[int] = DEFAULT_CHANNELS,
        hidden: int = DEFAULT_HIDDEN,
    ) -> None:
        super().__init__()
        if not isinstance(space, gym.spaces.Dict) or "image" not in space.spaces or "joints" not in space.spaces:
            raise ValueError(
                "DictObservationEncoder reads the env's obs_layout='dict' observation (image, joints, ...); "
                f"got {space}"
            )
        image = space.spaces["image"]
        assert isinstance(image, gym.spaces.Box) and image.shape is not None
        if len(image.shape) != 3 or image.shape[0] < image.shape[2]:
            raise ValueError(f"DictObservationEncoder expects a channels-last (H, W, C) image, got {image.shape}")
        height, width, in_channels = image.shape
        self._scale = 1.0 / 255.0 if image.dtype == np.uint8 else 1.0
        layers: list[nn.Module] = []
        for out_channels in channels:
            layers += [nn.Conv2d(in_channels, out_channels, 3, stride=2, padding=1), nn.ReLU()]
            in_channels = out_channels
        self.cnn = nn.Sequential(*layers, nn.Flatten())
        with torch.no_grad():
            image_features = self.cnn(torch.zeros(1, image.shape[2], height, width)).shape[1]
        joints = space.spaces["joints"]
        extra = int(np.prod(joints.shape or (1,)))
        camera = space.spaces.get("camera")
        self.camera_n = int(camera.n) if isinstance(camera, gym.spaces.Discrete) else 0
        agent_id = space.spaces.get("agent_id")
        self.has_agent_id = agent_id is not None
        extra += self.camera_n + (int(np.prod(agent_id.shape or (1,))) if agent_id is not None else 0)
        self.mlp = nn.Sequential(nn.Linear(image_features + extra, hidden), nn.ReLU())
        self.features = hidden

    def forward(self, obs: Mapping[str, Any]) -> torch.Tensor:
        device = next(self.parameters()).device
        pixels = _tensor(obs["image"], device).permute(0, 3, 1, 2).float() * self._scale
        parts = [self.cnn(pixels), _tensor(obs["joints"], device).float()]
        if self.camera_n:
            camera = _tensor(obs["camera"], device).long().view(-1)
            parts.append(nn.functional.one_hot(camera, self.camera_n).float())
        if self.has_agent_id:
            parts.append(_tensor(obs["agent_id"], device).float())
        features: torch.Tensor = self.mlp(torch.cat(parts, dim=1))
        return features


def _tensor(value: Any, device: torch.device) -> torch.Tensor:
    return (value if torch.is_tensor(value) else torch.as_tensor(np.asarray(value))).to(device)
