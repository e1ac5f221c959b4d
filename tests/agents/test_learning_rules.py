"""Algorithm 1's rules against hand-worked values, each pinned so that a plausible wrong learner fails.

Every test's docstring names the wrong version ("mutant") it rejects. The targets use stub
networks whose outputs depend on the action and on the input, so that max vs mean over
actions, x_(k+1) vs x_k, target vs online network and the mode switched to vs the mode
collected in all give different numbers. The intrinsic reward's own tests are in
test_intrinsic.py.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import torch
from torch import Tensor, nn

from marl_switch.agents import LearnerConfig, soft_update, td_target
from marl_switch.agents import switching_dqn as switching_dqn_module
from marl_switch.agents.exploration import epsilon_at, epsilon_greedy, epsilon_linear, epsilon_schedule
from marl_switch.agents.networks import HeadLayout
from marl_switch.agents.replay import Batch, Transition
from marl_switch.agents.switching_dqn import SwitchingDQN
from marl_switch.envs.system import SystemView
from marl_switch.results import read_numeric_rows as read_csv
from marl_switch.train.episode import run_episode
from marl_switch.train.policy import LearnedPolicy
from marl_switch.train.trainer import build_env, build_learner, train
from tests.agents.helpers import layout, learner, transition
from tests.train.helpers import FAST, fast

# -- stub networks ----------------------------------------------------------------------------

SLOPE = np.array([1.0, -2.0, 0.5])
"""Per action: how Q depends on the head's joint angle (the max switches action as it varies)."""
TILT = np.array([0.3, -0.1, 2.0])
"""Per action: how Q depends on the image's mean brightness."""
MODE_SCALE = {"head": 1.0, "hand": -3.0}
"""Distinct, sign-changing scales per mode: the wrong mode's target gives other numbers."""


def analytic_q(scale: float, images: np.ndarray, joints: np.ndarray, head_actions: tuple[int, ...]) -> np.ndarray:
    """q[b, h, a] = scale * (0.1 h - 0.2 a + joints[b, h mod 7] * SLOPE[a] + brightness[b] * TILT[a]),
    -inf past a head's actions: the independent expectation of ``AnalyticQ``."""
    brightness = images.reshape(len(images), -1).mean(axis=1) / 255.0
    heads = np.arange(len(head_actions))
    actions = np.arange(max(head_actions))
    q = scale * (
        0.1 * heads[None, :, None]
        - 0.2 * actions[None, None, :]
        + joints[:, heads % joints.shape[1], None] * SLOPE[None, None, :]
        + brightness[:, None, None] * TILT[None, None, :]
    )
    valid = actions[None, :] < np.array(head_actions)[:, None]
    return np.where(valid[None], q, -np.inf)


class AnalyticQ(nn.Module):
    """A target network stand-in with ``analytic_q``'s outputs (torch), no parameters."""

    def __init__(self, scale: float, head_actions: tuple[int, ...]) -> None:
        super().__init__()
        self.scale, self.head_actions = scale, head_actions

    def forward(self, images: Tensor, joints: Tensor) -> Tensor:
        q = analytic_q(self.scale, images.numpy(), joints.numpy().astype(np.float64), self.head_actions)
        return torch.from_numpy(q.astype(np.float32))


def with_analytic_targets(dqn: SwitchingDQN) -> SwitchingDQN:
    for mode in dqn.modes:
        dqn.target[mode] = AnalyticQ(MODE_SCALE[mode], dqn.layout.head_actions)  # type: ignore[assignment]
    return dqn


def stacked(transitions) -> Batch:
    names = Batch.__dataclass_fields__
    return Batch(**{name: np.stack([np.asarray(getattr(t, name)) for t in transitions]) for name in names})


