"""One mode's Q-network: a CNN trunk shared by all agents, then one head per agent.

The paper's Fig. 3: convolution and max-pooling blocks (three pooling layers) read the
80 x 80 single-channel image; the flattened features are merged with the joint angles
and fed to one sub-network per agent (dense 512 and 100 units, ReLU), with 3 linear
outputs for each joint head and 2 sigmoid outputs for the switcher head.

All heads run as one batched matrix product per layer (``HeadStack``), so a forward
pass costs the same few kernel launches for eight heads as for one, with no Python loop
over agents. Images arrive as uint8 (B, H, W, C) and are viewed, not copied, as
channels-last NCHW tensors, the layout oneDNN convolutions are fastest with on CPU. The trunk
can run in bfloat16 under autocast (``LearnerConfig.precision``); the heads always run in float32.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn

from marl_switch.agents.config import NetworkConfig


@dataclass(frozen=True, kw_only=True)
class HeadLayout:
    """What the network must output, derived from the env's spaces."""

    image_shape: tuple[int, int, int]
    """(H, W, C) of the image observation."""
    joint_low: tuple[float, ...]
    joint_high: tuple[float, ...]
    head_actions: tuple[int, ...]
    """Number of actions of each head, in agent order (joints, then the switcher)."""
    sigmoid_heads: tuple[bool, ...]
    """Which heads squash their outputs with a (scaled) sigmoid."""
    sigmoid_scale: float = 1.0
    sigmoid_offset: float = 0.0
    """A sigmoid head outputs ``sigmoid_offset + sigmoid_scale * sigmoid(z)``."""
    image_input: bool = True
    """False: the network reads the joint angles only (no CNN trunk): the blind baseline."""
    privileged_size: int = 0
    """Outputs of the privileged-training auxiliary head (``LearnerConfig.privileged_auxiliary_weight``:
    the cube's scaled x, y), 0 for none. It needs the trunk (``image_input``)."""

    def __post_init__(self) -> None:
        if self.privileged_size and not self.image_input:
            raise ValueError(
                "HeadLayout.privileged_size > 0 needs image_input: the auxiliary head trains the image trunk, "
                "and a network without one has nothing for it to train"
            )

    @property
    def n_heads(self) -> int:
        return len(self.head_actions)

    @property
    def max_actions(self) -> int:
        return max(self.head_actions)

    @property
    def valid_actions(self) -> NDArray[np.bool_]:
        """(n_heads, max_actions): True where a head has that action (rows are padded to the widest)."""
        return np.arange(self.max_actions)[None, :] < np.asarray(self.head_actions)[:, None]


def trunk_output_shape(layout: HeadLayout, config: NetworkConfig) -> tuple[int, int, int]:
    """(C, H, W) of the trunk's last feature map: each block keeps the size ('same' conv), then
    pools, except the last block before a spatial softmax, which reads its map unpooled."""
    height, width, _ = layout.image_shape
    poolings = len(config.conv_channels) - (1 if config.spatial_softmax else 0)
    for _ in range(poolings):
        height, width = height // config.pool, width // config.pool
    if height < 1 or width < 1:
        raise ValueError(f"image {layout.image_shape[:2]} is too small for {poolings} poolings of {config.pool}")
    return config.conv_channels[-1], height, width


def flattened_size(layout: HeadLayout, config: NetworkConfig) -> int:
    """Features out of the trunk: the last map flattened, or each channel's keypoint (x, y)."""
    channels, height, width = trunk_output_shape(layout, config)
    return SpatialSoftmax.FEATURES_PER_CHANNEL * channels if config.spatial_softmax else channels * height * width


def as_pixels(images: Tensor) -> Tensor:
    """uint8 images (B, H, W, C) as float (B, C, H, W) in [0, 1]: a channels-last view, then one copy."""
    return images.permute(0, 3, 1, 2).float().mul_(1.0 / 255.0)


class HeadStack(nn.Module):
    """``n`` independent linear layers applied as one batched matmul: (n, B, in) -> (n, B, out)."""

    def __init__(self, n: int, in_features: int, out_features: int) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(in_features)  # nn.Linear's default initialisation, per head
        self.weight = nn.Parameter(torch.empty(n, in_features, out_features).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(n, 1, out_features).uniform_(-bound, bound))

    def forward(self, x: Tensor) -> Tensor:
        return torch.baddbmm(self.bias, x, self.weight)


