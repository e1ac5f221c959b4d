"""Q-network shapes for every config, per-agent heads, sigmoid switcher, channels-last input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from marl_switch.agents import NetworkConfig, QNetwork
from marl_switch.agents.networks import flattened_size
from tests.agents.helpers import layout


@pytest.mark.parametrize(
    ("image", "network", "switcher"),
    [
        ((80, 80, 1), NetworkConfig(), True),
        ((80, 80, 2), NetworkConfig(), False),  # both cameras
        ((64, 48, 3), NetworkConfig(conv_channels=(8, 8, 8), kernel_sizes=(3, 3, 3)), True),  # frame stack
        ((32, 32, 1), NetworkConfig(conv_channels=(4, 4), kernel_sizes=(5, 3), head_hidden=(32,)), True),
        ((81, 79, 1), NetworkConfig(pool=3), False),
        ((80, 80, 1), NetworkConfig(coordinate_channels=True), True),
        ((48, 64, 2), NetworkConfig(coordinate_channels=True, conv_channels=(4, 4), kernel_sizes=(3, 3)), False),
    ],
)
def test_output_shape_and_flattened_size_follow_the_config(image, network, switcher):
    spec = layout(image=image, switcher=switcher)
    net = QNetwork(spec, network)
    batch = 5
    q = net(torch.zeros((batch, *image), dtype=torch.uint8), torch.zeros(batch, 7))
    assert q.shape == (batch, spec.n_heads, 3)
    assert net.trunk is not None
    features = net.trunk(torch.zeros((1, image[2], image[0], image[1])))
    assert features.shape[1] == flattened_size(spec, network)
    first = net.hidden[0].weight
    assert first.shape == (spec.n_heads, flattened_size(spec, network) + 7, network.head_hidden[0])
    if switcher:
        assert torch.all(q[:, 7, 2] == float("-inf"))  # the switcher has 2 actions
        assert torch.all(torch.isfinite(q[:, :7]))


def test_default_network_matches_the_paper_heads():
    net = QNetwork(layout(image=(80, 80, 1)), NetworkConfig())
    assert [tuple(layer.weight.shape[1:]) for layer in net.hidden] == [(407, 512), (512, 100)]  # type: ignore[index]
    assert tuple(net.output.weight.shape) == (8, 100, 3)
    assert net.trunk is not None
    pools = [m for m in net.trunk if isinstance(m, torch.nn.MaxPool2d)]
    assert len(pools) == 3


def test_switcher_head_is_a_scaled_sigmoid_and_joint_heads_are_linear():
    spec = layout(scale=10.0)
    net = QNetwork(spec, NetworkConfig(conv_channels=(4, 4), kernel_sizes=(3, 3), head_hidden=(8,)))
    with torch.no_grad():
        net.output.bias.fill_(50.0)  # saturate every output
    q = net(torch.zeros((2, 16, 16, 1), dtype=torch.uint8), torch.zeros(2, 7))
    assert torch.allclose(q[:, 7, :2], torch.full((2, 2), 10.0))
    assert torch.all(q[:, :7] > 40.0)  # linear heads are not squashed


def test_heads_are_independent_sub_networks():
    net = QNetwork(layout(), NetworkConfig(conv_channels=(4, 4), kernel_sizes=(3, 3), head_hidden=(8, 4)))
    images = torch.randint(0, 256, (3, 16, 16, 1), dtype=torch.uint8)
    joints = torch.randn(3, 7)
    before = net(images, joints).detach()
    with torch.no_grad():
        net.hidden[0].weight[2] += 1.0  # type: ignore[index, operator]  # only head 2's first layer
    after = net(images, joints).detach()
    changed = (after != before).any(dim=2).any(dim=0)
    assert changed.tolist() == [False, False, True, False, False, False, False, False]


def test_numpy_images_are_viewed_channels_last_without_copy():
    frames = np.random.default_rng(0).integers(0, 256, (4, 16, 16, 1), dtype=np.uint8)
    tensor = torch.from_numpy(frames)
    nchw = tensor.permute(0, 3, 1, 2)
    assert nchw.is_contiguous(memory_format=torch.channels_last)
    assert nchw.data_ptr() == tensor.data_ptr()


def test_too_small_images_are_refused():
    with pytest.raises(ValueError, match="too small for 3 poolings of 2"):
        QNetwork(layout(image=(6, 6, 1)), NetworkConfig())


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"conv_channels": ()}, "conv_channels must be a non-empty tuple"),
        ({"kernel_sizes": (5, 3)}, "kernel_sizes must have 3 entries"),
        ({"kernel_sizes": (4, 3, 3)}, "must be odd"),
        ({"head_hidden": (512, 0)}, "head_hidden must be a non-empty tuple of positive integers"),
        ({"switcher_output": "softmax"}, "switcher_output must be one of"),
        ({"coordinate_channels": 1}, "coordinate_channels must be true or false"),
    ],
)
def test_bad_network_config_is_refused(fields, message):
    with pytest.raises(ValueError, match=message):
        NetworkConfig(**fields)


def test_a_blind_network_reads_the_joint_angles_only():
    """The blind baseline: no CNN trunk, heads fed the 7 scaled joint angles; images change nothing."""
    spec = dataclasses.replace(layout(image=(16, 16, 1), switcher=False), image_input=False)
    net = QNetwork(spec, NetworkConfig(head_hidden=(16, 8)))
    assert net.trunk is None and not any(isinstance(m, torch.nn.Conv2d) for m in net.modules())
    assert net.hidden[0].weight.shape == (7, 7, 16)
    joints = torch.rand(4, 7)
    dark = net(torch.zeros((4, 16, 16, 1), dtype=torch.uint8), joints)
    bright = net(torch.full((4, 16, 16, 1), 255, dtype=torch.uint8), joints)
    assert torch.equal(dark, bright)
    assert not torch.equal(dark, net(torch.zeros((4, 16, 16, 1), dtype=torch.uint8), torch.rand(4, 7)))


def test_coordinate_channels_add_each_pixels_row_and_column():
    """The first convolution reads C + 2 channels; the two added hold row and column in [-1, 1]
    (computed here from the pixel index), the image channels pass unchanged."""
    height, width = 6, 5
    net = QNetwork(
        layout(image=(height, width, 1)), NetworkConfig(coordinate_channels=True, conv_channels=(2,), kernel_sizes=(3,))
    )
    assert net.trunk is not None
    convs = [m for m in net.trunk if isinstance(m, torch.nn.Conv2d)]
    assert convs[0].in_channels == 3
    pixels = torch.rand(2, 1, height, width)
    out = net.trunk[0](pixels)
    assert out.shape == (2, 3, height, width)
    assert torch.equal(out[:, :1], pixels)
    for row in range(height):
        for column in range(width):
            assert out[1, 1, row, column].item() == pytest.approx(-1 + 2 * row / (height - 1))
            assert out[1, 2, row, column].item() == pytest.approx(-1 + 2 * column / (width - 1))
    assert not any("grid" in key for key in net.state_dict())  # derived, not saved: checkpoints are unchanged


def test_without_coordinate_channels_the_trunk_is_the_papers():
    plain = QNetwork(layout(image=(80, 80, 1)), NetworkConfig())
    assert plain.trunk is not None
    assert not any(type(m).__name__ == "CoordinateChannels" for m in plain.trunk)
    torch.manual_seed(0)
    a = QNetwork(layout(image=(80, 80, 1)), NetworkConfig())
    torch.manual_seed(0)
    b = QNetwork(layout(image=(80, 80, 1)), NetworkConfig(coordinate_channels=False))
    assert all(torch.equal(x, y) for x, y in zip(a.state_dict().values(), b.state_dict().values(), strict=True))
