"""The learner's optimiser: plain RMSprop, bit-exact to ``torch.optim.RMSprop``, allocating nothing per step.

Plain RMSprop (no momentum, not centred, no weight decay: the options Algorithm 1 uses) does,
per parameter, ``v <- alpha * v + (1 - alpha) * g * g`` and ``p <- p - lr * g / (sqrt(v) + eps)``.
``torch.optim.RMSprop`` allocates a fresh ``sqrt(v)`` per parameter and step (the first head
layer's is 6.7 MB, so every update pays page faults and zero-filling for it), and any
``torch.optim.Optimizer`` imports ``torch._dynamo`` when it is built (1.5-2 s of a short run's
wall time on the reference machine). This class runs torch's operations, in torch's order,
into a denominator buffer kept per parameter, so its parameters are the same bit for bit,
and its ``state_dict`` is torch's format (``state``: per parameter index ``step`` and
``square_avg``; ``param_groups``): a checkpoint written with either optimiser loads into the
other.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import torch
from torch import Tensor

PLAIN_OPTIONS: dict[str, Any] = {
    "momentum": 0,
    "centered": False,
    "weight_decay": 0,
    "capturable": False,
    "foreach": None,
    "maximize": False,
    "differentiable": False,
}
"""The ``torch.optim.RMSprop`` options this optimiser implements, with the values it implements."""


class RMSprop:
    """Plain RMSprop over a fixed list of parameters (one group), with preallocated denominators."""

    def __init__(self, params: Iterable[Tensor], *, lr: float, alpha: float, eps: float) -> None:
        self.params = list(params)
        if not self.params:
            raise ValueError("RMSprop got an empty parameter list")
        self.lr, self.alpha, self.eps = float(lr), float(alpha), float(eps)
        self.steps = [torch.zeros((), dtype=torch.float32) for _ in self.params]
        """Steps taken, per parameter: torch's ``state["step"]`` (it counts only steps with a gradient)."""
        self.square_avgs = [torch.zeros_like(p, memory_format=torch.preserve_format) for p in self.params]
        self._denominators = [torch.empty_like(p, memory_format=torch.preserve_format) for p in self.params]

    def zero_grad(self) -> None:
        """Drop the gradients (torch's ``zero_grad(set_to_none=True)``)."""
        for param in self.params:
            param.grad = None

    @torch.no_grad()
    def step(self) -> None:
        for index, param in enumerate(self.params):
            grad = param.grad
            if grad is None:
                continue
            if grad.is_sparse:
                raise RuntimeError("RMSprop does not support sparse gradients")
            self.steps[index] += 1
            square_avg = self.square_avgs[index]
            square_avg.mul_(self.alpha).addcmul_(grad, grad, value=1 - self.alpha)
            denominator = torch.sqrt(square_avg, out=self._denominators[index]).add_(self.eps)
            param.addcdiv_(grad, denominator, value=-self.lr)

    def state_dict(self) -> dict[str, Any]:
        """Torch's format; parameters that never had a gradient have no state, as in torch."""
        state = {
            index: {"step": self.steps[index].clone(), "square_avg": self.square_avgs[index].clone()}
            for index in range(len(self.params))
            if self.steps[index].item() > 0
        }
        group = {"lr": self.lr, "alpha": self.alpha, "eps": self.eps, **PLAIN_OPTIONS}
        return {"state": state, "param_groups": [{**group, "params": list(range(len(self.params)))}]}

    def load_state_dict(self, saved: dict[str, Any]) -> None:
        """Load a state written by this class or by ``torch.optim.RMSprop`` with the plain options."""
        groups = saved.get("param_groups")
        if not isinstance(groups, list) or len(groups) != 1:
            raise ValueError(f"RMSprop state must have one parameter group, got {groups!r:.200}")
        group = groups[0]
        if list(group.get("params", ())) != list(range(len(self.params))):
            raise ValueError(
                f"RMSprop state is for parameters {group.get('params')!r:.200}, this optimiser has {len(self.params)}"
            )
        options = {name: group.get(name, plain) for name, plain in PLAIN_OPTIONS.items()}
        extras = {name: value for name, value in options.items() if bool(value) != bool(PLAIN_OPTIONS[name])}
        if extras:
            raise ValueError(f"RMSprop state uses options this optimiser does not implement: {extras}")
        state = saved.get("state", {})
        loaded = []
        for index, param in enumerate(self.params):
            entry = state.get(index)
            if entry is None:
                loaded.append((torch.zeros((), dtype=torch.float32), torch.zeros_like(param)))
                continue
            square_avg = entry["square_avg"]
            if tuple(square_avg.shape) != tuple(param.shape):
                raise ValueError(
                    f"RMSprop state of parameter {index} has shape {tuple(square_avg.shape)}, "
                    f"the parameter {tuple(param.shape)}"
                )
            step = torch.as_tensor(entry["step"], dtype=torch.float32).clone().reshape(())
            loaded.append((step, square_avg.to(dtype=param.dtype, device=param.device).clone()))
        self.lr, self.alpha, self.eps = float(group["lr"]), float(group["alpha"]), float(group["eps"])
        for index, (step, square_avg) in enumerate(loaded):
            self.steps[index] = step
            self.square_avgs[index].copy_(square_avg)