def mixed_batch(rng: np.random.Generator, heads: int = 8) -> Batch:
    """Five transitions: stayed on head, switched to hand, a terminal one, two more of each."""
    return stacked(
        [
            transition(rng, next_mode=0, reward=0.1, intrinsic=0.2, heads=heads),
            transition(rng, next_mode=1, reward=-0.2, intrinsic=0.7, heads=heads),
            transition(rng, next_mode=1, reward=0.3, intrinsic=0.4, terminated=True, heads=heads),
            transition(rng, next_mode=0, reward=0.05, intrinsic=0.9, heads=heads),
            transition(rng, next_mode=1, reward=0.0, intrinsic=0.1, heads=heads),
        ]
    )


def expected_targets(
    batch: Batch,
    head_actions,
    gamma: float,
    switcher_gamma: float,
    switcher: int | None,
    scales=(MODE_SCALE["head"], MODE_SCALE["hand"]),
):
    """y = r + gamma * (1 - done) * max_a' Q_target[next mode](x_(k+1), a'), by hand in numpy;
    ``scales[m]`` is the stub scale of the target network that mode index m bootstraps from."""
    rows = []
    for i in range(len(batch.reward)):
        q = analytic_q(scales[batch.next_mode[i]], batch.next_image[i : i + 1],
                       batch.next_joints[i : i + 1].astype(np.float64), head_actions)[0]  # fmt: skip
        best = q.max(axis=1)
        row = []
        for h in range(len(head_actions)):
            reward, discount = (batch.intrinsic[i], switcher_gamma) if h == switcher else (batch.reward[i], gamma)
            row.append(reward + (0.0 if batch.terminated[i] else discount * best[h]))
        rows.append(row)
    return torch.tensor(rows, dtype=torch.float32)


# -- the bootstrap target ---------------------------------------------------------------------


def test_td_target_hand_worked():
    """Rejects bootstrapping at a terminal state and a gamma applied to the reward too."""
    rewards = torch.tensor([[0.1, 0.5], [0.2, 0.0]])
    next_values = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    terminated = torch.tensor([False, True])
    y = td_target(rewards, next_values, terminated, gamma=0.9)
    # sample 0: 0.1 + 0.9 * 1 = 1.0, 0.5 + 0.9 * 2 = 2.3; sample 1 is terminal: rewards only
    assert torch.allclose(y, torch.tensor([[1.0, 2.3], [0.2, 0.0]]))


def test_targets_take_the_max_of_the_switched_to_target_network_on_the_next_state():
    """Rejects, each giving other numbers here: the mean over actions instead of the max; x_k
    (image, joints) instead of x_(k+1); the online network instead of the target; the target of
    the mode collected in (always head here) or of one fixed mode instead of the mode switched to;
    bootstrapping at a terminal state."""
    dqn = with_analytic_targets(learner(switcher=False, gamma=0.5))
    batch = mixed_batch(np.random.default_rng(0), heads=7)
    expected = expected_targets(batch, dqn.layout.head_actions, 0.5, 0.0, None)
    y = dqn.targets(batch)
    assert torch.allclose(y, expected, atol=1e-5)
    # the stubs really tell the wrong versions apart on this batch
    q_next = analytic_q(1.0, batch.next_image, batch.next_joints.astype(np.float64), dqn.layout.head_actions)
    q_now = analytic_q(1.0, batch.image, batch.joints.astype(np.float64), dqn.layout.head_actions)
    assert not np.allclose(q_next.max(axis=2), q_next.mean(axis=2))
    assert not np.allclose(q_next.max(axis=2), q_now.max(axis=2))


def test_switcher_head_bootstraps_its_intrinsic_reward_with_its_own_gamma():
    """Rejects: the switcher discounting with the joints' gamma (0.5 here, its own is 0.2); the
    switcher learning from r_ext or the joints from r_int; the switcher's max taken over a
    padded third action."""
    dqn = with_analytic_targets(learner(gamma=0.5, switcher_gamma=0.2))
    batch = mixed_batch(np.random.default_rng(1))
    expected = expected_targets(batch, dqn.layout.head_actions, 0.5, 0.2, 7)
    assert torch.allclose(dqn.targets(batch), expected, atol=1e-5)