class CoordinateChannels(nn.Module):
    """Appends each pixel's row and column, scaled to [-1, 1], as two channels (CoordConv)."""

    CHANNELS = 2
    grid: Tensor

    def __init__(self, height: int, width: int) -> None:
        super().__init__()
        rows = torch.linspace(-1.0, 1.0, height).view(1, 1, height, 1).expand(1, 1, height, width)
        columns = torch.linspace(-1.0, 1.0, width).view(1, 1, 1, width).expand(1, 1, height, width)
        self.register_buffer("grid", torch.cat([rows, columns], dim=1), persistent=False)

    def forward(self, pixels: Tensor) -> Tensor:
        grid = self.grid.to(pixels.dtype).expand(pixels.shape[0], -1, -1, -1)
        return torch.cat([pixels, grid], dim=1).contiguous(memory_format=torch.channels_last)


class SpatialSoftmax(nn.Module):
    """Each channel's map (B, C, H, W) as a distribution over its pixels, softmax(map / T) with
    one learned temperature T (initially 1), read as the expected column and row in [-1, 1]:
    (B, 2C) features, all the channels' columns, then their rows (``NetworkConfig.spatial_softmax``)."""

    FEATURES_PER_CHANNEL = 2
    columns: Tensor
    rows: Tensor

    def __init__(self, height: int, width: int) -> None:
        super().__init__()
        self.log_temperature = nn.Parameter(torch.zeros(()))
        self.register_buffer("columns", torch.linspace(-1.0, 1.0, width), persistent=False)
        self.register_buffer("rows", torch.linspace(-1.0, 1.0, height), persistent=False)

    def forward(self, maps: Tensor) -> Tensor:
        batch, channels, height, width = maps.shape
        logits = maps.float().reshape(batch, channels, height * width) / self.log_temperature.exp()
        weights = torch.softmax(logits, dim=-1).view(batch, channels, height, width)
        columns = (weights.sum(dim=2) * self.columns).sum(dim=-1)
        rows = (weights.sum(dim=3) * self.rows).sum(dim=-1)
        return torch.cat([columns, rows], dim=1)


class TrainingOutputs(NamedTuple):
    """What one trunk pass gives an update (``QNetwork.forward_for_training``); None where the
    network has no such head."""

    q: Tensor
    """(B, n_heads, max_actions) Q-values."""
    position: Tensor | None
    """(B, privileged_size): the auxiliary head's cube position."""
    reconstruction: Tensor | None
    """(B, C, H, W): the decoder's image, in [0, 1] units."""
    reward: Tensor | None
    """(B,): the reward head's prediction for the actions taken."""
    to_go: Tensor | None
    """(B,): the distance-to-go head's prediction."""


