"""`privreal train` / `play` end to end with tiny sizes, resume after a kill, bad input."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

PRIVREAL = [sys.executable, "-m", "privreal_cli"]


def run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([*PRIVREAL, *args], capture_output=True, text=True, timeout=timeout)


def assert_bad_input(result: subprocess.CompletedProcess) -> None:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.stderr and ".;" not in result.stderr


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("train")
    result = run(
        "train",
        "--task",
        "push-grasp",
        "--num-envs",
        "8",
        "--iterations",
        "2",
        "--eval-interval",
        "1",
        "--out",
        str(out),
        "--json",
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["iterations"] == 2
    return out


def test_train_writes_checkpoint_metrics_config_and_tensorboard(trained):
    assert (trained / "checkpoint.pt").is_file() and (trained / "config.json").is_file()
    assert any((trained / "tb").iterdir())
    with open(trained / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["iteration"]) for r in rows] == [0, 1]
    for column in (
        "iteration",
        "env_steps",
        "mean_reward",
        "success_rate",
        "stage",
        "delta_r",
        "alpha",
        "steps_per_s",
        "gate_open_fraction",
        "eval_success_rate",
        "helped_success_rate",
        "push_start_success_rate",
        "demo_front_success_rate",
    ):
        assert column in rows[0]
    assert int(rows[1]["env_steps"]) == 2 * 8 * 24


def test_play_json(trained):
    result = run("play", str(trained / "checkpoint.pt"), "--episodes", "2", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["episodes"] == 2 and 0.0 <= out["success_rate"] <= 1.0
    assert "mean_return" in out


@pytest.mark.parametrize("task", ["push-grasp", "pivot-grasp"])
def test_a_shipped_policy_succeeds_without_privileges(task):
    """policies/<task>.pt (push-grasp 0.94 over 100 episodes, docs/RESULTS.md section 27;
    pivot-grasp 0.92, section 39) loads and lifts the box without privileges: all 8 of these
    here; an untrained policy lifts none. The bound leaves room for another CPU's rounding to
    change an episode or two."""
    shipped = Path(__file__).resolve().parents[1] / "policies" / f"{task.replace('-', '_')}.pt"
    result = run("play", str(shipped), "--episodes", "8", "--seed", "123", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["task"] == task and out["episodes"] == 8
    assert out["success_rate"] >= 0.25, out


def test_checkpoint_rebuilds_the_same_env(trained):
    from privreal.tasks.config import task_config
    from privreal.train import checkpoint

    ckpt = checkpoint.load(trained / "checkpoint.pt", task="push-grasp")
    assert checkpoint.task_config_of(ckpt) == task_config("push-grasp")
    assert ckpt["infos"]["iteration"] == 2 and ckpt["infos"]["seed"] == 0


@pytest.mark.parametrize(
    "args",
    [
        ["train", "--task", "stack-cups"],
        ["train", "--curriculum", "sometimes"],
        ["train", "--num-envs", "0"],
        ["train", "--iterations", "-1"],
        ["train", "--threads", "0"],
        ["train", "--action-distribution", "tanh"],
        ["train", "--out", "/proc/privreal-cannot-write-here"],
        ["train", "--resume", "/nonexistent/checkpoint.pt"],
        ["play", "/nonexistent/checkpoint.pt"],
    ],
)
def test_bad_input_is_one_line_exit_2(args, tmp_path):
    result = run(*args)
    assert_bad_input(result)


@pytest.mark.parametrize(
    "args, command",
    [
        (["export", "--format", "franka-csv"], "privreal export"),  # a missing argument
        (["validate", "traj.mcap", "--colour"], "privreal validate"),  # an unknown option
        (["calibrate", "intrinsics", "--bogus"], "privreal calibrate intrinsics"),
    ],
)
def test_usage_errors_point_at_the_commands_help(args, command):
    result = run(*args)
    assert_bad_input(result)
    assert result.stderr.strip().endswith(f"; see `{command} --help`"), result.stderr


def test_a_beta_head_trains_plays_and_keeps_its_actions_inside_the_clip(tmp_path, trained):
    """`--action-distribution beta` trains a run whose checkpoint records the head and whose
    deterministic actions lie within the env's clip; a resume may not change the head."""
    import numpy as np

    from privreal.tasks.env import BoxEnv
    from privreal.train import checkpoint

    out = tmp_path / "beta"
    args = ["--num-envs", "8", "--iterations", "2", "--eval-interval", "1", "--out", str(out)]
    result = run("train", *args, "--action-distribution", "beta")
    assert result.returncode == 0, result.stderr
    ckpt = checkpoint.load(out / "checkpoint.pt")
    assert checkpoint.ppo_config_of(ckpt).action_distribution == "beta"
    assert "distribution.std_param" not in ckpt["actor_state_dict"]
    env = BoxEnv(checkpoint.task_config_of(ckpt), 8, seed=1)
    env.reset(np.arange(8))
    obs, _ = env.observe()
    action = checkpoint.policy_from_checkpoint(ckpt)(obs * 100.0)  # far outside the data
    assert action.shape == (8, 9) and np.all(np.abs(action) <= 1.0)
    played = run("play", str(out / "checkpoint.pt"), "--episodes", "2", "--json")
    assert played.returncode == 0, played.stderr
    assert json.loads(played.stdout)["episodes"] == 2
    for resume in (out, trained):
        refused = run(
            "train",
            "--resume",
            str(resume / "checkpoint.pt"),
            "--action-distribution",
            "beta",
            "--out",
            str(tmp_path / "again"),
        )
        assert_bad_input(refused)
    assert not (tmp_path / "again").exists()


