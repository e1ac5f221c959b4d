"""Target networks hold the layers that give Q-values, and only those.

A target only bootstraps Q-values, so it carries no copy of the privileged auxiliary head or of
the image decoder. Each test rejects a named wrong version: a target with those copies, a soft
update that pairs parameters by position (it would pair a trunk weight with a head weight once
the lists differ), a checkpoint from before that no longer loads, and a loader that lets a
needed weight go missing.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig, SwitchingDQN
from tests.agents.helpers import TINY_NETWORK, layout, transition


def learner(*, seed: int = 0) -> SwitchingDQN:
    """Both extra layers at once: the privileged auxiliary head and the image decoder."""
    return SwitchingDQN(
        dataclasses.replace(layout(), privileged_size=2),
        ("head", "hand"),
        switcher_head=7,
        network=TINY_NETWORK,
        learner=LearnerConfig(privileged_auxiliary_weight=0.1, reconstruction_weight=0.1),
        seed=seed,
    )


def test_the_target_has_the_q_layers_of_the_online_network_and_nothing_else():
    dqn = learner()
    online, target = dqn.online["head"], dqn.target["head"]
    assert target.auxiliary is None and target.decoder is None
    assert online.auxiliary is not None and online.decoder is not None  # the online network keeps them
    online_weights, target_weights = online.state_dict(), target.state_dict()
    left_out = sorted(set(online_weights) - set(target_weights))
    assert left_out and all(name.startswith(("auxiliary.", "decoder.")) for name in left_out)
    for name, value in target_weights.items():
        assert torch.equal(value, online_weights[name]), name
    assert not any(parameter.requires_grad for parameter in target.parameters())


def test_a_soft_update_moves_each_target_weight_towards_the_online_weight_of_its_name():
    rng = np.random.default_rng(0)
    dqn = learner()
    for _ in range(40):
        dqn.buffers["head"].add(dataclasses.replace(transition(rng), privileged=rng.uniform(-1, 1, 2)))
    before = {name: value.clone() for name, value in dqn.target["head"].named_parameters()}
    dqn.update("head", dqn.buffers["head"].sample(32))
    online = dict(dqn.online["head"].named_parameters())
    weight = dqn.config.target_update
    for name, value in dqn.target["head"].named_parameters():
        expected = torch.lerp(before[name], online[name], weight)
        torch.testing.assert_close(value, expected, rtol=0, atol=1e-7, msg=name)
    assert any(not torch.equal(before[name], value) for name, value in dqn.target["head"].named_parameters())


def test_a_checkpoint_whose_targets_still_hold_those_copies_loads():
    """Checkpoints written before targets left the copies out hold them: they are dropped on load."""
    saved = learner(seed=1).state_dict()
    for mode in ("head", "hand"):
        online = saved["online"][mode]
        saved["target"][mode] = {
            **saved["target"][mode],
            **{k: v for k, v in online.items() if k not in saved["target"][mode]},
        }
    assert any(name.startswith("auxiliary.") for name in saved["target"]["head"])
    resumed = learner(seed=2)
    resumed.load_state_dict(saved)
    for name, value in resumed.target["head"].state_dict().items():
        assert torch.equal(value, saved["target"]["head"][name]), name


def test_a_target_weight_missing_from_a_checkpoint_is_an_error():
    saved = learner(seed=1).state_dict()
    name = next(iter(saved["target"]["hand"]))
    del saved["target"]["hand"][name]
    with pytest.raises(RuntimeError, match="Missing key"):
        learner(seed=2).load_state_dict(saved)