def test_truncated_transitions_still_bootstrap():
    """Rejects treating the last step of a time-limited episode like a terminal one (the
    learner side; run_episode's flag is pinned below)."""
    dqn = with_analytic_targets(learner(switcher=False, gamma=0.9))
    batch = stacked([transition(np.random.default_rng(2), next_mode=0, reward=0.0, terminated=False, heads=7)])
    expected = expected_targets(batch, dqn.layout.head_actions, 0.9, 0.0, None)
    assert torch.allclose(dqn.targets(batch), expected, atol=1e-5)
    assert expected.abs().min() > 0.01  # bootstrapped: not the zero reward alone


# -- one update, by hand ----------------------------------------------------------------------


class TableQ(nn.Module):
    """Q(x, a) = theta[h, a] for every input: a network whose gradient is worked out by hand.

    Initialised to theta[h, a] = 0.1 a; actions past a head's count are -inf, as QNetwork's."""

    valid: Tensor

    def __init__(
        self,
        layout: HeadLayout,
        config: object,
        *,
        trunk_autocast: object = None,
        decoder: bool = False,
        reward_head: bool = False,
        to_go_head: bool = False,
    ) -> None:
        super().__init__()
        self.theta = nn.Parameter(0.1 * torch.arange(layout.max_actions, dtype=torch.float32).repeat(layout.n_heads, 1))
        self.register_buffer(
            "valid", torch.tensor([[a < n for a in range(layout.max_actions)] for n in layout.head_actions])
        )

    def forward(self, images: Tensor, joints: Tensor) -> Tensor:
        q = self.theta.unsqueeze(0).expand(len(images), -1, -1)
        return q.masked_fill(~self.valid, float("-inf"))

    def value_copy(self) -> TableQ:
        """As ``QNetwork.value_copy``: a frozen copy for the target (this network is all Q layers)."""
        return copy.deepcopy(self).requires_grad_(False)


def theta(net: nn.Module) -> Tensor:
    assert isinstance(net, TableQ)
    return net.theta.detach()