def test_corrupt_or_foreign_checkpoints_are_refused(tmp_path, trained):
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint" * 10)
    assert_bad_input(run("play", str(garbage)))
    out = tmp_path / "out"
    assert_bad_input(run("train", "--resume", str(garbage), "--out", str(out)))
    assert not out.exists(), "nothing may be written for bad input"
    other_task = run(
        "train",
        "--task",
        "pivot-grasp",
        "--resume",
        str(trained / "checkpoint.pt"),
        "--out",
        str(out),
    )
    assert_bad_input(other_task)
    assert "push-grasp" in other_task.stderr


def test_resume_after_kill_loses_and_duplicates_no_row(tmp_path):
    out = tmp_path / "run"
    args = [
        *PRIVREAL,
        "train",
        "--num-envs",
        "8",
        "--iterations",
        "40",  # far more than the 6 resumed to: the kill lands mid-run
        "--out",
        str(out),
        "--eval-interval",
        "100",
    ]
    proc = subprocess.Popen(
        args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.time() + 240
    while time.time() < deadline:
        ckpt = out / "checkpoint.pt"
        if ckpt.exists() and (out / "metrics.csv").read_text().count("\n") >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the first run must still be going when it is killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    with open(out / "metrics.csv") as f:
        assert len(list(csv.DictReader(f))) < 6, "killed mid-run"
    result = run(
        "train",
        "--num-envs",
        "8",
        "--iterations",
        "6",
        "--out",
        str(out),
        "--eval-interval",
        "100",
        "--resume",
        str(out / "checkpoint.pt"),
    )
    assert result.returncode == 0, result.stderr
    with open(out / "metrics.csv") as f:
        iterations = [int(r["iteration"]) for r in csv.DictReader(f)]
    assert iterations == list(range(6))
    from privreal.train import checkpoint

    assert checkpoint.load(out / "checkpoint.pt")["infos"]["iteration"] == 6


def test_checkpoint_with_another_layout_is_refused(trained, tmp_path):
    import torch

    raw = torch.load(trained / "checkpoint.pt", weights_only=False)
    raw["infos"]["layout"]["num_actions"] = 7
    other = tmp_path / "other_layout.pt"
    torch.save(raw, other)
    for command in (
        ["play", str(other)],
        ["distill", str(other), "--out", str(tmp_path / "t.mcap")],
    ):
        result = run(*command)
        assert_bad_input(result)
        assert "layout" in result.stderr
    assert not (tmp_path / "t.mcap").exists()


def test_distill_bad_inputs(trained, tmp_path):
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"PK\x03\x04 truncated zip")
    assert_bad_input(run("distill", str(garbage)))
    ckpt = str(trained / "checkpoint.pt")
    assert_bad_input(run("distill", ckpt, "--out", "/proc/nope/traj.mcap"))
    assert_bad_input(run("distill", ckpt, "--object-pose", "0.5,0"))
    assert_bad_input(run("distill", ckpt, "--pose-spread", "0.01"))
    assert_bad_input(run("distill", ckpt, "--pose-spread", "-0.01,0.1"))
    assert_bad_input(run("distill", ckpt, "--robot", "ur5"))
    assert_bad_input(run("distill", ckpt, "--randomize", "wild"))


