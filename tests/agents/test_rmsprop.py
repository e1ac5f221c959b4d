"""The learner's RMSprop: the same parameters as torch's, bit for bit, and torch's state format."""

from __future__ import annotations

import subprocess
import sys

import pytest
import torch

from marl_switch.agents.rmsprop import RMSprop

SHAPES = [(8, 40, 51), (16, 1, 5, 5), (32,), (8, 1, 3)]
LR, ALPHA, EPS = 1e-3, 0.9, 1e-7


def torch_rmsprop(params: list[torch.Tensor], momentum: float = 0.0) -> torch.optim.RMSprop:
    return torch.optim.RMSprop(params, lr=LR, alpha=ALPHA, eps=EPS, momentum=momentum)


def our_rmsprop(params: list[torch.Tensor]) -> RMSprop:
    return RMSprop(params, lr=LR, alpha=ALPHA, eps=EPS)


def _pair() -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    generator = torch.Generator().manual_seed(0)
    theirs = [torch.randn(shape, generator=generator).requires_grad_(True) for shape in SHAPES]
    ours = [tensor.detach().clone().requires_grad_(True) for tensor in theirs]
    return theirs, ours


def _steps(
    optimisers: list, parameters: list[list[torch.Tensor]], steps: int, seed: int, skip: int | None = None
) -> None:
    """The same gradients (growing, so ``square_avg`` keeps moving) into both, then a step of each."""
    generator = torch.Generator().manual_seed(seed)
    for step in range(steps):
        grads = [torch.randn(shape, generator=generator) * (step + 1) for shape in SHAPES]
        for params in parameters:
            for index, (param, grad) in enumerate(zip(params, grads, strict=True)):
                param.grad = None if index == skip else grad.clone()
        for optimiser in optimisers:
            optimiser.step()


def test_steps_equal_torch_rmsprop_bit_for_bit() -> None:
    theirs, ours = _pair()
    torch_opt = torch_rmsprop(theirs)
    our_opt = our_rmsprop(ours)
    _steps([torch_opt, our_opt], [theirs, ours], steps=15, seed=1, skip=3)  # one parameter without gradients
    _steps([torch_opt, our_opt], [theirs, ours], steps=15, seed=2)
    for their, our in zip(theirs, ours, strict=True):
        assert torch.equal(their, our)
    assert not torch.equal(theirs[0], _pair()[0][0]), "the parameters moved"


def test_state_dict_is_torch_format_and_loads_both_ways() -> None:
    theirs, ours = _pair()
    torch_opt = torch_rmsprop(theirs)
    our_opt = our_rmsprop(ours)
    _steps([torch_opt, our_opt], [theirs, ours], steps=10, seed=1, skip=3)
    their_state, our_state = torch_opt.state_dict(), our_opt.state_dict()
    assert sorted(our_state["state"]) == sorted(their_state["state"]) == [0, 1, 2]  # index 3 never had a gradient
    for index, entry in their_state["state"].items():
        assert our_state["state"][index].keys() == entry.keys()
        for key, value in entry.items():
            assert torch.equal(our_state["state"][index][key], value)
            assert our_state["state"][index][key].dtype == value.dtype
    assert our_state["param_groups"] == their_state["param_groups"]

    # swap the states: each optimiser continues from the other's, and they still agree
    torch_opt.load_state_dict(our_state)
    our_opt.load_state_dict(their_state)
    _steps([torch_opt, our_opt], [theirs, ours], steps=5, seed=3)
    for their, our in zip(theirs, ours, strict=True):
        assert torch.equal(their, our)


def test_state_dict_is_a_copy() -> None:
    _, ours = _pair()
    optimiser = our_rmsprop(ours)
    _steps([optimiser], [ours], steps=2, seed=1)
    saved = optimiser.state_dict()
    before = saved["state"][0]["square_avg"].clone()
    _steps([optimiser], [ours], steps=2, seed=2)
    assert torch.equal(saved["state"][0]["square_avg"], before)


def test_load_refuses_other_options_and_shapes() -> None:
    theirs, ours = _pair()
    momentum = torch_rmsprop(theirs, momentum=0.5)
    _steps([momentum], [theirs], steps=1, seed=1)
    optimiser = our_rmsprop(ours)
    with pytest.raises(ValueError, match="momentum"):
        optimiser.load_state_dict(momentum.state_dict())
    fewer = our_rmsprop(ours[:2])
    with pytest.raises(ValueError, match="this optimiser has 2"):
        fewer.load_state_dict(optimiser.state_dict())
    other = [torch.zeros(shape[::-1], requires_grad=True) for shape in SHAPES]
    _steps([optimiser], [ours], steps=1, seed=1)
    with pytest.raises(ValueError, match="shape"):
        our_rmsprop(other).load_state_dict(optimiser.state_dict())


def test_building_a_learner_does_not_import_dynamo() -> None:
    """A torch.optim optimiser imports torch._dynamo (seconds of a short run); the learner's does not."""
    code = (
        "import sys, torch\n"
        "from marl_switch.agents.rmsprop import RMSprop\n"
        "p = [torch.zeros(3, requires_grad=True)]\n"
        "o = RMSprop(p, lr=1e-3, alpha=0.9, eps=1e-7)\n"
        "p[0].grad = torch.ones(3); o.step(); o.load_state_dict(o.state_dict())\n"
        "print('torch._dynamo' in sys.modules)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"