def test_one_update_loss_and_parameter_change_hand_worked(monkeypatch):
    """Rejects: squared error instead of Huber (sample 1's error 1.8 is past delta = 1); a sum
    instead of the mean over samples and heads; the switcher's loss weight ignored (0.5 here);
    gradients on the wrong action (gather) or on padded actions; another RMSprop rho, learning
    rate or epsilon; the soft update skipped, reversed or with weight 1 - w.

    Two transitions, both staying on head; theta starts at 0.1 a, so max_a' Q = 0.2 (joints)
    and the taken Q-values are 0 (joints, action 0) and 0.1 (switcher, action 1) in sample 0,
    0.2 (joints, action 2) and 0 (switcher, action 0) in sample 1 (terminal). gamma 0.5,
    switcher gamma 0:
      sample 0: y_joint = 0.3 + 0.5 * 0.2 = 0.4, error -0.4, Huber 0.08; y_switch = 0.4, error -0.3,
                Huber 0.045, weighted 0.0225;
      sample 1: y_joint = 2.0, error -1.8, Huber 1.8 - 0.5 = 1.3; y_switch = 0.9, error -0.9,
                Huber 0.405, weighted 0.2025.
      loss = (7 * 0.08 + 0.0225 + 7 * 1.3 + 0.2025) / 16 = 0.6178125.
    Gradients (1/16 of the Huber slope times the weight): joint theta[h, 0] -0.4/16,
    theta[h, 2] -1/16, theta[h, 1] 0; switcher theta[7, 1] -0.5 * 0.3/16, theta[7, 0]
    -0.5 * 0.9/16. One RMSprop step from zero state: v = (1 - rho) g^2, change
    -lr g / (sqrt(v) + eps). Then phi_t <- 0.1 phi + 0.9 phi_t.
    """
    monkeypatch.setattr(switching_dqn_module, "QNetwork", TableQ)
    config = {"gamma": 0.5, "switcher_gamma": 0.0, "switcher_loss_weight": 0.5, "learning_rate": 0.001}
    dqn = learner(**config)
    rng = np.random.default_rng(4)
    first = dataclasses.replace(transition(rng, reward=0.3, intrinsic=0.4), actions=np.array([0] * 7 + [1]))
    second = dataclasses.replace(
        transition(rng, reward=2.0, intrinsic=0.9, terminated=True), actions=np.array([2] * 7 + [0])
    )
    theta_before = theta(dqn.online["head"]).clone()
    target_before = theta(dqn.target["head"]).clone()
    loss = dqn.update("head", stacked([first, second]))
    assert loss == pytest.approx(0.6178125, rel=1e-6)

    gradient = torch.zeros(8, 3)
    gradient[:7, 0], gradient[:7, 2] = -0.4 / 16, -1.0 / 16
    gradient[7, 1], gradient[7, 0] = -0.5 * 0.3 / 16, -0.5 * 0.9 / 16
    rho, lr, eps = dqn.config.rms_rho, dqn.config.learning_rate, dqn.config.rms_eps
    change = -lr * gradient / (torch.sqrt((1 - rho) * gradient**2) + eps)
    theta_after = theta(dqn.online["head"])
    assert torch.allclose(theta_after - theta_before, change, atol=1e-9)
    assert torch.equal(theta_after[:7, 1], theta_before[:7, 1]) and torch.equal(theta_after[7, 2], theta_before[7, 2])
    assert torch.allclose(theta(dqn.target["head"]), 0.1 * theta_after + 0.9 * target_before, atol=1e-9)
    assert torch.equal(theta(dqn.online["hand"]), theta_before)  # the other mode is untouched
    assert torch.equal(theta(dqn.target["hand"]), target_before)


def test_soft_update_moves_the_target_a_tenth_of_the_way():
    """Rejects the reversed direction (the online network pulled to the target) and weight 1 - w."""
    online, target = torch.nn.Linear(3, 2), torch.nn.Linear(3, 2)
    before = [p.detach().clone() for p in target.parameters()]
    online_before = [p.detach().clone() for p in online.parameters()]
    soft_update(target, online, 0.1)
    for new, old, source in zip(target.parameters(), before, online.parameters(), strict=True):
        assert torch.allclose(new, 0.1 * source + 0.9 * old)
    assert all(torch.equal(a, b) for a, b in zip(online.parameters(), online_before, strict=True))


# -- when updates happen ----------------------------------------------------------------------


def test_a_mode_is_updated_each_time_its_buffer_grows_by_d(monkeypatch):
    """Rejects: updating every step once a buffer holds D; counting transitions over both modes
    together; updating the mode whose buffer did not grow; the off-by-one of '<=' (first update
    at D + 1)."""
    dqn = learner(batch_size=4, buffer_capacity=64)
    calls: list[tuple[str, int, tuple[int, int]]] = []

    def update(mode: str, batch: Batch) -> float:
        calls.append((mode, len(batch.reward), (dqn.buffers["head"].added, dqn.buffers["hand"].added)))
        return 0.0

    monkeypatch.setattr(dqn, "update", update)
    rng = np.random.default_rng(5)
    losses = []
    for step in range(10):
        losses.append(dqn.store("head", transition(rng)))
        if step % 3 == 0:
            losses.append(dqn.store("hand", transition(rng)))
    # head grows to 1..10 (updates at its 4th and 8th), hand at steps 0, 3, 6, 9 (update at its 4th)
    assert calls == [("head", 4, (4, 1)), ("head", 4, (8, 3)), ("hand", 4, (10, 4))]
    assert sum(loss is not None for loss in losses) == 3


