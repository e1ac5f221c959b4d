"""Training, evaluation and their configuration."""

from marl_switch.train.config import TrainConfig
from marl_switch.train.trainer import RunResult, evaluate, train

__all__ = ["RunResult", "TrainConfig", "evaluate", "train"]
