"""Configuration of the state switching DQN: network shape and learning constants.

Defaults are the paper's (section 4) where it states them: gamma 0.9, RMSprop with
learning rate 0.001 and rho 0.9, Huber loss, soft target updates with weight 0.1, replay
buffers of 2000 transitions, epsilon starting at 0.1 and decaying exponentially over
episodes, dense head layers of 512 and 100 units. Where it is silent (convolution sizes,
batch size D, epsilon decay rate, the intrinsic reward's temperature) the choice is
documented on the field.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from marl_switch.choices import check_choice

SwitcherOutput = Literal["sigmoid", "linear"]
Exploration = Literal["joint", "per_agent"]
IntrinsicState = Literal["next", "current"]
EpsilonSchedule = Literal["episode", "budget"]
SwitcherReward = Literal["intrinsic", "extrinsic"]
"""What the learner trains its switcher head on (the env's ``SwitcherAgentReward`` is what the
env hands the switcher agent, another choice)."""
Precision = Literal["float32", "bfloat16"]
Optimizer = Literal["rmsprop", "adam"]


def _positive_ints(name: str, values: tuple[int, ...], length: int | None = None) -> None:
    if not values or not all(isinstance(v, int) and v > 0 for v in values):
        raise ValueError(f"{name} must be a non-empty tuple of positive integers, got {values!r}")
    if length is not None and len(values) != length:
        raise ValueError(f"{name} must have {length} entries, got {len(values)}: {values!r}")


@dataclass(frozen=True, kw_only=True)
class NetworkConfig:
    """Shape of each mode's Q-network: a shared CNN trunk, then one head per agent."""

    ADDED_FIELDS: ClassVar[dict[str, Any]] = {
        "coordinate_channels": False,
        "auxiliary_hidden": (128,),
        "spatial_softmax": False,
    }
    """Fields added since 0.1 (field -> the value runs had before): older ``config.json`` files load as they ran."""

    conv_channels: tuple[int, ...] = (16, 32, 4)
    """Output channels of the convolution blocks; each block is conv, max-pool, ReLU. The
    paper has three pooling layers but gives no widths. The last block's 4 channels keep the
    flattened features at 400 (for 80 x 80 images), which sets the size of every head's first
    512-unit layer: 8 heads x 407 x 512 weights, the bulk of the network and of the time of a
    forward pass for acting."""
    kernel_sizes: tuple[int, ...] = (5, 3, 3)
    """Square kernel of each convolution ('same' padding)."""
    pool: int = 2
    """Max-pooling window and stride of each block."""
    head_hidden: tuple[int, ...] = (512, 100)
    """Dense layers of every agent's head (the paper's 512 and 100 units, ReLU)."""
    coordinate_channels: bool = False
    """Add two input channels holding each pixel's row and column, scaled to [-1, 1], before the
    first convolution (CoordConv, Liu et al. 2018): convolutions are translation-equivariant and
    pooling throws away where a feature was, so the trunk gets where-in-the-image for free, which
    a regression of the cube's position needs. Not in the paper (False: its trunk)."""
    spatial_softmax: bool = False
    """End the trunk in a spatial softmax instead of the last block's pooling and flattening: each
    of the last convolution's channels becomes a distribution over its pixels (a softmax with one
    learned temperature), read out as its expected column and row in [-1, 1], so the heads get 2
    features per channel, each a keypoint's position in the image (Levine et al. 2016, "End-to-end
    training of deep visuomotor policies"). The keypoints are read at the resolution the earlier
    blocks' poolings leave (``pool`` 1: the full image's). Not in the paper (False: its trunk)."""
    auxiliary_hidden: tuple[int, ...] = (128,)
    """Dense layers (ReLU) of each auxiliary head: the one that regresses the cube's position from
    the trunk's features and the joint angles, which exists only when
    ``LearnerConfig.privileged_auxiliary_weight`` or ``hindsight_auxiliary_weight`` > 0 (the
    widths of the probe in shared/reference/learner-probes.md), and the reward and distance-to-go
    heads of ``reward_prediction_weight`` and ``distance_to_go_weight``."""
    switcher_output: SwitcherOutput = "sigmoid"
    """The paper gives the switcher head sigmoid outputs. A Q-value of discounted intrinsic
    rewards in [0, 1] lies in [0, 1 / (1 - switcher_gamma)], so ``sigmoid`` scales the sigmoid
    by that bound; ``linear`` makes the switcher head linear like the joint heads."""

    def __post_init__(self) -> None:
        _positive_ints("NetworkConfig.conv_channels", self.conv_channels)
        _positive_ints("NetworkConfig.kernel_sizes", self.kernel_sizes, len(self.conv_channels))
        if any(k % 2 == 0 for k in self.kernel_sizes):
            raise ValueError(f"NetworkConfig.kernel_sizes must be odd (for 'same' padding), got {self.kernel_sizes}")
        if not (isinstance(self.pool, int) and self.pool >= 1):
            raise ValueError(f"NetworkConfig.pool must be an integer >= 1, got {self.pool!r}")
        _positive_ints("NetworkConfig.head_hidden", self.head_hidden)
        _positive_ints("NetworkConfig.auxiliary_hidden", self.auxiliary_hidden)
        check_choice("NetworkConfig.switcher_output", self.switcher_output, SwitcherOutput)
        for name in ("coordinate_channels", "spatial_softmax"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"NetworkConfig.{name} must be true or false, got {getattr(self, name)!r}")


