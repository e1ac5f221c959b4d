"""Camera faults: the process's statistics, what each kind does to the image, and that faults
never touch the world, the actions' effect, determinism or the saved state."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.domain import DomainConfig
from marl_switch.envs.faults import FAULT_KINDS, CameraFaultProcesses, CameraFaults, FaultConfig

ALWAYS = math.inf
"""mean_outage: never recovers (failed from reset on)."""


def faults(**cameras: CameraFaults) -> FaultConfig:
    return FaultConfig(**cameras)  # type: ignore[arg-type]  # head= and hand= only


def plan(env, steps: int, seed: int) -> list[dict[str, int]]:
    rng = np.random.default_rng(seed)
    return [
        {agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.possible_agents}
        for _ in range(steps)
    ]


def run(env, seed: int, actions: list[dict[str, int]]) -> list[tuple[Any, ...]]:
    """(observations, rewards, terminations, truncations, infos) of reset and each step until the end."""
    observations, infos = env.reset(seed=seed)
    steps: list[tuple[Any, ...]] = [(observations, {}, {}, {}, infos)]
    for action in actions:
        if not env.agents:
            break
        steps.append(env.step(action))
    return steps


def image(step: tuple[Any, ...]) -> np.ndarray:
    return np.asarray(step[0]["joint_0"]["image"])[..., 0]


def info(step: tuple[Any, ...]) -> dict[str, Any]:
    found: dict[str, Any] = step[4]["joint_0"]
    return found


def count_renders(env, monkeypatch) -> list[str]:
    """The cameras ``env`` renders from now on, one entry per render, in order."""
    calls: list[str] = []
    capture = env._world.capture

    def counted(name: str, **kw: Any) -> Any:
        calls.append(name)
        return capture(name, **kw)

    monkeypatch.setattr(env._world, "capture", counted)
    return calls


# -- the config ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"kind": "glare"}, "CameraFaults.kind"),
        ({"kind": "blackout", "mean_steps_between": 0.5}, "mean_steps_between"),
        ({"kind": "blackout", "mean_steps_between": math.inf}, "mean_steps_between"),
        ({"kind": "freeze", "mean_outage": 0}, "mean_outage"),
        ({"kind": "noise"}, "noise_level"),
        ({"kind": "noise", "noise_level": 300}, "noise_level"),
        ({"kind": "freeze", "noise_level": 10}, "noise_level"),
    ],
)
def test_bad_fault_values_are_refused_by_name(kwargs, named):
    with pytest.raises(ValueError, match=named):
        CameraFaults(**kwargs)


def test_a_fault_config_must_hold_camera_faults():
    with pytest.raises(TypeError, match=r"FaultConfig\.head"):
        FaultConfig(head="blackout")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"SawyerSwitchConfig\.faults"):
        SawyerSwitchConfig(faults={"head": "blackout"})  # type: ignore[arg-type]


# -- the process -------------------------------------------------------------------------------
def test_the_chain_fails_and_recovers_at_its_rates():
    """Over many steps: the share of failed steps is between / (between + outage), and outages
    last mean_outage steps on average (geometric), as the two-state chain's own algebra says."""
    config = FaultConfig(head=CameraFaults(kind="blackout", mean_steps_between=12, mean_outage=4))
    process = CameraFaultProcesses(config)
    process.reset(seed=3)
    states = []
    for _ in range(40_000):
        process.step()
        states.append(process.kind_now("head") == "blackout")
        assert process.kind_now("hand") == "none"
    failed = np.array(states)
    assert failed.mean() == pytest.approx(4 / 16, abs=0.015)
    starts = np.flatnonzero(np.diff(failed.astype(int)) == 1) + 1
    ends = np.flatnonzero(np.diff(failed.astype(int)) == -1) + 1
    lengths = ends[ends > starts[0]][: len(starts) - 1] - starts[: len(starts) - 1]
    assert lengths.mean() == pytest.approx(4.0, rel=0.06)


