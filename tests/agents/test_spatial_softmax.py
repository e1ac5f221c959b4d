"""The spatial-softmax trunk (``NetworkConfig.spatial_softmax``): the last convolution's channels
become keypoints, each the expected column and row of its map's softmax.

Each test rejects a named wrong version: keypoints read from the wrong axis or scale, a readout
that pools or rectifies the map first, a temperature that is not learned, an option that changes
the paper's trunk when off, a trunk that cannot learn where a bright square is, a setting that
cannot work (a decoder on keypoints).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from marl_switch.agents import NetworkConfig, QNetwork
from marl_switch.agents.networks import SpatialSoftmax, flattened_size, trunk_output_shape
from marl_switch.train.config import TrainConfig
from tests.agents.helpers import layout
from tests.train.helpers import FAST, fast

KEYPOINTS = NetworkConfig(conv_channels=(4, 6), kernel_sizes=(3, 3), head_hidden=(16, 8), spatial_softmax=True)


def test_a_single_peak_is_read_as_its_column_and_row():
    """A map that is -inf but at one pixel puts all its weight there: the keypoint is that
    pixel's column and row, scaled to [-1, 1] (computed here from the index); a flat map's is the centre."""
    height, width = 5, 7
    readout = SpatialSoftmax(height, width)
    maps = torch.full((2, 3, height, width), -1e9)
    peaks = [(0, 0), (4, 6), (2, 3), (1, 5), (3, 1), (4, 0)]  # (row, column) of each map
    for index, (row, column) in enumerate(peaks):
        maps[index // 3, index % 3, row, column] = 0.0
    out = readout(maps)
    assert out.shape == (2, 2 * 3)
    for index, (row, column) in enumerate(peaks):
        batch, channel = divmod(index, 3)
        assert out[batch, channel].item() == pytest.approx(-1 + 2 * column / (width - 1), abs=1e-6)
        assert out[batch, 3 + channel].item() == pytest.approx(-1 + 2 * row / (height - 1), abs=1e-6)
    assert torch.allclose(readout(torch.zeros(1, 2, height, width)), torch.zeros(1, 4), atol=1e-6)


def test_the_temperature_is_learned_and_sharpens_the_keypoint():
    """Two equal peaks of different height: at temperature 1 the keypoint lies between them, nearer
    the higher; a lower temperature (log T = -3) moves it onto the higher; the temperature gets a gradient."""
    readout = SpatialSoftmax(1, 3)
    maps = torch.tensor([[[[1.0, -1e9, 0.0]]]])
    soft = readout(maps)[0, 0].item()
    assert soft == pytest.approx(-1 + 2 * 1 / (1 + np.e))  # weights e/(1+e) at column -1, 1/(1+e) at +1
    soft_tensor = readout(maps)[0, 0]
    soft_tensor.backward()
    assert readout.log_temperature.grad is not None and readout.log_temperature.grad.item() != 0
    with torch.no_grad():
        readout.log_temperature.fill_(-3.0)
    assert readout(maps)[0, 0].item() == pytest.approx(-1.0, abs=1e-6)
    assert "log_temperature" in dict(readout.named_parameters())
    assert "columns" not in readout.state_dict()  # derived, not saved


@pytest.mark.parametrize(
    ("image", "network", "shape"),
    [
        ((16, 16, 1), KEYPOINTS, (6, 8, 8)),  # one pooling before the last convolution
        ((80, 80, 1), NetworkConfig(conv_channels=(16, 32, 16), spatial_softmax=True), (16, 20, 20)),
        ((24, 20, 2), dataclasses.replace(KEYPOINTS, pool=1), (6, 24, 20)),  # full resolution
    ],
)
def test_the_keypoints_are_read_from_the_last_convolution_unpooled(image, network, shape):
    """The heads get 2 features per last-block channel, and the readout sees the last convolution's
    raw map (negative values included: no ReLU, no pooling in between)."""
    spec = layout(image=image)
    assert trunk_output_shape(spec, network) == shape
    assert flattened_size(spec, network) == 2 * shape[0]
    net = QNetwork(spec, network)
    assert net.trunk is not None
    assert isinstance(net.trunk[-1], SpatialSoftmax) and isinstance(net.trunk[-2], torch.nn.Conv2d)
    assert net.hidden[0].weight.shape == (spec.n_heads, 2 * shape[0] + 7, network.head_hidden[0])
    q = net(torch.randint(0, 256, (3, *image), dtype=torch.uint8), torch.zeros(3, 7))
    assert q.shape == (3, spec.n_heads, 3) and torch.isfinite(q[:, :7]).all()
    features = net.trunk(torch.rand(3, image[2], image[0], image[1]))
    assert features.shape == (3, 2 * shape[0]) and features.abs().max() <= 1.0


def test_without_the_option_the_trunk_and_its_initial_weights_are_the_papers():
    torch.manual_seed(0)
    paper = QNetwork(layout(image=(80, 80, 1)), NetworkConfig())
    torch.manual_seed(0)
    off = QNetwork(layout(image=(80, 80, 1)), NetworkConfig(spatial_softmax=False))
    assert not any(isinstance(m, SpatialSoftmax) for m in paper.modules())
    assert all(torch.equal(a, b) for a, b in zip(paper.state_dict().values(), off.state_dict().values(), strict=True))
    assert NetworkConfig.ADDED_FIELDS["spatial_softmax"] is False  # older config.json files load without it


def test_the_keypoint_trunk_learns_where_a_bright_square_is():
    """Supervised: the trunk and a linear readout regress a bright 3 x 3 square's centre (scaled to
    [-1, 1]) from a 16 x 16 dark image; after 400 Adam steps the held-out squared error is under a
    tenth of the mean prediction's."""
    rng = np.random.default_rng(0)

    def squares(n: int) -> tuple[torch.Tensor, torch.Tensor]:
        corners = rng.integers(0, 14, (n, 2))
        images = np.zeros((n, 1, 16, 16), np.float32)
        for index, (row, column) in enumerate(corners):
            images[index, 0, row : row + 3, column : column + 3] = 1.0
        centres = (corners + 1) / 15 * 2 - 1
        return torch.from_numpy(images), torch.from_numpy(centres[:, ::-1].copy()).float()  # (x, y)

    torch.manual_seed(0)
    trunk = QNetwork(layout(), KEYPOINTS).trunk
    assert trunk is not None
    readout = torch.nn.Linear(flattened_size(layout(), KEYPOINTS), 2)
    optimizer = torch.optim.Adam([*trunk.parameters(), *readout.parameters()], lr=1e-2)
    for _ in range(400):
        images, targets = squares(32)
        loss = torch.nn.functional.mse_loss(readout(trunk(images)), targets)
        optimizer.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        optimizer.step()
    images, targets = squares(256)
    with torch.no_grad():
        error = torch.nn.functional.mse_loss(readout(trunk(images)), targets).item()
    mean_error = float(((targets - targets.mean(dim=0)) ** 2).mean())
    assert error < 0.1 * mean_error


