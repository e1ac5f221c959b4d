"""Training, evaluation and their configuration.

The names below load on first use (PEP 562), so that importing a light module of this
package (the env worker's child process imports ``train.env_worker``) does not import torch.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from marl_switch.train.config import TrainConfig
    from marl_switch.train.trainer import RunResult, evaluate, train

__all__ = ["RunResult", "TrainConfig", "evaluate", "train"]

_HOMES = {"TrainConfig": "config", "RunResult": "trainer", "evaluate": "trainer", "train": "trainer"}


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"marl_switch.train.{_HOMES[name]}"), name)