def test_an_episode_starts_in_the_stationary_distribution():
    config = FaultConfig(hand=CameraFaults(kind="freeze", mean_steps_between=6, mean_outage=2))
    process = CameraFaultProcesses(config)
    failed = []
    for seed in range(4000):
        process.reset(seed=seed)
        failed.append(process.kind_now("hand") == "freeze")
    assert np.mean(failed) == pytest.approx(2 / 8, abs=0.025)


# -- what each kind delivers, against a twin env without faults --------------------------------
@pytest.fixture
def twins(make_env):
    """An env with ``faults`` and one without, on the same seed and actions."""

    def pair(faults: FaultConfig, **overrides: Any):
        return make_env(faults=faults, **overrides), make_env(**overrides)

    return pair


def test_faults_never_touch_the_world_rewards_or_other_draws(twins):
    """Same seed and actions: the same joints, cube, distances, rewards and ends with faults on
    as off, image noise of the domain included (the faults draw from their own streams)."""
    config = faults(
        head=CameraFaults(kind="blackout", mean_steps_between=4, mean_outage=3),
        hand=CameraFaults(kind="noise", mean_steps_between=3, mean_outage=3, noise_level=50),
    )
    faulty, clean = twins(config, domain=DomainConfig(image_noise=3.0), max_cycles=30)
    actions = plan(clean, 30, seed=1)
    with_faults, without = run(faulty, 5, actions), run(clean, 5, actions)
    assert len(with_faults) == len(without)
    kinds = set()
    for a, b in zip(with_faults, without, strict=True):
        assert data_equivalence(a[1:4], b[1:4])
        for key in ("distance", "end_effector", "cube", "camera", "cube_visible", "is_success", "step"):
            assert data_equivalence(info(a)[key], info(b)[key]), key
        assert np.array_equal(a[0]["joint_0"]["joints"], b[0]["joint_0"]["joints"])
        kinds.add(info(a)["camera_fault"][info(a)["camera"]])
        if info(a)["camera_fault"][info(a)["camera"]] == "none":  # a working camera shows the true image
            assert np.array_equal(image(a), image(b))
    assert kinds == {"none", "blackout", "noise"}  # the episode met both faults on the observed camera


def test_a_blackout_delivers_a_constant_image_and_renders_nothing(twins, monkeypatch):
    faulty, clean = twins(faults(head=CameraFaults(kind="blackout", mean_outage=ALWAYS)), max_cycles=10)
    calls = count_renders(faulty, monkeypatch)
    actions = [{**a, "switcher": 1} for a in plan(clean, 10, seed=2)]  # keep the head camera
    for step, twin in zip(run(faulty, 0, actions), run(clean, 0, actions), strict=True):
        assert not image(step).any()
        assert info(step)["camera_fault"] == {"head": "blackout", "hand": "none"}
        assert info(step)["cube_pixels"]["head"] == 0 and info(step)["cube_rendered"]["head"] is False
        assert info(step)["cube_visible"]["head"] == info(twin)["cube_visible"]["head"]  # the truth, by ray test
    assert calls == []  # the observed camera is blacked out: not one render


def test_a_freeze_repeats_the_frame_of_the_step_it_began(twins):
    faulty, clean = twins(faults(hand=CameraFaults(kind="freeze", mean_outage=ALWAYS)), cameras="hand", max_cycles=12)
    actions = plan(clean, 12, seed=3)
    frozen, moving = run(faulty, 1, actions), run(clean, 1, actions)
    first = image(moving[0])
    assert any(not np.array_equal(image(step), first) for step in moving[1:])  # the true view changes
    for step in frozen:
        assert np.array_equal(image(step), first)
        assert info(step)["cube_pixels"]["hand"] == info(moving[0])["cube_pixels"]["hand"]
        assert np.array_equal(info(step)["cube_centroid"]["hand"], info(moving[0])["cube_centroid"]["hand"])