def test_keypoints_under_bfloat16_autocast_reach_the_heads_as_float32():
    net = QNetwork(layout(), KEYPOINTS, trunk_autocast=torch.bfloat16)
    images = torch.randint(0, 256, (4, 16, 16, 1), dtype=torch.uint8)
    q = net(images, torch.zeros(4, 7))
    assert q.dtype == torch.float32
    plain = QNetwork(layout(), KEYPOINTS)
    plain.load_state_dict(net.state_dict())
    assert torch.allclose(plain(images, torch.zeros(4, 7))[:, :7], q[:, :7], atol=0.05)


def test_a_decoder_on_keypoints_and_a_non_boolean_option_are_refused_by_name():
    with pytest.raises(ValueError, match="spatial_softmax must be true or false, got 1"):
        NetworkConfig(spatial_softmax=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"decoder=True\) needs NetworkConfig.spatial_softmax false"):
        QNetwork(layout(), KEYPOINTS, decoder=True)
    learner = dataclasses.replace(FAST.learner, reconstruction_weight=0.1)
    with pytest.raises(ValueError, match=r"reconstruction_weight=0\.1 needs network\.spatial_softmax false"):
        TrainConfig(variant="head", learner=learner, network=dataclasses.replace(FAST.network, spatial_softmax=True))
    with pytest.raises(ValueError, match=r"too small for 1 poolings of 2"):
        QNetwork(layout(image=(1, 1, 1)), KEYPOINTS)


def test_a_keypoint_run_trains_and_resumes_exactly(tmp_path):
    """End to end through the trainer (switching, both modes' networks): a run split by a
    checkpoint writes the same metrics as the whole run, so the temperature is saved and restored."""
    from marl_switch.train.trainer import train

    config = fast(
        variant="switching",
        episodes=4,
        checkpoint_every=2,
        network=dataclasses.replace(FAST.network, spatial_softmax=True),
    )
    train(config, tmp_path / "whole", progress=False)
    train(dataclasses.replace(config, episodes=2), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()