class QNetwork(nn.Module):
    """Q-values of every agent's actions: (B, n_heads, max_actions), -inf where a head has fewer."""

    joint_mid: Tensor
    joint_half: Tensor
    valid_actions: Tensor
    sigmoid_rows: Tensor
    trunk: nn.Sequential | None

    def __init__(
        self,
        layout: HeadLayout,
        config: NetworkConfig,
        *,
        trunk_autocast: torch.dtype | None = None,
        decoder: bool = False,
        reward_head: bool = False,
        to_go_head: bool = False,
    ) -> None:
        """``trunk_autocast``: run the trunk under ``torch.autocast`` in this dtype (its features
        return as float32 to the heads, whose weights and outputs stay float32); None: float32.
        ``decoder``: add ``ImageDecoder``, which reconstructs the image from the trunk's features
        (``LearnerConfig.reconstruction_weight``); it needs the trunk (``layout.image_input``).
        ``reward_head``: add a head that predicts the reward from the features, the joint angles and
        the one-hot actions taken (``LearnerConfig.reward_prediction_weight``); ``to_go_head``: one
        that predicts the distance to go from the features and joint angles
        (``LearnerConfig.distance_to_go_weight``). Both need the trunk."""
        super().__init__()
        if (reward_head or to_go_head) and not layout.image_input:
            raise ValueError(
                "QNetwork(reward_head=True or to_go_head=True) needs layout.image_input: the heads train the image "
                "trunk, and a network without one has nothing for them to train"
            )
        if decoder and not layout.image_input:
            raise ValueError(
                "QNetwork(decoder=True) needs layout.image_input: the decoder reconstructs the image from the trunk's "
                "features, and a network without a trunk has none"
            )
        if decoder and config.spatial_softmax:
            raise ValueError(
                "QNetwork(decoder=True) needs NetworkConfig.spatial_softmax false: the decoder mirrors the trunk's "
                "pooled feature maps, and a spatial softmax leaves only keypoint positions"
            )
        self.layout = layout
        self.trunk = self._trunk(layout, config) if layout.image_input else None
        self.trunk_autocast = trunk_autocast
        n_joints = len(layout.joint_low)
        image_features = flattened_size(layout, config) if layout.image_input else 0
        widths = (image_features + n_joints, *config.head_hidden)
        self.hidden = nn.ModuleList(HeadStack(layout.n_heads, a, b) for a, b in itertools.pairwise(widths))
        self.output = HeadStack(layout.n_heads, widths[-1], layout.max_actions)
        self.auxiliary = self._auxiliary(widths[0], config.auxiliary_hidden, layout.privileged_size)
        self.decoder = ImageDecoder(layout, config) if decoder else None
        """Built after the Q heads and the position head, so that a network without it draws the
        same initial weights."""
        action_inputs = sum(layout.head_actions)
        self.reward_head = self._auxiliary(widths[0] + action_inputs, config.auxiliary_hidden, 1 if reward_head else 0)
        self.to_go_head = self._auxiliary(widths[0], config.auxiliary_hidden, 1 if to_go_head else 0)
        """Built last, so that a network without them draws the same initial weights as before them."""
        self._action_offsets = [sum(layout.head_actions[:head]) for head in range(layout.n_heads)]
        low = torch.tensor(layout.joint_low, dtype=torch.float32)
        high = torch.tensor(layout.joint_high, dtype=torch.float32)
        self.register_buffer("joint_mid", (high + low) / 2)
        self.register_buffer("joint_half", (high - low) / 2)
        self.register_buffer("valid_actions", torch.from_numpy(layout.valid_actions))
        self.register_buffer("sigmoid_rows", torch.tensor(layout.sigmoid_heads).view(-1, 1))
        self.sigmoid_scale = layout.sigmoid_scale
        self.sigmoid_offset = layout.sigmoid_offset
        self.any_sigmoid = any(layout.sigmoid_heads)

    @staticmethod
    def _trunk(layout: HeadLayout, config: NetworkConfig) -> nn.Sequential:
        height, width, channels = layout.image_shape
        blocks: list[nn.Module] = []
        if config.coordinate_channels:
            blocks.append(CoordinateChannels(height, width))
            channels += CoordinateChannels.CHANNELS
        last = len(config.conv_channels) - 1
        for index, (out_channels, kernel) in enumerate(zip(config.conv_channels, config.kernel_sizes, strict=True)):
            blocks.append(nn.Conv2d(channels, out_channels, kernel, padding=kernel // 2))
            channels = out_channels
            if index == last and config.spatial_softmax:  # the last convolution's raw map feeds the keypoints
                _, map_height, map_width = trunk_output_shape(layout, config)
                blocks.append(SpatialSoftmax(map_height, map_width))
            else:  # max-pool then ReLU equals ReLU then max-pool (both monotone), on a quarter of the data
                blocks += [nn.MaxPool2d(config.pool), nn.ReLU(inplace=True)]
        if not config.spatial_softmax:
            blocks.append(nn.Flatten())
        trunk = nn.Sequential(*blocks)
        trunk.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
        return trunk

    @staticmethod
    def _auxiliary(inputs: int, hidden: tuple[int, ...], outputs: int) -> nn.Sequential | None:
        """The privileged-training head (dense ReLU layers, then linear), or None without one.
        Built after the Q heads, so that a network without it draws the same initial weights."""
        if outputs == 0:
            return None
        layers: list[nn.Module] = []
        for a, b in itertools.pairwise((inputs, *hidden)):
            layers += [nn.Linear(a, b), nn.ReLU()]
        return nn.Sequential(*layers, nn.Linear(hidden[-1], outputs))

    def value_copy(self) -> QNetwork:
        """A frozen copy of the layers that give Q-values (trunk and heads), for a target network.

        A target network only bootstraps Q-values, so it carries neither the auxiliary heads nor
        the image decoder: their weights would be copied, soft-updated and checkpointed for
        nothing. ``soft_update`` and checkpoints match parameters by name."""
        heads = (self.auxiliary, self.decoder, self.reward_head, self.to_go_head)
        left_out = {id(layer): None for layer in heads if layer is not None}
        clone: QNetwork = copy.deepcopy(self, memo=left_out)  # the memo copies those layers as None
        return clone.requires_grad_(False)

    def forward(self, images: Tensor, joints: Tensor) -> Tensor:
        """``images``: uint8 (B, H, W, C), not read without ``image_input``; ``joints``: (B, n_joints) in rad."""
        return self._heads(self._inputs(images, joints))

    def forward_for_training(self, images: Tensor, joints: Tensor, actions: Tensor | None = None) -> TrainingOutputs:
        """Q-values and every auxiliary output the network has, from one trunk pass. ``actions``
        (B, n_heads), the actions taken, are read by the reward head only (it needs them)."""
        x = self._inputs(images, joints)
        predicted = None if self.auxiliary is None else self.auxiliary(x)
        reconstructed = None
        if self.decoder is not None:
            features = x[:, : self.decoder.features]  # the trunk's, before the joint angles
            reconstructed = self.decoder(features)
        reward = None
        if self.reward_head is not None:
            if actions is None:
                raise ValueError("QNetwork.forward_for_training needs the actions taken: this network predicts rewards")
            reward = self.reward_head(torch.cat([x, self.one_hot(actions)], dim=1)).squeeze(1)
        to_go = None if self.to_go_head is None else self.to_go_head(x).squeeze(1)
        return TrainingOutputs(self._heads(x), predicted, reconstructed, reward, to_go)

    def one_hot(self, actions: Tensor) -> Tensor:
        """(B, n_heads) actions as (B, sum(head_actions)): each head's one-hot, side by side."""
        codes = torch.zeros((actions.shape[0], sum(self.layout.head_actions)), device=actions.device)
        offsets = torch.tensor(self._action_offsets, device=actions.device)
        return codes.scatter_(1, actions + offsets, 1.0)

    def head_inputs(self, images: Tensor, joints: Tensor) -> Tensor:
        """What every head reads: the trunk's features beside the scaled joint angles (B, features);
        a probe of what the trunk has learned reads them too (``benchmarks/reward_targets.py``)."""
        return self._inputs(images, joints)

    def _inputs(self, images: Tensor, joints: Tensor) -> Tensor:
        """What every head reads: the trunk's features beside the scaled joint angles (B, features)."""
        scaled_joints = (joints - self.joint_mid) / self.joint_half
        if self.trunk is None:
            return scaled_joints
        return torch.cat([self._features(self.trunk, as_pixels(images)), scaled_joints], dim=1)

    def _heads(self, inputs: Tensor) -> Tensor:
        x = inputs.unsqueeze(0).expand(self.layout.n_heads, -1, -1)
        for layer in self.hidden:
            x = torch.relu(layer(x))
        q = self.output(x).transpose(0, 1)  # (B, n_heads, max_actions)
        if self.any_sigmoid:
            q = torch.where(self.sigmoid_rows, self.sigmoid_offset + self.sigmoid_scale * torch.sigmoid(q), q)
        masked: Tensor = q.masked_fill(~self.valid_actions, float("-inf"))
        return masked

    def _features(self, trunk: nn.Sequential, pixels: Tensor) -> Tensor:
        """The trunk's features, as float32 (computed under autocast when ``trunk_autocast`` is set)."""
        autocast = self.trunk_autocast
        with torch.autocast(pixels.device.type, dtype=autocast or torch.bfloat16, enabled=autocast is not None):
            features: Tensor = trunk(pixels)
        return features.float()  # float32 already: the same tensor, no copy


class ImageDecoder(nn.Module):
    """Reconstructs the trunk's input image from its flattened features: the trunk's blocks in
    reverse, each nearest-neighbour upsampling by ``pool`` then a 'same' convolution, back to the
    image's channels (linear output, in the [0, 1] units of the trunk's input). The auxiliary
    decoder of SAC-AE (Yarats et al., 2021), which trains a convolutional encoder for RL from
    pixels with a reconstruction loss beside the TD loss; here the decoder mirrors the paper's
    trunk instead of SAC-AE's, and without its small L2 penalties on the latent and the decoder."""

    def __init__(self, layout: HeadLayout, config: NetworkConfig) -> None:
        super().__init__()
        channels = layout.image_shape[2]
        self.shape = trunk_output_shape(layout, config)
        self.features = math.prod(self.shape)
        outputs = (channels, *config.conv_channels[:-1])  # block i reconstructs block i's input
        blocks: list[nn.Module] = []
        for index in reversed(range(len(config.conv_channels))):
            kernel = config.kernel_sizes[index]
            blocks += [
                nn.Upsample(scale_factor=config.pool, mode="nearest"),
                nn.Conv2d(config.conv_channels[index], outputs[index], kernel, padding=kernel // 2),
            ]
            if index:
                blocks.append(nn.ReLU(inplace=True))
        self.blocks = nn.Sequential(*blocks)
        scale = config.pool ** len(config.conv_channels)
        self.output_shape = (channels, self.shape[1] * scale, self.shape[2] * scale)
        """(C, H, W) of the reconstruction: the image's, less the rows and columns the poolings' floors dropped."""

    def forward(self, features: Tensor) -> Tensor:
        reconstructed: Tensor = self.blocks(features.reshape(-1, *self.shape))
        return reconstructed

    def target(self, images: Tensor) -> Tensor:
        """What the reconstruction is compared with: uint8 images (B, H, W, C) as (B, C, H', W')
        floats in [0, 1], cropped to ``output_shape``."""
        _, height, width = self.output_shape
        return as_pixels(images[:, :height, :width])
