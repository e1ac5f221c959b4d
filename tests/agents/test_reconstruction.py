"""Image reconstruction (``LearnerConfig.reconstruction_weight``, SAC-AE): a decoder rebuilds the
sampled image from the trunk's features, and its squared error is added to the TD loss.

Each test rejects a named wrong version: a decoder that changes a network without the option,
one that reads detached features or feeds the Q heads, one that never learns, a reconstruction of
the wrong shape, a setting that would silently do nothing.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig, NetworkConfig, SwitchingDQN
from marl_switch.agents.networks import QNetwork
from marl_switch.agents.replay import Transition
from marl_switch.train.config import TrainConfig
from tests.agents.helpers import TINY_NETWORK, assert_only_the_trunk_moves_differently, layout, transition
from tests.train.helpers import FAST, fast


def reconstructing_learner(weight: float = 0.1, *, seed: int = 0, **fields) -> SwitchingDQN:
    return SwitchingDQN(
        layout(),
        ("head", "hand"),
        switcher_head=7,
        network=TINY_NETWORK,
        learner=LearnerConfig(reconstruction_weight=weight, **fields),
        seed=seed,
    )


def with_square(rng: np.random.Generator) -> Transition:
    """A terminal transition whose image is dark but for one bright 4 x 4 square at a random place
    (terminal, so that the TD targets are the rewards: random next images would make them diverge)."""
    image = np.zeros((16, 16, 1), np.uint8)
    row, column = rng.integers(0, 13, 2)
    image[row : row + 4, column : column + 4] = 255
    base: Transition = transition(rng, terminated=True)
    return dataclasses.replace(base, image=image)


def test_without_the_option_the_network_and_its_initial_weights_are_the_papers():
    """Rejects a decoder built before the other layers (it would draw their initial weights)."""
    plain, reconstructing = reconstructing_learner(0.0), reconstructing_learner(0.1)
    assert plain.online["head"].decoder is None and reconstructing.online["head"].decoder is not None
    plain_weights = plain.online["head"].state_dict()
    extra = [name for name in reconstructing.online["head"].state_dict() if name not in plain_weights]
    assert extra and all(name.startswith("decoder.") for name in extra)
    for name, value in plain_weights.items():
        assert torch.equal(value, reconstructing.online["head"].state_dict()[name]), name


@pytest.mark.parametrize(("height", "width"), [(80, 80), (81, 78)])
def test_the_reconstruction_has_the_images_shape_less_what_the_poolings_drop(height, width):
    """The paper's trunk on 80 x 80 gives back 80 x 80; an image the poolings do not divide gives back
    the part they kept (80 // 8 * 8 = 80 rows of 81, 72 columns of 78)."""
    network = QNetwork(layout(image=(height, width, 1)), NetworkConfig(), decoder=True)
    images = torch.zeros((2, height, width, 1), dtype=torch.uint8)
    q, predicted, reconstructed, reward, to_go = network.forward_for_training(images, torch.zeros((2, 7)))
    assert predicted is None and reward is None and to_go is None and q.shape == (2, 8, 3)
    assert reconstructed is not None and reconstructed.shape == (2, 1, height // 8 * 8, width // 8 * 8)
    assert network.decoder is not None and network.decoder.output_shape == reconstructed.shape[1:]
    assert network.decoder.target(images).shape == reconstructed.shape


def test_the_reconstruction_loss_trains_the_trunk_and_leaves_the_q_heads_as_the_td_loss_moves_them():
    """Same seed, same minibatch: with the reconstruction loss the trunk moves differently, every Q
    head parameter moves exactly as without it (RMSprop is per parameter), and the returned loss is the
    TD loss alone. Rejects a decoder that reads detached features, and one that feeds the heads."""
    rng = np.random.default_rng(4)
    batch_source = reconstructing_learner(0.1, batch_size=8, buffer_capacity=16)
    for _ in range(8):
        batch_source.buffers["head"].add(with_square(rng))
    batch = batch_source.buffers["head"].sample(8)
    plain = reconstructing_learner(0.0, batch_size=8, buffer_capacity=16)
    reconstructing = reconstructing_learner(0.1, batch_size=8, buffer_capacity=16)
    assert_only_the_trunk_moves_differently(plain, reconstructing, batch)


def test_the_decoder_learns_where_a_bright_square_is():
    """Updates on images of one bright square at a random place bring the held-out reconstruction
    error well below that of the mean image (which knows the brightness but not the place): rejects a
    decoder that is never trained, or trained towards another image than x_k."""
    rng = np.random.default_rng(0)
    dqn = reconstructing_learner(1.0, batch_size=32, buffer_capacity=512, learning_rate=0.003)
    for _ in range(512):
        dqn.buffers["head"].add(with_square(rng))
    held_out = reconstructing_learner(1.0, batch_size=32, buffer_capacity=256, seed=1)
    for _ in range(256):
        held_out.buffers["head"].add(with_square(rng))
    test_batch = held_out.buffers["head"].sample(256)
    pixels = test_batch.image.astype(np.float64) / 255
    mean_image_error = float(np.mean((pixels - pixels.mean(axis=0)) ** 2))
    before = dqn.reconstruction_error("head", test_batch)
    for _ in range(300):
        dqn.update("head", dqn.buffers["head"].sample(32))
    after = dqn.reconstruction_error("head", test_batch)
    assert after < 0.5 * mean_image_error < before


def test_bad_or_useless_reconstruction_settings_are_refused_by_name():
    with pytest.raises(ValueError, match=r"reconstruction_weight must be in \[0, inf\), got -1.0"):
        LearnerConfig(reconstruction_weight=-1.0)
    weighted = dataclasses.replace(FAST.learner, reconstruction_weight=0.1)
    for variant in ("blind", "state"):
        with pytest.raises(
            ValueError, match=f"reconstruction_weight=0.1 trains an image trunk, and variant '{variant}'"
        ):
            TrainConfig(variant=variant, learner=weighted)
    with pytest.raises(ValueError, match=r"decoder=True\) needs layout.image_input"):
        QNetwork(dataclasses.replace(layout(), image_input=False), TINY_NETWORK, decoder=True)
    with pytest.raises(ValueError, match="no image decoder"):
        reconstructing_learner(0.0).reconstruction_error("head", None)  # type: ignore[arg-type]


def test_a_reconstructing_checkpoint_resumes_exactly_and_differs_from_the_plain_run(tmp_path):
    from marl_switch.train.trainer import train

    learner = dataclasses.replace(FAST.learner, reconstruction_weight=0.1)
    config = fast(variant="switching", episodes=4, checkpoint_every=2, learner=learner)
    train(config, tmp_path / "whole", progress=False)
    train(dataclasses.replace(config, episodes=2), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    whole = (tmp_path / "whole" / "metrics.csv").read_bytes()
    assert whole == (tmp_path / "split" / "metrics.csv").read_bytes()
    train(dataclasses.replace(config, learner=FAST.learner), tmp_path / "plain", progress=False)
    assert (tmp_path / "plain" / "metrics.csv").read_bytes() != whole
