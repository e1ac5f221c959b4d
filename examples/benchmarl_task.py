"""BenchMARL IPPO on the Sawyer task, with BenchMARL's CNN model on the image.

BenchMARL pins its own TorchRL and torch: install it in an environment of its own
(docs/integrations.md). The task is ``marl_switch.integrations.benchmarl.SawyerSwitchTask``.

    python examples/benchmarl_task.py --frames 2000
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile

from benchmarl.algorithms import IppoConfig
from benchmarl.experiment import Experiment, ExperimentConfig
from benchmarl.models import CnnConfig, MlpConfig, SequenceModelConfig

from marl_switch.integrations.benchmarl import SawyerSwitchTask


def make_experiment(frames: int, folder: str, max_cycles: int = 50) -> Experiment:
    config = ExperimentConfig.get_from_yaml()
    # A batch holds at least one whole episode per env: BenchMARL's progress bar shows
    # "mean return = nan" for a batch in which no episode finished.
    batch = max(frames // 4, config.on_policy_n_envs_per_worker * max_cycles)
    config.on_policy_collected_frames_per_batch = batch
    config.max_n_frames = max(frames, batch)
    config.on_policy_n_minibatch_iters = 1
    config.on_policy_minibatch_size = 50
    config.evaluation = False
    config.loggers = []
    config.save_folder = folder
    config.train_device = config.sampling_device = "cpu"
    # BenchMARL's default CNN (three 3x3 stride-1 layers) keeps 74 x 74 x 32 features of an
    # 80 x 80 image; strided layers (80 -> 19 -> 8 -> 6 pixels) make it about 20x faster here.
    cnn = dataclasses.replace(
        CnnConfig.get_from_yaml(), cnn_num_cells=[16, 32, 32], cnn_kernel_sizes=[8, 4, 3], cnn_strides=[4, 2, 1]
    )
    model = SequenceModelConfig(model_configs=[cnn, MlpConfig.get_from_yaml()], intermediate_sizes=[64])
    return Experiment(
        task=SawyerSwitchTask.SWITCH.get_task(config={"max_cycles": max_cycles}),
        algorithm_config=IppoConfig.get_from_yaml(),
        model_config=model,
        critic_model_config=model,
        seed=0,
        config=config,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=2000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        experiment = make_experiment(args.frames, folder)
        experiment.run()
        print(f"trained {experiment.total_frames} frames of IPPO on the Sawyer task")


if __name__ == "__main__":
    main()