def test_a_freeze_that_began_unobserved_repeats_that_steps_frame(make_env):
    """A freeze starting while the other camera is observed freezes on the frame of that step:
    the env renders the camera once, at the onset, and not while it stays frozen."""
    config = faults(hand=CameraFaults(kind="freeze", mean_steps_between=3, mean_outage=6))
    env = make_env(faults=config, max_cycles=20)
    keep = {agent: 1 for agent in env.possible_agents}  # the arm still, the head camera kept
    for seed in range(50):  # the first seeded episode whose wrist camera freezes after reset, for 3 steps
        _, infos = env.reset(seed=seed)
        if infos["joint_0"]["camera_fault"]["hand"] != "none":
            continue
        kinds: list[str] = []
        while len(kinds) < 6:
            *_, infos = env.step(keep)
            kinds.append(infos["joint_0"]["camera_fault"]["hand"])
            if kinds[-3:] == ["none", "freeze", "freeze"]:
                break
        else:
            continue
        break
    else:
        pytest.fail("no seed in 50 froze the wrist camera after reset for 2 steps")
    assert not infos["joint_0"]["cube_rendered"]["hand"]  # frozen: not rendered again
    held = env._faults.frozen("hand").gray
    observations, _, _, _, infos = env.step({**keep, "switcher": 2})  # look through the wrist camera now
    if infos["joint_0"]["camera_fault"]["hand"] == "freeze":
        assert np.array_equal(np.asarray(observations["joint_0"]["image"])[..., 0], held)
        assert not infos["joint_0"]["cube_rendered"]["hand"]


def test_the_onset_frame_is_rendered_for_an_unobserved_camera(make_env, monkeypatch):
    config = faults(hand=CameraFaults(kind="freeze", mean_steps_between=2, mean_outage=4))
    env = make_env(faults=config, max_cycles=30)
    keep = {agent: 1 for agent in env.possible_agents}
    env.reset(seed=1)
    calls = count_renders(env, monkeypatch)
    previous = env._faults.kind_now("hand")
    onsets = 0
    for _ in range(29):
        calls.clear()
        *_, infos = env.step(keep)
        now = infos["joint_0"]["camera_fault"]["hand"]
        onset = now == "freeze" and previous == "none"
        assert calls == (["head", "hand"] if onset else ["head"])
        assert infos["joint_0"]["cube_rendered"]["hand"] == onset
        onsets += onset
        previous = now
    assert onsets >= 2


def test_noise_of_the_given_level_on_the_true_image(twins):
    level = 20.0
    faulty, clean = twins(
        faults(head=CameraFaults(kind="noise", noise_level=level, mean_outage=ALWAYS)), cameras="head", max_cycles=8
    )
    actions = plan(clean, 8, seed=4)
    residuals = []
    for step, twin in zip(run(faulty, 2, actions), run(clean, 2, actions), strict=True):
        truth = image(twin).astype(float)
        inside = (truth > 3 * level) & (truth < 255 - 3 * level)  # where clipping cannot bite
        residuals.append((image(step).astype(float) - truth)[inside])
        assert info(step)["cube_pixels"] == info(twin)["cube_pixels"]  # the detector sees the true frame
    residual = np.concatenate(residuals)
    assert abs(residual.mean()) < 0.5 and residual.std() == pytest.approx(level, rel=0.05)


def test_both_mode_faults_each_channel_on_its_own(make_env):
    env = make_env(cameras="both", faults=faults(hand=CameraFaults(kind="blackout", mean_outage=ALWAYS)))
    observations, infos = env.reset(seed=0)
    frame = np.asarray(observations["joint_0"]["image"])
    assert frame[..., 0].std() > 5 and not frame[..., 1].any()
    assert infos["joint_0"]["camera_fault"] == {"head": "none", "hand": "blackout"}


# -- the fault sequence, determinism, saved state, numeric infos ---------------------------------
MIXED = faults(
    head=CameraFaults(kind="freeze", mean_steps_between=5, mean_outage=3),
    hand=CameraFaults(kind="noise", mean_steps_between=4, mean_outage=2, noise_level=40),
)


def fault_sequence(steps: list[tuple[Any, ...]]) -> list[dict[str, str]]:
    return [info(step)["camera_fault"] for step in steps]