@dataclass(frozen=True, kw_only=True)
class LearnerConfig:
    """Constants of Algorithm 1."""

    ADDED_FIELDS: ClassVar[dict[str, Any]] = {
        "background_updates": False,
        "updates_per_trigger": 1,
        "n_step": 1,
        "double_dqn": False,
        "augment_shift": 0,
        "precision": "float32",
        "privileged_auxiliary_weight": 0.0,
        "optimizer": "rmsprop",
        "reconstruction_weight": 0.0,
        "policy_average": 0.0,
        "switcher_reward": "intrinsic",
        "epsilon_schedule": "episode",
        "epsilon_decay_fraction": 0.5,
        "hindsight_auxiliary_weight": 0.0,
        "hindsight_window": 10,
        "hindsight_max_residual": 0.01,
        "reward_prediction_weight": 0.0,
        "distance_to_go_weight": 0.0,
    }
    """Fields added since 0.1 (field -> the value runs had before): older ``config.json`` files load as they ran."""

    gamma: float = 0.9
    """Discount factor (paper: 0.9)."""
    optimizer: Optimizer = "rmsprop"
    """Each mode network's optimiser: ``rmsprop``, plain RMSprop with ``rms_rho`` and ``rms_eps``
    (the paper); ``adam``, ``torch.optim.Adam`` with PyTorch's defaults (betas 0.9 and 0.999,
    eps 1e-8), the optimiser of most DQN work since Rainbow and of the localisation screen
    (``benchmarks/localisation.py``). Both take ``learning_rate``."""
    learning_rate: float = 0.001
    """Learning rate of the optimiser (paper: RMSprop, 0.001)."""
    rms_rho: float = 0.9
    """RMSprop smoothing constant rho (paper: 0.9; PyTorch calls it alpha); ``rmsprop`` only."""
    rms_eps: float = 1e-7
    """RMSprop epsilon (Keras' default, as the paper used Keras-style settings); ``rmsprop`` only."""
    batch_size: int = 32
    """D: a mode's network is updated on a minibatch of D whenever its buffer grew by D."""
    buffer_capacity: int = 2000
    """Transitions kept per mode's replay buffer (paper: a deque of 2000)."""
    updates_per_trigger: int = 1
    """Gradient steps each time a mode's buffer has grown by D, each on a minibatch of its own:
    the replay ratio (sampled transitions per collected one) is this number. The paper's one step
    per D new transitions samples about 63 % of the transitions of a run at least once."""
    n_step: int = 1
    """Rewards summed before bootstrapping: y = sum_(i<n) gamma^i r_(k+i) + gamma^n max_a'
    Q_target[m_(k+n)](x_(k+n), a'), from the target network of the mode of x_(k+n) as Algorithm 1
    bootstraps from the mode switched to; fewer at an episode's end (none after success). The
    paper's one-step target is 1."""
    double_dqn: bool = False
    """Double DQN bootstrap: the action a' is the argmax of the online network of the mode
    switched to, its value that mode's target network (van Hasselt et al., 2016); off, both come
    from the target network (Algorithm 1)."""
    augment_shift: int = 0
    """Random-shift image augmentation of every sampled minibatch (DrQ, Kostrikov et al., 2021):
    each image, pad it by this many pixels (repeating the border) and crop it back at a uniform
    offset; x_k and x_(k+1) shift independently. 0: no augmentation (the paper)."""
    precision: Precision = "float32"
    """Arithmetic of the CNN trunk in every forward pass (acting, updates, bootstrap targets):
    ``bfloat16`` runs it under ``torch.autocast`` in bfloat16 (much cheaper convolutions on a CPU
    with AVX512-BF16 or AMX, and on GPUs), while the weights, their gradients, the optimiser and the
    heads stay float32: Q-values a few mm apart are not rounded to bfloat16's 3 significant digits.
    ``float32`` (the paper) runs everything in float32."""
    privileged_auxiliary_weight: float = 0.0
    """Privileged training (the asymmetric idea of Pinto et al., 2017): weight of an auxiliary
    squared-error loss, added to every update's TD loss, of a head that regresses the cube's x, y
    (scaled to [-1, 1] by the workspace) from the trunk's features and the joint angles. The cube's
    position is read from the info during training only and stored with each transition; the
    policy still acts from the image and joint angles alone, and the auxiliary head's output is
    never an input. A run with it is "privileged training" in every table: it never stands in for
    a camera result. 0: no auxiliary head (the paper). Needs a variant that reads images."""
    hindsight_auxiliary_weight: float = 0.0
    """Hindsight labels (issue 42): the auxiliary head of ``privileged_auxiliary_weight``, the same
    loss and weight, trained on cube positions fitted in hindsight to a finished episode's
    rewards and tip path (``agents.hindsight.label_episode``: r_ext is a difference of
    tip-to-cube distances, so the rewards along a known tip path pin the cube down) instead of
    the cube's true position. Needs no privileged data: the rewards, the joint angles' forward
    kinematics (the info's ``end_effector``, the paper's section 3.1) and the table's height. A
    transition is stored unlabelled and labelled when its episode ends; the loss skips the
    unlabelled ones (an episode still running, a fit that failed ``hindsight_max_residual``).
    0: no hindsight labels. At most one of the two label sources. Needs a variant that reads images."""
    hindsight_window: int = 10
    """Points (steps) per hindsight fit: an episode is cut into consecutive blocks of this many,
    each with a constant-velocity cube track of its own (docs/learning.md section 12: 10 points
    label the cube within 1.7 cm median under random actions, 0.5 cm while reaching)."""
    hindsight_max_residual: float = 0.01
    """A block's fit whose root-mean-square residual (m, of the distance differences) exceeds
    this labels nothing: the constant-velocity model did not explain the rewards."""
    reward_prediction_weight: float = 0.0
    """Reward prediction (UNREAL, Jaderberg et al., 2016; issue 42): weight of an auxiliary
    squared-error loss, added to every update's TD loss, of a head that predicts the transition's
    stored reward (r_ext; its n-step sum with ``n_step`` > 1) from the trunk's features, the joint
    angles and the actions taken (one-hot, every head's). r_ext is the tip's displacement along
    the direction to the cube, so predicting it from an action asks the trunk where the cube lies
    relative to the tip. Needs no privileged data. The target is standardised by the mean and
    standard deviation of the rewards the mode's buffer holds. 0: no reward head. Needs a variant
    that reads images."""
    distance_to_go_weight: float = 0.0
    """Distance-to-go (issue 42): weight of an auxiliary squared-error loss, added to every
    update's TD loss, of a head that regresses d_k - d_T, the sum of the episode's rewards from
    step k on (the tip-to-cube distance still to be closed, less what remains at the end), from
    the trunk's features and the joint angles. It needs only the episode's rewards: a transition
    is stored unlabelled and labelled when its episode ends, and the loss skips the unlabelled
    ones, as with hindsight labels. The target is standardised by the mean and standard deviation
    of the labels the mode's buffer holds. 0: no head. Needs a variant that reads images."""
    reconstruction_weight: float = 0.0
    """Image reconstruction (SAC-AE, Yarats et al., 2021): weight of an auxiliary squared-error loss,
    added to every update's TD loss, of a decoder (the trunk's blocks in reverse) that rebuilds the
    sampled image x_k from the trunk's features, so that the trunk keeps what the image holds, the
    cube included, without being told where it is. Needs no privileged data. 0: no decoder (the
    paper). Needs a variant that reads images."""
    policy_average: float = 0.0
    """Polyak averaging of the learned policy (Polyak and Juditsky, 1992): weight w of an
    exponential moving average of each mode's online weights, phi_avg <- w * phi + (1 - w) *
    phi_avg after every update (about the last 1 / w updates). The policy a checkpoint hands to
    evaluation, videos and ``--init-from`` is the averaged network. Training acts, bootstraps and
    computes r_int from the online and target networks exactly as without it, so a run's training
    is the same bit for bit. Why: a DQN's greedy policy churns from update to update, so the final
    weights' policy is a draw (greedy returns of the test task's switching learner swung from
    -0.18 to +0.43 m between checkpoints 10 episodes apart), and which draw a run ends on is
    decided by the CPU's rounding (docs/learning.md section 11). 0: the final online weights (the
    paper)."""
    target_update: float = 0.1
    """Soft target update weight: phi_t <- w * phi + (1 - w) * phi_t after each update (paper: 0.1)."""
    switcher_gamma: float = 0.9
    """Discount of the switcher head's intrinsic returns. The paper gives one gamma; 0 makes the
    switcher myopic (its Q-value is the expected r_int of the next view, in [0, 1])."""
    switcher_reward: SwitcherReward = "intrinsic"
    """What the switcher head learns from: ``intrinsic``, r_int (Algorithm 1); ``extrinsic``, the
    joints' r_ext, the control that asks whether r_int is what helps. A sigmoid switcher head
    then spans [-B, B] / (1 - switcher_gamma) with B = the env's MAX_EXTRINSIC_REWARD (r_ext can be
    negative) instead of [0, 1] / (1 - switcher_gamma)."""
    switcher_loss_weight: float = 1.0
    """Weight of the switcher head's loss against each joint head's (the paper sums them)."""
    huber_delta: float = 1.0
    """Huber loss threshold (the paper's 'slightly modified' squared error)."""
    epsilon_start: float = 0.1
    """Exploration rate in the first episode (paper: 0.1)."""
    epsilon_schedule: EpsilonSchedule = "episode"
    """``episode``: exponential decay by a fixed factor per episode, epsilon_e = max(min,
    start * decay^e), whatever the budget (the paper's 'decaying exponentially'); ``budget``:
    linear from ``epsilon_start`` to ``epsilon_min`` over the first ``epsilon_decay_fraction``
    of the run's training episodes, then ``epsilon_min``, so a longer run explores longer.
    A resumed run that is given more episodes stretches the rest of a ``budget`` schedule."""
    epsilon_decay: float = 0.99
    """Per-episode factor of the ``episode`` schedule's exponential decay."""
    epsilon_decay_fraction: float = 0.5
    """Share of the training episodes over which the ``budget`` schedule decays."""
    epsilon_min: float = 0.01
    """Floor of the decayed exploration rate."""
    exploration: Exploration = "joint"
    """``joint``: with probability epsilon the whole system action is random (Algorithm 1);
    ``per_agent``: each agent explores on its own coin."""
    intrinsic_temperature: float = 0.01
    """Softmax temperature (m) turning a head's Q-values into a distribution for the
    intrinsic reward. Q-values are returns of distance decreases, a few cm apart between
    actions, so 0.01 m makes such gaps matter."""
    intrinsic_state: IntrinsicState = "next"
    """Whose Q-values reward the switch at step k: ``next``, the network of the mode switched
    to, on the new observation x_(k+1) (the switch is rewarded for leading to a confident
    view); ``current``, the acting network on x_k."""
    threads: int = 1
    """Torch CPU threads of the learner; 0 leaves PyTorch's default (one per core). The result
    depends on it in the last bits (reductions split differently), so it is fixed rather than
    read off the machine. One thread is what a small batch of 32 can use: with the env in a
    worker process (``marl-switch train``) or one run per core (``compare``), processes x
    threads stay within the cores, and more threads per process oversubscribe them (OpenMP
    spin-waits then slow acting several times over; docs/speed.md has the measurement)."""
    device: str = "cpu"
    """Torch device for the networks (``cpu``, ``cuda``, ...)."""
    background_updates: bool = False
    """Run the updates in a background thread while the envs step and the learner acts, with
    acting (and the intrinsic reward) on a copy of the weights taken when the previous update
    finished: at most one update old. An update made due waits for the one before it, and an
    ended episode waits for all (so each loss is counted in the episode that made it due); the
    order is fixed by the loop, so a seeded run is still the same bytes every time. Off, every
    update runs before the next action is chosen from its weights, as Algorithm 1 reads."""

    @property
    def position_auxiliary_weight(self) -> float:
        """The auxiliary head's weight, whichever label source trains it (0: no head)."""
        return self.privileged_auxiliary_weight or self.hindsight_auxiliary_weight

    @property
    def auxiliary_heads(self) -> bool:
        """Whether any dense auxiliary head exists (position, reward or distance-to-go)."""
        return self.position_auxiliary_weight > 0 or self.reward_prediction_weight > 0 or self.distance_to_go_weight > 0

    def __post_init__(self) -> None:
        checks = (
            ("gamma", 0 <= self.gamma < 1, "[0, 1)"),
            ("switcher_gamma", 0 <= self.switcher_gamma < 1, "[0, 1)"),
            ("switcher_loss_weight", self.switcher_loss_weight >= 0, "[0, inf)"),
            ("privileged_auxiliary_weight", self.privileged_auxiliary_weight >= 0, "[0, inf)"),
            ("reconstruction_weight", self.reconstruction_weight >= 0, "[0, inf)"),
            ("hindsight_auxiliary_weight", self.hindsight_auxiliary_weight >= 0, "[0, inf)"),
            ("hindsight_max_residual", self.hindsight_max_residual > 0, "> 0"),
            ("reward_prediction_weight", self.reward_prediction_weight >= 0, "[0, inf)"),
            ("distance_to_go_weight", self.distance_to_go_weight >= 0, "[0, inf)"),
            ("learning_rate", 0 < self.learning_rate < 1, "(0, 1)"),
            ("rms_rho", 0 < self.rms_rho < 1, "(0, 1)"),
            ("rms_eps", 0 < self.rms_eps < 1, "(0, 1)"),
            ("target_update", 0 < self.target_update <= 1, "(0, 1]"),
            ("policy_average", 0 <= self.policy_average <= 1, "[0, 1]"),
            ("huber_delta", self.huber_delta > 0, "> 0"),
            ("epsilon_start", 0 <= self.epsilon_start <= 1, "[0, 1]"),
            ("epsilon_decay", 0 < self.epsilon_decay <= 1, "(0, 1]"),
            ("epsilon_decay_fraction", 0 < self.epsilon_decay_fraction <= 1, "(0, 1]"),
            ("epsilon_min", 0 <= self.epsilon_min <= self.epsilon_start, "[0, epsilon_start]"),
            ("intrinsic_temperature", self.intrinsic_temperature > 0, "> 0"),
        )
        for name, ok, allowed in checks:
            if not ok:
                raise ValueError(f"LearnerConfig.{name} must be in {allowed}, got {getattr(self, name)!r}")
        if self.privileged_auxiliary_weight > 0 and self.hindsight_auxiliary_weight > 0:
            raise ValueError(
                f"LearnerConfig.privileged_auxiliary_weight={self.privileged_auxiliary_weight} and "
                f"hindsight_auxiliary_weight={self.hindsight_auxiliary_weight} both train the one auxiliary head: "
                "choose one label source (the other 0)"
            )
        if not (
            isinstance(self.hindsight_window, int)
            and not isinstance(self.hindsight_window, bool)
            and self.hindsight_window >= 3
        ):
            raise ValueError(
                "LearnerConfig.hindsight_window must be an integer >= 3 (points per fit), "
                f"got {self.hindsight_window!r}"
            )
        for name in ("batch_size", "buffer_capacity", "updates_per_trigger", "n_step"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ValueError(f"LearnerConfig.{name} must be an integer >= 1, got {value!r}")
        if not (
            isinstance(self.augment_shift, int) and not isinstance(self.augment_shift, bool) and self.augment_shift >= 0
        ):
            raise ValueError(
                f"LearnerConfig.augment_shift must be an integer >= 0 (pixels), got {self.augment_shift!r}"
            )
        if self.batch_size > self.buffer_capacity:
            raise ValueError(
                f"LearnerConfig.batch_size={self.batch_size} exceeds buffer_capacity={self.buffer_capacity}"
            )
        check_choice("LearnerConfig.exploration", self.exploration, Exploration)
        check_choice("LearnerConfig.epsilon_schedule", self.epsilon_schedule, EpsilonSchedule)
        check_choice("LearnerConfig.intrinsic_state", self.intrinsic_state, IntrinsicState)
        check_choice("LearnerConfig.switcher_reward", self.switcher_reward, SwitcherReward)
        check_choice("LearnerConfig.precision", self.precision, Precision)
        check_choice("LearnerConfig.optimizer", self.optimizer, Optimizer)
        if self.optimizer != "rmsprop":  # RMSprop's own constants would be ignored: refuse them by name
            defaults = {field.name: field.default for field in dataclasses.fields(self)}
            for name in ("rms_rho", "rms_eps"):
                if getattr(self, name) != defaults[name]:
                    raise ValueError(
                        f"LearnerConfig.{name}={getattr(self, name)!r} is RMSprop's, but the optimizer is "
                        f"{self.optimizer!r}: leave it at {defaults[name]!r} or choose optimizer 'rmsprop'"
                    )
        if self.n_step > 1 and self.switcher_reward == "extrinsic" and self.switcher_gamma != self.gamma:
            raise ValueError(
                f"LearnerConfig.n_step={self.n_step} with a switcher trained on r_ext needs switcher_gamma == gamma "
                f"(the n-step sum of r_ext is discounted by gamma), got switcher_gamma={self.switcher_gamma} "
                f"and gamma={self.gamma}"
            )
        if not (isinstance(self.threads, int) and self.threads >= 0):
            raise ValueError(f"LearnerConfig.threads must be an integer >= 0, got {self.threads!r}")
        for name in ("background_updates", "double_dqn"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"LearnerConfig.{name} must be True or False, got {getattr(self, name)!r}")
