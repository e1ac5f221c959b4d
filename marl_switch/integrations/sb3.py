"""Stable-Baselines3 through SuperSuit: the env as an SB3 vector env, and its image pipeline.

SuperSuit turns the PettingZoo ParallelEnv into a vector env with one slot per agent
(``pettingzoo_env_to_vec_env_v1``) and stacks copies (``concat_vec_envs_v1``, in worker
processes when ``cpus > 1``); one SB3 policy then serves every agent, told apart by the
one-hot ``agent_id`` of the default Dict observation. Every agent needs the same action
space: keep the default ternary switcher.

Known limits this module works around or refuses:

* SuperSuit's ``ConcatVecEnv`` (in-process) and ``ProcConcatVec`` (worker processes) have
  no ``seed()``, which SB3 calls when an algorithm gets ``seed=``: ``train`` seeds with
  ``set_random_seed`` and never passes ``seed=``.
* SuperSuit's image wrappers assume channels-last images: with ``channels_first=True``
  ``resize_v1`` fails and ``frame_stack_v1`` stacks along the wrong axis, silently, and
  ``resize_v1`` does not work on the ``flat`` layout. ``image_pipeline`` refuses those
  settings with an error that says so.
* The image pipeline gives float images already in [0, 1]: SB3's ``CnnPolicy`` must not
  divide them by 255 again (``train`` passes ``normalize_images=False``), and SB3 moves
  channels first only for uint8 images, so ``image_pipeline(channels_first_output=True)``
  moves them itself, after SuperSuit's wrappers.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import supersuit as ss
from gymnasium import spaces
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv

from marl_switch.envs import sawyer_switch_v0


def make_vec_env(envs: int = 2, cpus: int = 2, **overrides: Any) -> VecEnv:
    """``envs`` copies of the env, each contributing one vector slot per agent."""
    env = sawyer_switch_v0.parallel_env(**overrides)  # every agent has Discrete(3): SuperSuit needs that
    vector = ss.pettingzoo_env_to_vec_env_v1(env)
    return ss.concat_vec_envs_v1(vector, envs, num_cpus=cpus, base_class="stable_baselines3")  # type: ignore[no-any-return]


def image_pipeline(size: int = 40, stack: int = 4, *, channels_first_output: bool = False, **overrides: Any) -> Any:
    """The image-only layout through SuperSuit's observation wrappers: (size, size, stack) floats in [0, 1].

    ``channels_first_output`` moves the stacked channels first at the end, (stack, size, size),
    which SB3's ``CnnPolicy`` needs for float images.
    """
    layout = overrides.pop("obs_layout", "image")
    if layout != "image":
        raise ValueError(f"SuperSuit's resize_v1 works on an image observation: use obs_layout='image', got {layout!r}")
    if overrides.get("channels_first"):
        raise ValueError(
            "SuperSuit's image wrappers assume channels-last images (resize_v1 fails, frame_stack_v1 stacks along "
            "the wrong axis): build the env with channels_first=False and move the axis after the wrappers"
        )
    if overrides.get("float_images"):
        raise ValueError("image_pipeline scales the images itself (dtype_v0 + normalize_obs_v0): drop float_images")
    env = sawyer_switch_v0.parallel_env(obs_layout="image", **overrides)
    env = ss.resize_v1(env, size, size)
    env = ss.dtype_v0(env, np.float32)
    env = ss.normalize_obs_v0(env, env_min=0.0, env_max=1.0)
    env = ss.frame_stack_v1(env, stack)
    if channels_first_output:
        env = ss.observation_lambda_v0(env, lambda obs, _space: np.moveaxis(obs, -1, 0), _channels_first_space)
    return env


def _channels_first_space(space: spaces.Box) -> spaces.Box:
    """The float32 space of image_pipeline with the channel axis moved first."""
    return spaces.Box(np.moveaxis(space.low, -1, 0), np.moveaxis(space.high, -1, 0), dtype=np.float32)


def train(algo: str, steps: int, vector: VecEnv, seed: int = 0, policy: str = "MultiInputPolicy") -> PPO | DQN:
    """PPO or DQN for ``steps`` agent-steps on ``vector`` (seeded without ``seed=``: see the module notes)."""
    set_random_seed(seed)
    kwargs: dict[str, Any] = {"verbose": 0}
    if policy == "CnnPolicy":  # float (H, W, C) images in [0, 1] from image_pipeline: see the module notes
        kwargs["policy_kwargs"] = {"normalize_images": False}
    if algo == "ppo":
        model: PPO | DQN = PPO(policy, vector, n_steps=64, batch_size=128, n_epochs=2, **kwargs)
    elif algo == "dqn":
        model = DQN(policy, vector, buffer_size=5000, learning_starts=256, batch_size=32, **kwargs)
    else:
        raise ValueError(f"algo must be 'ppo' or 'dqn', got {algo!r}")
    return model.learn(total_timesteps=steps)
