"""The training loop: files, determinism, exact resume, safe checkpoints, the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch

from marl_switch import cli
from marl_switch.results import read_numeric_rows as read_csv
from marl_switch.train import config_io, evaluate, train
from marl_switch.train import trainer as trainer_module
from marl_switch.train.checkpoint import CheckpointError, CheckpointWriter, load_checkpoint, save_checkpoint
from marl_switch.train.closed_loop import VERDICTS
from marl_switch.train.metrics import metrics_columns
from marl_switch.train.trainer import CHECKPOINT
from tests.train.helpers import FAST, fast


def test_a_run_writes_config_metrics_checkpoint_and_plot(tmp_path):
    result = train(FAST, tmp_path, progress=False)
    assert json.loads((tmp_path / "config.json").read_text())["seed"] == FAST.seed
    rows = read_csv(tmp_path / "metrics.csv")
    assert len(rows) == FAST.episodes and list(rows[0]) == list(metrics_columns(FAST.envs))
    assert [row["episode"] for row in rows] == [0, 1, 2, 3]
    assert all(row["steps"] == FAST.env.max_cycles or row["success"] for row in rows)
    buffers = load_checkpoint(tmp_path / CHECKPOINT)["policy"]["buffers"]
    assert sum(buffer["added"] for buffer in buffers.values()) == sum(row["steps"] for row in rows)
    expected_updates = sum(buffer["added"] // FAST.learner.batch_size for buffer in buffers.values())
    assert sum(row["updates"] for row in rows) == expected_updates  # one update per D new transitions per mode
    assert result.plot.stat().st_size > 10_000
    assert (tmp_path / CHECKPOINT).is_file()
    assert not list(tmp_path.rglob("*.tmp"))  # atomic writes leave no temporary files


def test_same_seed_and_config_give_the_same_metrics_file(tmp_path):
    train(FAST, tmp_path / "a", progress=False)
    train(FAST, tmp_path / "b", progress=False)
    assert (tmp_path / "a" / "metrics.csv").read_bytes() == (tmp_path / "b" / "metrics.csv").read_bytes()
    other = train(fast(seed=4), tmp_path / "c", progress=False)
    assert other.rows != read_csv(tmp_path / "a" / "metrics.csv")


@pytest.mark.parametrize(
    ("agent", "envs", "first_part"),
    [
        *[(agent, 1, 3) for agent in ("switching", "head", "both", "blind", "random")],
        *[("switching", 3, 4), ("random", 3, 4), ("head", 2, 2)],
    ],
)
def test_resume_continues_exactly_where_it_stopped(tmp_path, agent, envs, first_part):
    """With one env a run stopped anywhere continues exactly; with several, where it stopped at a
    checkpoint of the longer run (a multiple of checkpoint_every): its envs had no episode in flight."""
    config = fast(variant=agent, episodes=6, checkpoint_every=2, envs=envs)
    train(config, tmp_path / "whole", progress=False)
    first = fast(variant=agent, episodes=first_part, checkpoint_every=2, envs=envs)
    train(first, tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()


@pytest.mark.parametrize("envs", [1, 3])
def test_an_interrupted_run_resumes_from_its_last_checkpoint(tmp_path, monkeypatch, envs):
    config = fast(episodes=5, checkpoint_every=2, envs=envs)
    train(config, tmp_path / "whole", progress=False)
    real = trainer_module.run_episodes
    ended = {"n": 0}

    def crash_in_episode_four(*args, **kwargs):
        for metrics in real(*args, **kwargs):
            ended["n"] += 1
            if ended["n"] == 4:
                raise KeyboardInterrupt
            yield metrics

    monkeypatch.setattr(trainer_module, "run_episodes", crash_in_episode_four)
    with pytest.raises(KeyboardInterrupt):
        train(config, tmp_path / "split", progress=False)
    assert len(read_csv(tmp_path / "split" / "metrics.csv")) == 3  # rows are flushed as they come
    monkeypatch.setattr(trainer_module, "run_episodes", real)
    train(config, tmp_path / "split", resume=True, progress=False)  # back to the checkpoint at episode 2
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()


def test_checkpoints_are_loaded_safely_and_refused_clearly(tmp_path):
    train(FAST, tmp_path / "run", progress=False)
    path = tmp_path / "run" / CHECKPOINT
    payload = load_checkpoint(path)
    assert payload["episode"] == FAST.episodes
    assert set(payload["policy"]["online"]) == {"head", "hand"}
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="is corrupt or not a torch checkpoint"):
        load_checkpoint(corrupt)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(CheckpointError, match="is not a marl-switch checkpoint"):
        load_checkpoint(foreign)
    with pytest.raises(CheckpointError, match="no checkpoint at"):
        load_checkpoint(tmp_path / "missing.pt")
    future = tmp_path / "future.pt"
    save_checkpoint(future, {})
    data = torch.load(future, weights_only=True)
    data["version"] = 99
    torch.save(data, future)
    with pytest.raises(CheckpointError, match="format version 99"):
        load_checkpoint(future)


def test_resume_refuses_a_different_config_and_fresh_runs_refuse_an_old_folder(tmp_path):
    train(FAST, tmp_path, progress=False)
    with pytest.raises(CheckpointError, match=r"different config: learner.gamma: checkpoint 0.9 vs now 0.5"):
        train(fast(learner=FAST.learner.__class__(batch_size=8, buffer_capacity=64, gamma=0.5)), tmp_path, resume=True)
    with pytest.raises(CheckpointError, match="already holds a run; pass --resume"):
        train(FAST, tmp_path, progress=False)


def test_init_from_starts_with_saved_weights_but_fresh_buffers(tmp_path):
    train(FAST, tmp_path / "source", progress=False)
    source = load_checkpoint(tmp_path / "source" / CHECKPOINT)["policy"]
    train(fast(episodes=1, seed=9), tmp_path / "tuned", init_from=tmp_path / "source" / CHECKPOINT, progress=False)
    tuned_rows = read_csv(tmp_path / "tuned" / "metrics.csv")
    assert tuned_rows[0]["total_steps"] == tuned_rows[0]["steps"]  # counters restart
    tuned = load_checkpoint(tmp_path / "tuned" / CHECKPOINT)["policy"]
    assert tuned["buffers"]["head"]["size"] + tuned["buffers"]["hand"]["size"] == tuned_rows[0]["steps"]
    fresh = trainer_module.build_learner(fast(seed=9), trainer_module.build_env(fast(seed=9)))
    assert fresh is not None
    for mode in ("head", "hand"):
        same = all(torch.equal(source["online"][mode][k], tuned["online"][mode][k]) for k in source["online"][mode])
        updated = tuned["buffers"][mode]["added"] >= FAST.learner.batch_size
        assert same != updated  # loaded weights: unchanged unless this mode was updated since
        fresh_weights = fresh.online[mode].state_dict()
        assert not all(torch.equal(fresh_weights[k], tuned["online"][mode][k]) for k in fresh_weights)


def test_evaluate_is_greedy_and_on_held_out_episodes(tmp_path):
    train(FAST, tmp_path, progress=False)
    first = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False)
    second = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False)
    assert first.rows == second.rows  # no exploration noise
    assert all(row["epsilon"] == 0.0 and row["updates"] == 0 for row in first.rows)
    trained_seeds = {row["env_seed"] for row in read_csv(tmp_path / "metrics.csv")}
    assert not trained_seeds & {row["env_seed"] for row in first.rows}
    assert first.mean_return == pytest.approx(sum(r["return_ext"] for r in first.rows) / 2)


def test_evaluate_can_explore_as_training_does(tmp_path, capsys):
    """``epsilon`` > 0 plays the held-out episodes with the learner's exploration: every row records
    it, the episodes differ from the greedy ones (epsilon 1: random actions), and the same call gives
    the same rows (the exploration is seeded). Bad values are refused by name, in the API and the CLI."""
    train(FAST, tmp_path, progress=False)
    greedy = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False, closed_loop=False)
    explored = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False, closed_loop=False, epsilon=1.0)
    again = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False, closed_loop=False, epsilon=1.0)
    assert all(row["epsilon"] == 1.0 for row in explored.rows) and explored.rows == again.rows
    assert [row["env_seed"] for row in explored.rows] == [row["env_seed"] for row in greedy.rows]
    assert [row["return_ext"] for row in explored.rows] != [row["return_ext"] for row in greedy.rows]
    with pytest.raises(ValueError, match=r"evaluation epsilon must be in \[0, 1\], got 1.5"):
        evaluate(tmp_path / CHECKPOINT, episodes=1, progress=False, epsilon=1.5)
    with pytest.raises(SystemExit):
        cli.main(["evaluate", str(tmp_path), "--epsilon", "-0.1"])
    assert "epsilon must be in [0, 1], got '-0.1'" in capsys.readouterr().err


def test_cli_train_then_evaluate(tmp_path, capsys):
    config_file = tmp_path / "base.json"
    config_file.write_text(json.dumps({"episodes": 2, "tensorboard": False, "env": {"image_size": [24, 24]}}))
    run_dir = tmp_path / "cli-run"
    code = cli.main(
        [
            "train", "--config", str(config_file), "--run-dir", str(run_dir), "--no-progress",
            "--env.max_cycles", "5", "--env.sim.control", "kinematic", "--network.head_hidden", "16,8",
            "--network.conv_channels", "4,4", "--network.kernel_sizes", "3,3", "--learner.batch_size", "4",
        ]
    )  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    assert "return_ext" in out and f"plot:    {run_dir / 'training.png'}" in out
    saved = json.loads((run_dir / "config.json").read_text())
    assert saved["env"]["max_cycles"] == 5 and saved["network"]["head_hidden"] == [16, 8]
    capsys.readouterr()
    evaluation_csv, report_json = tmp_path / "eval.csv", tmp_path / "eval.json"
    arguments = ["--episodes", "1", "--json", str(report_json), "--csv", str(evaluation_csv), "--no-progress"]
    assert cli.main(["evaluate", str(run_dir), *arguments]) == 0
    report = json.loads(report_json.read_text())
    assert report["episodes"] == 1 and math.isfinite(report["mean_return"])
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == f"verdict: {report['closed_loop']['verdict']}"
    assert report["closed_loop"]["verdict"] in VERDICTS
    rows = read_csv(evaluation_csv)
    assert len(rows) == 1 and rows[0]["twin_shared_steps"] >= 1 and 0 <= rows[0]["twin_action_divergence"] <= 1
    plain_csv = tmp_path / "plain.csv"  # without the twins: the same episode's row, no twin columns
    assert cli.main(["evaluate", str(run_dir), "--episodes", "1", "--csv", str(plain_csv), "--no-closed-loop"]) == 0
    plain = read_csv(plain_csv)
    assert len(plain) == 1 and "twin_shared_steps" not in plain[0]
    assert plain[0]["return_ext"] == rows[0]["return_ext"] and plain[0]["steps"] == rows[0]["steps"]
    assert cli.main(["train", "--run-dir", str(run_dir), "--resume", "--episodes", "3", "--no-progress"]) == 0
    assert len(read_csv(run_dir / "metrics.csv")) == 3


def test_cli_errors_are_clear(tmp_path, capsys):
    assert cli.main(["train", "--learner.gamma", "2", "--run-dir", str(tmp_path)]) == 2
    assert "LearnerConfig.gamma must be in [0, 1), got 2.0" in capsys.readouterr().err
    assert cli.main(["evaluate", str(tmp_path / "nothing")]) == 2
    assert "no checkpoint at" in capsys.readouterr().err


def test_the_blind_agent_trains_and_evaluates_on_joint_angles_only(tmp_path, capsys):
    assert cli.main(["train", "--variant", "blind", "--run-dir", str(tmp_path), "--no-progress",
                     "--config", str(_fast_config_file(tmp_path))]) == 0  # fmt: skip
    saved = load_checkpoint(tmp_path / CHECKPOINT)["policy"]
    assert list(saved["online"]) == ["blind"]
    assert not any(key.startswith("trunk.") for key in saved["online"]["blind"])  # no image input at all
    assert saved["online"]["blind"]["hidden.0.weight"].shape[1] == 7  # the heads read the 7 joint angles
    assert cli.main(["evaluate", str(tmp_path), "--episodes", "2", "--no-progress"]) == 0
    assert "2 greedy episodes" in capsys.readouterr().out


def _fast_config_file(folder: Path) -> Path:
    path = folder.parent / f"{folder.name}-config.json"
    path.write_text(config_io.save_json(FAST))
    return path


def test_the_env_worker_gives_the_same_run_bit_for_bit_and_resumes_exactly(tmp_path):
    """The envs in child processes, stepping while the learner updates, change no byte of the
    run; a resumed worker run continues exactly as an uninterrupted in-process one."""
    config = fast(episodes=5, checkpoint_every=2)
    train(config, tmp_path / "inline", progress=False)
    train(config, tmp_path / "worker", progress=False, env_worker=True)
    expected = (tmp_path / "inline" / "metrics.csv").read_bytes()
    assert (tmp_path / "worker" / "metrics.csv").read_bytes() == expected
    inline_state = load_checkpoint(tmp_path / "inline" / CHECKPOINT)["policy"]
    worker_state = load_checkpoint(tmp_path / "worker" / CHECKPOINT)["policy"]
    for mode in ("head", "hand"):
        assert all(torch.equal(inline_state["online"][mode][k], v) for k, v in worker_state["online"][mode].items())
    train(fast(episodes=4, checkpoint_every=2), tmp_path / "split", progress=False, env_worker=True)
    train(config, tmp_path / "split", resume=True, progress=False, env_worker=True)
    assert (tmp_path / "split" / "metrics.csv").read_bytes() == expected


def test_a_failing_checkpoint_write_is_reported_not_lost(tmp_path):
    writer = CheckpointWriter()
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the checkpoint folder should be")
    writer.submit(blocked / "last.pt", {"episode": 1})
    with pytest.raises(CheckpointError, match="writing a checkpoint failed"):
        writer.wait()
    writer.submit(tmp_path / "ok.pt", {"episode": 2})
    writer.wait()
    assert load_checkpoint(tmp_path / "ok.pt")["episode"] == 2


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the error where no GPU exists")
def test_asking_for_cuda_without_a_gpu_is_a_clear_config_error(tmp_path, capsys):
    config = fast(learner=FAST.learner.__class__(batch_size=8, buffer_capacity=64, device="cuda"))
    with pytest.raises(config_io.ConfigError, match=r"device='cuda', but this torch finds no CUDA GPU"):
        trainer_module.build_learner(config, trainer_module.build_env(config))
    argv = ["train", "--run-dir", str(tmp_path / "run"), "--learner.device", "cuda", "--episodes", "1", "--no-progress"]
    assert cli.main([*argv, "--inline-env"]) == 2
    assert "no CUDA GPU" in capsys.readouterr().err
    with pytest.raises(config_io.ConfigError, match="is not a torch device"):
        trainer_module.build_learner(
            fast(learner=FAST.learner.__class__(batch_size=8, buffer_capacity=64, device="tpu9")),
            trainer_module.build_env(config),
        )