# -- what run_episode stores --------------------------------------------------------------------


def recorded_episode(config, monkeypatch, *, env_seed: int = 11):
    """Play one exploring training episode, recording every store() call and every camera."""
    env = build_env(config)
    dqn = build_learner(config, env)
    assert dqn is not None
    stored: list[tuple[str, Transition]] = []

    # no learning, so the networks stay fixed; copies, as env observations may share memory
    def store(mode: str, t: Transition, **_: object) -> None:
        stored.append(
            (
                mode,
                dataclasses.replace(
                    t,
                    image=np.array(t.image),
                    joints=np.array(t.joints),
                    actions=np.array(t.actions),
                    next_image=np.array(t.next_image),
                    next_joints=np.array(t.next_joints),
                ),
            )
        )

    monkeypatch.setattr(dqn, "store", store)
    cameras: list[str] = []
    real_step = env.step

    def step(actions):
        result = real_step(actions)
        cameras.append(result[4][env.possible_agents[0]]["camera"])
        return result

    monkeypatch.setattr(env, "step", step)
    observation_cameras = []
    real_reset = env.reset

    def reset(**kwargs):
        observations, infos = real_reset(**kwargs)
        observation_cameras.append(infos[env.possible_agents[0]]["camera"])
        return observations, infos

    monkeypatch.setattr(env, "reset", reset)
    policy = LearnedPolicy(dqn, config.network_modes)
    metrics = run_episode(SystemView(env), policy, episode=0, env_seed=env_seed, epsilon=1.0, learn=True, total_steps=0)
    env.close()
    return dqn, stored, observation_cameras + cameras, metrics


def test_run_episode_stores_in_the_collecting_modes_buffer_with_the_mode_switched_to(monkeypatch):
    """Rejects storing in the buffer of the mode switched to, and next_mode set to the mode
    collected in; the episode switches cameras, so both give other sequences."""
    dqn, stored, cameras, metrics = recorded_episode(FAST, monkeypatch)
    assert len(stored) == metrics.steps == FAST.env.max_cycles
    assert [mode for mode, _ in stored] == cameras[:-1]
    assert [dqn.modes[t.next_mode] for _, t in stored] == cameras[1:]
    assert metrics.switches > 0 and cameras[:-1] != cameras[1:]
    assert sum(t.reward for _, t in stored) == pytest.approx(metrics.return_ext)


def test_run_episode_marks_success_terminated_and_the_time_limit_not(monkeypatch):
    """Rejects storing truncation (the time limit) as terminated, and not marking success."""
    _, stored, _, metrics = recorded_episode(FAST, monkeypatch)
    assert not metrics.success and len(stored) == FAST.env.max_cycles
    assert not any(t.terminated for _, t in stored)
    easy = fast(env=dataclasses.replace(FAST.env, success_radius=0.99))  # any first step succeeds
    _, stored, _, metrics = recorded_episode(easy, monkeypatch)
    assert metrics.success and [t.terminated for _, t in stored] == [True]


@pytest.mark.parametrize("state", ["next", "current"])
def test_run_episode_takes_r_int_from_the_configured_network_and_state(monkeypatch, state):
    """Rejects, for ``intrinsic_state="next"``: r_int from x_k, or from the acting mode's network
    on x_(k+1) (not the mode switched to); for ``"current"``: r_int from x_(k+1)."""
    # untrained Q-values differ by 0.1-0.5 between actions: T = 0.1 keeps r_int off its bounds
    config = fast(learner=dataclasses.replace(FAST.learner, intrinsic_state=state, intrinsic_temperature=0.1))
    dqn, stored, _, _ = recorded_episode(config, monkeypatch)

    def r_int(mode: str, image, joints) -> float:
        return float(dqn.intrinsic(dqn.q_values(mode, image, joints)))

    candidates = [
        {
            "next": r_int(dqn.modes[t.next_mode], t.next_image, t.next_joints),
            "current": r_int(mode, t.image, t.joints),
            "acting network, next state": r_int(mode, t.next_image, t.next_joints),
        }
        for mode, t in stored
    ]
    for k, ((_, t), values) in enumerate(zip(stored, candidates, strict=True)):
        assert t.intrinsic == pytest.approx(values[state], abs=1e-9), f"step {k}"
    for wrong in set(candidates[0]) - {state}:  # each wrong version gives other numbers here
        assert max(abs(t.intrinsic - values[wrong]) for (_, t), values in zip(stored, candidates, strict=True)) > 1e-3


