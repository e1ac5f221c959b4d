"""``LearnerConfig.precision``: a bfloat16 trunk under autocast, float32 weights, heads and Q-values.

Each test names the mutant it rejects. Whether bfloat16 is faster depends on the CPU
(``benchmarks/update_cost.py`` measures it); these tests check what it computes.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig, SwitchingDQN
from marl_switch.agents import switching_dqn as switching_dqn_module
from marl_switch.agents.replay import Batch
from tests.agents.helpers import learner, transition


def pair(**fields) -> tuple[SwitchingDQN, SwitchingDQN]:
    """The same seeded learner in float32 and in bfloat16 (same initial weights)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the emulated-bfloat16 warning on CPUs without it
        return learner(precision="float32", **fields), learner(precision="bfloat16", **fields)


def one_batch(dqn: SwitchingDQN, seed: int = 0) -> Batch:
    rng = np.random.default_rng(seed)
    for _ in range(dqn.config.batch_size):
        dqn.buffers["head"].add(transition(rng))
    return dqn.buffers["head"].sample(dqn.config.batch_size)


def output_dtypes(dqn: SwitchingDQN, batch: Batch) -> dict[str, torch.dtype]:
    """The dtype of the first convolution's and the first head layer's outputs in one forward pass."""
    net = dqn.online["head"]
    assert net.trunk is not None
    seen: dict[str, torch.dtype] = {}

    def recorder(name: str):
        def hook(module, inputs, output) -> None:  # returns None: the output is left as it is
            seen[name] = output.dtype

        return hook

    hooks = [
        net.trunk[0].register_forward_hook(recorder("conv")),
        net.hidden[0].register_forward_hook(recorder("head")),
    ]
    net(torch.from_numpy(batch.image), torch.from_numpy(batch.joints))
    for hook in hooks:
        hook.remove()
    return seen


def test_bfloat16_runs_the_trunk_in_bfloat16_and_the_heads_in_float32():
    """Rejects an option that changes nothing (conv in float32) and one that autocasts the heads too."""
    full, half = pair(batch_size=4, buffer_capacity=16)
    batch = one_batch(full)
    assert output_dtypes(full, batch) == {"conv": torch.float32, "head": torch.float32}
    assert output_dtypes(half, batch) == {"conv": torch.bfloat16, "head": torch.float32}


def test_q_values_are_float32_and_close_to_the_float32_networks():
    """Same weights: the Q-values differ by bfloat16's rounding of the trunk (< 2 % of their spread)
    but not by nothing (rejects a bfloat16 learner that silently runs float32)."""
    full, half = pair(batch_size=4, buffer_capacity=16)
    batch = one_batch(full)
    q_full = full.q_values_batch("head", batch.image, batch.joints)
    q_half = half.q_values_batch("head", batch.image, batch.joints)
    assert q_half.dtype == np.float32
    finite = np.isfinite(q_full)
    assert (finite == np.isfinite(q_half)).all()
    difference = np.abs(q_full[finite] - q_half[finite]).max()
    assert 0 < difference < 0.02 * np.ptp(q_full[finite])


def test_an_update_moves_the_float32_weights_as_the_float32_learner_does():
    """The seeded check of the same learning: from the same weights and batch, ten updates move every
    parameter in nearly the same direction (cosine > 0.99) and by nearly the same amount, and the
    weights, their gradients and the optimiser state stay float32 (rejects a bfloat16 copy of the
    weights, whose RMSprop steps would round away)."""
    full, half = pair(batch_size=8, buffer_capacity=16)
    batch = one_batch(full)
    start = [p.detach().clone() for p in full.online["head"].parameters()]
    for dqn in (full, half):
        for _ in range(10):
            dqn.update("head", batch)
    for before, a, b in zip(start, full.online["head"].parameters(), half.online["head"].parameters(), strict=True):
        assert a.dtype == b.dtype == torch.float32
        assert b.grad is not None and b.grad.dtype == torch.float32
        step_full, step_half = (a - before).flatten(), (b - before).flatten()
        cosine = torch.nn.functional.cosine_similarity(step_full, step_half, dim=0)
        assert cosine > 0.99
        assert abs(step_half.norm() / step_full.norm() - 1) < 0.05
    assert all(
        value.dtype == torch.float32
        for state in half.optimizers["head"].state_dict()["state"].values()
        for value in state.values()
        if isinstance(value, torch.Tensor) and value.is_floating_point()
    )


def test_the_target_networks_bootstrap_in_the_same_precision():
    """The targets' trunk is the online one's copy: bfloat16 too (rejects a float32 target network)."""
    _, half = pair(batch_size=4, buffer_capacity=16)
    assert half.target["head"].trunk_autocast == torch.bfloat16
    assert half.target["hand"].trunk_autocast == torch.bfloat16


def test_an_unknown_precision_is_refused_by_name():
    with pytest.raises(ValueError, match=r"LearnerConfig\.precision.*'float16'"):
        LearnerConfig(precision="float16")  # type: ignore[arg-type]


@pytest.mark.parametrize(("native", "warns"), [(False, True), (True, False), (None, False)])
def test_bfloat16_on_a_cpu_that_emulates_it_warns(monkeypatch, native, warns):
    """A user asking for bfloat16 on a CPU without AVX512-BF16 is told it will be slower, not faster."""
    monkeypatch.setattr(switching_dqn_module, "cpu_has_native_bfloat16", lambda: native)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        learner(precision="bfloat16")
        learner(precision="float32")
    messages = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert len(messages) == int(warns)
    if warns:
        assert "without AVX512-BF16" in messages[0]
        assert "--learner.precision float32" in messages[0]