def test_the_fault_sequence_depends_on_the_seed_alone(make_env):
    env = make_env(faults=MIXED, max_cycles=200, success_radius=0.001)
    first = fault_sequence(run(env, 7, plan(env, 60, seed=0)))
    other_actions = fault_sequence(run(env, 7, plan(env, 60, seed=1)))
    other_seed = fault_sequence(run(env, 8, plan(env, 60, seed=0)))
    assert first == other_actions and first != other_seed
    assert {kind for step in first for kind in step.values()} == {"none", "freeze", "noise"}


def test_same_seed_and_actions_give_the_same_episodes_bit_for_bit(make_env):
    one, two = make_env(faults=MIXED, max_cycles=40), make_env(faults=MIXED, max_cycles=40)
    actions = plan(one, 40, seed=5)
    for seed in (0, 1):
        assert data_equivalence(run(one, seed, actions), run(two, seed, actions))


@pytest.mark.parametrize("how", ["restore", "deepcopy"])
def test_saved_state_replays_faults_mid_outage(make_env, how):
    env = make_env(faults=MIXED, max_cycles=60, frame_stack=2)
    actions = plan(env, 40, seed=6)
    env.reset(seed=11)
    for action in actions[:15]:
        env.step(action)
    state = env.save_state()
    copied = copy.deepcopy(env)
    first = [env.step(action) for action in actions[15:]]
    if how == "restore":
        env.restore_state(state)
        again = [env.step(action) for action in actions[15:]]
    else:
        again = [copied.step(action) for action in actions[15:]]
        copied.close()
    assert data_equivalence(first, again)
    assert {kind for step in first for kind in step[4]["joint_0"]["camera_fault"].values()} >= {"freeze"}


def test_numeric_infos_hold_fault_codes(make_env):
    env = make_env(faults=faults(head=CameraFaults(kind="freeze", mean_outage=ALWAYS)), info_format="numeric")
    _, infos = env.reset(seed=0)
    assert infos["joint_0"]["camera_fault_head"] == FAULT_KINDS.index("freeze")
    assert infos["joint_0"]["camera_fault_hand"] == FAULT_KINDS.index("none") == 0


def test_a_presets_overrides_build_the_preset():
    from marl_switch.envs.presets import preset_overrides, task_preset

    overrides = preset_overrides("faults")
    assert set(overrides) == {"cube", "faults"}
    env = sawyer_switch_v0.parallel_env(**overrides)
    assert env.config == task_preset("faults")
    env.close()
    assert preset_overrides("default") == {}


def test_the_schedule_from_the_seed_alone_is_what_the_env_meets(make_env):
    from marl_switch.envs.faults import fault_schedule

    env = make_env(faults=MIXED, max_cycles=30, success_radius=0.001)
    steps = run(env, 21, plan(env, 30, seed=2))
    schedule = fault_schedule(MIXED, 21, len(steps) - 1)
    for k, step in enumerate(steps):
        assert info(step)["camera_fault"] == {name: schedule[name][k] for name in ("head", "hand")}


def test_the_rendered_frame_shows_each_cameras_fault_and_changes_no_episode(make_env):
    dead = faults(head=CameraFaults(kind="blackout", mean_outage=ALWAYS))
    filmed, plain = make_env(faults=dead, render_mode="rgb_array", max_cycles=6), make_env(faults=dead, max_cycles=6)
    actions = plan(plain, 6, seed=0)
    observations, _ = filmed.reset(seed=3)
    frames = []
    steps = [(observations,)]
    for action in actions:
        frames.append(filmed.render())
        steps.append(filmed.step(action))
    assert data_equivalence([s[0] for s in steps], [s[0] for s in run(plain, 3, actions)])
    half = frames[0].shape[0] // 2  # the camera column: head on top, wrist below, each half the height
    inner = slice(half // 8, half - half // 8)  # inside the border
    head = frames[0][inner, -half:][:, inner]
    hand = frames[0][half:][inner, -half:][:, inner]
    assert not head.any() and hand.mean() > 100  # the blacked-out head camera is black, the wrist sees the table