# -- exploration ------------------------------------------------------------------------------


def test_epsilon_decays_exponentially_per_episode_to_its_floor():
    """Rejects decay^(e + 1) (epsilon_0 must be the start), a missing floor, a linear decay."""
    assert epsilon_at(0, 0.1, 0.99, 0.01) == 0.1
    assert epsilon_at(10, 0.1, 0.99, 0.01) == pytest.approx(0.1 * 0.99**10)
    assert epsilon_at(1000, 0.1, 0.99, 0.01) == 0.01
    with pytest.raises(ValueError, match="episode must be >= 0"):
        epsilon_at(-1, 0.1, 0.99, 0.01)


def test_budget_schedule_decays_linearly_over_a_fraction_of_the_run():
    """Rejects decaying over the whole run instead of the fraction, a missing floor, and the
    schedule field being ignored (the exponential one used anyway)."""
    assert epsilon_linear(0, 1.0, 0.01, 300) == 1.0
    assert epsilon_linear(150, 1.0, 0.01, 300) == pytest.approx(0.505)
    assert epsilon_linear(300, 1.0, 0.01, 300) == pytest.approx(0.01)
    assert epsilon_linear(599, 1.0, 0.01, 300) == pytest.approx(0.01)
    budget = LearnerConfig(epsilon_schedule="budget", epsilon_start=1.0, epsilon_min=0.01, epsilon_decay_fraction=0.5)
    assert epsilon_schedule(budget, 150, 600) == pytest.approx(0.505)
    assert epsilon_schedule(budget, 150, 1200) == pytest.approx(1.0 - 0.99 * 150 / 600)
    assert epsilon_schedule(LearnerConfig(), 10, 600) == pytest.approx(0.1 * 0.99**10)
    with pytest.raises(ValueError, match="decay_episodes must be > 0"):
        epsilon_linear(0, 1.0, 0.01, 0)


def test_the_trainer_explores_with_the_scheduled_epsilon_of_each_episode(tmp_path):
    """Rejects the trainer passing episode + 1, the run's total as 'episode', or ignoring the
    schedule field."""
    learner_config = dataclasses.replace(
        FAST.learner, epsilon_schedule="budget", epsilon_start=0.9, epsilon_min=0.1, epsilon_decay_fraction=0.5
    )
    rows = train(fast(learner=learner_config), tmp_path, progress=False).rows
    assert [row["epsilon"] for row in rows] == pytest.approx([0.9, 0.5, 0.1, 0.1])  # decays over 2 of 4 episodes
    assert [row["epsilon"] for row in read_csv(tmp_path / "metrics.csv")] == pytest.approx([0.9, 0.5, 0.1, 0.1])