def test_play_video_renders_offscreen(trained, tmp_path):
    video = tmp_path / "play.gif"
    result = run(
        "play", str(trained / "checkpoint.pt"), "--episodes", "1", "--video", str(video), "--json"
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["frames"] > 10
    import imageio.v2 as imageio

    frames = imageio.mimread(video)
    assert len(frames) > 10 and frames[0].std() > 1.0, "frames must show the scene"
    assert_bad_input(
        run("play", str(trained / "checkpoint.pt"), "--video", str(tmp_path / "play.avi"))
    )


def test_a_fixed_learning_rate_holds_after_resuming_from_an_adaptive_run(trained, tmp_path):
    """metrics.csv logs the rate after each update and the update's KL; a checkpoint whose
    stored PPO settings say "fixed" resumes at its learning_rate, not at the rate its
    adaptive optimizer carries, and a larger fixed rate moves the policy further."""
    import torch

    with open(trained / "metrics.csv") as f:
        adaptive = [float(r["learning_rate"]) for r in csv.DictReader(f)]
    assert all(1e-5 <= lr <= 1e-2 for lr in adaptive)
    kl = {}
    for rate in (1e-6, 3e-3):
        ckpt = torch.load(trained / "checkpoint.pt", weights_only=False)
        ckpt["optimizer_state_dict"]["param_groups"][0]["lr"] = 1e-5  # an adaptive run's floor
        ckpt["infos"]["ppo"].update(schedule="fixed", learning_rate=rate)
        torch.save(ckpt, tmp_path / "fixed.pt")
        out = tmp_path / f"run_{rate}"
        args = ["--num-envs", "8", "--iterations", "4", "--eval-interval", "100", "--out", str(out)]
        result = run("train", *args, "--resume", str(tmp_path / "fixed.pt"))
        assert result.returncode == 0, result.stderr
        with open(out / "metrics.csv") as f:
            rows = list(csv.DictReader(f))
        assert [int(r["iteration"]) for r in rows] == [2, 3]
        assert all(float(r["learning_rate"]) == rate for r in rows)
        kl[rate] = [float(r["kl"]) for r in rows]
    assert all(k >= 0 for k in kl[1e-6]), kl
    assert min(kl[3e-3]) > 10 * max(kl[1e-6]), kl


def test_resuming_over_metrics_from_before_a_column_keeps_the_rows_with_nan_there(tmp_path):
    from privreal.train.trainer import METRICS_COLUMNS, _truncate_metrics

    old = [c for c in METRICS_COLUMNS if c != "push_start_success_rate"]
    path = tmp_path / "metrics.csv"
    rows = [",".join([str(i)] + ["0.5"] * (len(old) - 1)) for i in range(4)]
    path.write_text("\n".join([",".join(old), *rows]) + "\n")
    _truncate_metrics(path, start=2)
    with open(path) as f:
        kept = list(csv.DictReader(f))
    assert [r["iteration"] for r in kept] == ["0", "1"]
    assert all(r["push_start_success_rate"] == "nan" and r["alpha"] == "0.5" for r in kept)


def test_the_force_starts_at_0_n_when_a_promotion_switches_it_on(trained, tmp_path):
    """Resumed at Delta_R 0.1 with a window of successes, the first update promotes to stage 2;
    the actor's force outputs, drifted while the force was off, are zeroed then."""
    import numpy as np

    from privreal.train import checkpoint

    raw = checkpoint.load(trained / "checkpoint.pt")
    force_rows = raw["actor_state_dict"]["mlp.6.weight"][7:9]
    assert force_rows.abs().sum() > 0, "trained outputs are not zero to begin with"
    state = raw["infos"]["curriculum"]
    state["state"]["delta_r"] = 0.1
    state["window"] = [True] * raw["infos"]["task_config"]["privileges"]["success_window"]
    branched = tmp_path / "before_switch.pt"
    checkpoint.save(branched, raw)
    out = tmp_path / "run"
    result = run(
        "train",
        "--num-envs",
        "8",
        "--iterations",
        str(raw["infos"]["iteration"] + 1),
        "--eval-interval",
        "100",
        "--resume",
        str(branched),
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    after = checkpoint.load(out / "checkpoint.pt")
    assert after["infos"]["curriculum"]["state"]["stage"] == 2
    act = checkpoint.policy_from_checkpoint(after)
    obs = np.random.default_rng(0).normal(size=(16, 60))
    actions = act(obs)
    assert np.all(actions[:, 7:9] == 0.0)
    assert np.all(np.abs(actions[:, :7]).sum(axis=0) > 0), "the arm's outputs are kept"