def test_epsilon_greedy_joint_and_per_agent():
    """Rejects per-agent coins under ``joint`` (Algorithm 1's one random system action), random
    switcher actions past its 2, and non-uniform random actions."""
    greedy = np.array([2, 2, 2, 2, 2, 2, 2, 1])
    sizes = (3,) * 7 + (2,)
    rng = np.random.default_rng(0)
    assert np.array_equal(epsilon_greedy(greedy, sizes, 0.0, rng, joint=True), greedy)
    draws = np.array([epsilon_greedy(greedy, sizes, 1.0, rng, joint=True) for _ in range(3000)])
    assert np.all(draws[:, 7] < 2)
    np.testing.assert_allclose(np.bincount(draws[:, 0], minlength=3) / 3000, [1 / 3] * 3, atol=0.04)
    joint = np.array([epsilon_greedy(greedy, sizes, 0.5, rng, joint=True) for _ in range(3000)])
    per_agent = np.array([epsilon_greedy(greedy, sizes, 0.5, rng, joint=False) for _ in range(3000)])
    all_greedy_joint = np.mean(np.all(joint == greedy, axis=1))
    all_greedy_per_agent = np.mean(np.all(per_agent == greedy, axis=1))
    # joint coin: greedy half the time (+ random draws that happen to match); per agent: rarely all greedy
    assert all_greedy_joint > 0.45
    assert all_greedy_per_agent < 0.1


def test_acting_is_the_argmax_of_each_head_over_its_valid_actions():
    """Rejects an argmax over the switcher's padded third action (finite here, so only the
    learner's own mask keeps it out) or over all heads at once."""
    dqn = learner()
    q = np.array([[0.0, 1.0, 0.5]] * 3 + [[2.0, 0.0, -1.0]] * 4 + [[0.1, 0.9, 5.0]], dtype=np.float32)
    assert dqn.act(q, epsilon=0.0).tolist() == [1, 1, 1, 0, 0, 0, 0, 1]
    assert layout().head_actions[-1] == 2


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"gamma": 1.0}, r"gamma must be in \[0, 1\)"),
        ({"batch_size": 0}, "batch_size must be an integer >= 1"),
        ({"batch_size": 64, "buffer_capacity": 32}, "batch_size=64 exceeds buffer_capacity=32"),
        ({"epsilon_min": 0.5}, "epsilon_min must be in"),
        ({"exploration": "boltzmann"}, "exploration must be one of"),
        ({"intrinsic_state": "past"}, "intrinsic_state must be one of"),
        ({"epsilon_schedule": "cosine"}, "epsilon_schedule must be one of"),
        ({"epsilon_decay_fraction": 0.0}, r"epsilon_decay_fraction must be in \(0, 1\]"),
    ],
)
def test_bad_learner_config_is_refused(fields, message):
    with pytest.raises(ValueError, match=message):
        LearnerConfig(**fields)


def test_an_extrinsic_switcher_bootstraps_r_ext_with_its_own_gamma():
    """``switcher_reward="extrinsic"`` (the extrinsic-switch control): the switcher head's target is
    r_ext + switcher_gamma * max Q_target, the joints' unchanged. Rejects the switcher still on
    r_int (the batch's r_int and r_ext differ in every row) and the joints' gamma for it."""
    dqn = with_analytic_targets(learner(gamma=0.5, switcher_gamma=0.2, switcher_reward="extrinsic"))
    batch = mixed_batch(np.random.default_rng(1))
    on_ext = dataclasses.replace(batch, intrinsic=batch.reward.copy())  # the expectation with r_int := r_ext
    expected = expected_targets(on_ext, dqn.layout.head_actions, 0.5, 0.2, 7)
    y = dqn.targets(batch)
    assert torch.allclose(y, expected, atol=1e-5)
    assert not torch.allclose(y, expected_targets(batch, dqn.layout.head_actions, 0.5, 0.2, 7), atol=1e-3)
    # hand-worked, sample 0 of the batch: r_ext 0.1, switched to mode 0 (scale 1), not terminal
    q = analytic_q(MODE_SCALE["head"], batch.next_image[:1], batch.next_joints[:1].astype(np.float64), (3,) * 7 + (2,))
    assert float(y[0, 7]) == pytest.approx(0.1 + 0.2 * q[0, 7].max(), abs=1e-5)


def test_switcher_reward_is_validated():
    with pytest.raises(ValueError, match=r"switcher_reward.*'novelty'"):
        LearnerConfig(switcher_reward="novelty")  # type: ignore[arg-type]
