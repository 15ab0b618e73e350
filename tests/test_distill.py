"""distill end to end through the real pipeline, driven by a scripted policy fixture:
rollouts in MuJoCo, filter, segment, retime, check, replay, MCAP, export, libfranka."""

import copy
import csv
import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from libfranka_ref import limit_with

from privreal.distill.pipeline import DistillConfig, distill
from privreal.distill.replay import replay_trajectory
from privreal.io.franka_csv import export_franka_csv
from privreal.io.library import read_library
from privreal.robot.limits import load_limits
from privreal.tasks.scripted import cube_config, pick_and_lift
from privreal.trajectory import ArmSegment

DCFG = DistillConfig(episodes=8, replay_perturbations=2, seed=0)


@pytest.fixture(scope="module")
def library_path(tmp_path_factory):
    out = tmp_path_factory.mktemp("distill") / "traj.mcap"
    summary = distill(pick_and_lift, cube_config("default"), DCFG, out, progress=False)
    assert summary["successes"] >= 2 and summary["trajectories"] >= 1
    assert summary["rollouts"] == 8
    return out


def test_library_holds_checked_segmented_trajectories(library_path):
    lib = read_library(library_path)
    assert lib.provenance["robot"] == "panda" and lib.provenance["seed"] == 0
    # push-grasp's table (centre (0.5, 0) +- half size (0.3, 0.2)), top at z = 0.
    assert lib.provenance["table_z_m"] == 0.0
    assert lib.provenance["table_xy_bounds_m"] == pytest.approx([0.2, 0.8, -0.2, 0.2])
    rates = [t.replay_success_rate for t in lib.trajectories]
    assert rates == sorted(rates, reverse=True), "ordered by robustness"
    for traj in lib.trajectories:
        # A move to the rollout's first pose, then its path with the gripper timed along it.
        assert [type(s) for s in traj.steps] == [ArmSegment, ArmSegment]
        actions = traj.steps[1].gripper_actions
        grasp = next(a for a in actions if a.action == "grasp")
        assert 0 < grasp.at_s < traj.steps[1].duration_s and traj.checks["gripper"]["ok"]
        # The 5 cm cube, yawed up to 30 deg under fingers that stay square to the robot:
        # from 5 cm (square) to 5 * (cos 30 + sin 30) = 6.8 cm (across the corners).
        assert grasp.action == "grasp" and 0.04 < grasp.width_m < 0.07
        assert np.array_equal(traj.steps[0].q[0], traj.start_q)
        held = [s.payload_kg for s in traj.steps if isinstance(s, ArmSegment)]
        assert held[0] == 0.0 and held[-1] > 0.0, "the last segment carries the cube"
        assert traj.checks["table"]["xy_bounds_m"] == lib.provenance["table_xy_bounds_m"]
        hard = {k: c for k, c in traj.checks.items() if c["necessary"]}
        assert all(c["ok"] for c in hard.values())
        assert traj.replay_success_rate is not None


def test_replay_fails_a_trajectory_the_reflex_would_stop(library_path):
    """The best trajectory replays as it was scored under the 20 N reflex; with the reflex
    at 1 N (under the held cube's weight, 0.3 kg x g = 2.9 N) every replay is stopped."""
    lib = read_library(library_path)
    best = lib.trajectories[0]
    assert best.replay_success_rate > 0
    prov = copy.deepcopy(lib.provenance)
    assert replay_trajectory(best, prov, DCFG.replay_perturbations) == best.replay_success_rate
    prov["task_config"]["control"]["reflex_force_n"] = 1.0
    assert replay_trajectory(best, prov, DCFG.replay_perturbations) == 0.0


def test_replay_issues_a_timed_grasp_at_its_time(library_path):
    """The grasp is timed within the arm's path; issued at the path's end instead (the arm
    has risen without the cube by then), no replay lifts the cube."""
    lib = read_library(library_path)
    best = copy.deepcopy(lib.trajectories[0])
    assert best.replay_success_rate > 0
    path = best.steps[1]
    path.gripper_actions = [
        dataclasses.replace(a, at_s=path.duration_s) if a.action == "grasp" else a
        for a in path.gripper_actions
    ]
    assert replay_trajectory(best, lib.provenance, DCFG.replay_perturbations) == 0.0


def test_exported_csv_is_a_libfranka_fixed_point(library_path, tmp_path):
    lib = read_library(library_path)
    limits = load_limits("panda")
    traj = lib.most_robust()
    export_franka_csv(traj, limits, tmp_path / "replay", lib.provenance)
    plan = json.loads((tmp_path / "replay" / "plan.json").read_text())
    arm_steps = [s for s in plan["steps"] if s["type"] == "arm"]
    assert len(arm_steps) == len(traj.arm_segments)
    for step in arm_steps:
        with open(tmp_path / "replay" / step["csv"]) as f:
            rows = list(csv.reader(f))
        q = np.array([[float(v) for v in row[1:8]] for row in rows[1:]])
        assert np.max(np.abs(limit_with(q, limits) - q)) <= 1e-9


def test_same_seed_same_trajectories(library_path, tmp_path):
    again = tmp_path / "again.mcap"
    distill(pick_and_lift, cube_config("default"), DCFG, again, progress=False)
    a, b = read_library(library_path), read_library(again)
    assert [t.id for t in a.trajectories] == [t.id for t in b.trajectories]
    for ta, tb in zip(a.trajectories, b.trajectories, strict=True):
        for sa, sb in zip(ta.arm_segments, tb.arm_segments, strict=True):
            assert np.array_equal(sa.q, sb.q)


def test_validate_and_export_cli_on_distilled_library(library_path, tmp_path):
    cli = [sys.executable, "-m", "privreal_cli"]
    result = subprocess.run(
        [*cli, "validate", str(library_path), "--replay", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    report = json.loads(result.stdout)
    hard_ok = all(
        c["ok"]
        for t in report["trajectories"]
        for c in t["checks"].values()
        if c.get("necessary", True)
    )
    assert hard_ok
    rates = [t["replay_success_rate"] for t in report["trajectories"]]
    assert all(0.0 <= r <= 1.0 for r in rates) and max(rates) > 0.5, "replays from the file"
    out = tmp_path / "export"
    result = subprocess.run(
        [*cli, "export", str(library_path), "--format", "franka-csv", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert (out / "plan.json").is_file() and (out / "segment_000.csv").is_file()


def test_untrained_policy_distills_nothing_exit_1(tmp_path):
    cli = [sys.executable, "-m", "privreal_cli"]
    run_dir = tmp_path / "run"
    subprocess.run(
        [
            *cli,
            "train",
            "--num-envs",
            "4",
            "--iterations",
            "1",
            "--out",
            str(run_dir),
            "--eval-interval",
            "100",
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    out = tmp_path / "traj.mcap"
    result = subprocess.run(
        [*cli, "distill", str(run_dir / "checkpoint.pt"), "--episodes", "2", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 1
    assert "no rollout" in result.stderr and "Traceback" not in result.stderr
    assert not out.exists()
    bad = subprocess.run(
        [*cli, "distill", str(tmp_path / "missing.pt")], capture_output=True, text=True, timeout=120
    )
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_fr3_target_is_retimed_checked_and_a_libfranka_fixed_point(tmp_path):
    out = tmp_path / "fr3.mcap"
    dcfg = DistillConfig(episodes=4, replay_perturbations=1, seed=0, robot="fr3")
    distill(pick_and_lift, cube_config("default"), dcfg, out, progress=False)
    lib = read_library(out)
    assert lib.provenance["robot"] == "fr3"
    limits = load_limits("fr3")
    traj = lib.most_robust()
    export_franka_csv(traj, limits, tmp_path / "replay", lib.provenance)
    for seg in traj.arm_segments:
        assert np.max(np.abs(limit_with(seg.q, limits) - seg.q)) <= 1e-9


def test_filter_drops_rollouts_whose_arm_passed_into_the_box_or_pushed_on_the_table():
    import dataclasses

    from privreal.distill.filter import FilterConfig, filter_rollouts
    from privreal.distill.rollout import Rollout

    ok = Rollout(
        index=0,
        success=True,
        q=np.zeros((9, 7)),
        fingers=np.zeros((9, 2)),
        finger_target=np.zeros(1),
        tcp=np.array([[0.5, 0.0, 0.2]]),
        goal=np.zeros(3),
        dt_s=0.005,
        substeps=8,
        randomization={},
        max_table_force_n=0.0,
        min_arm_object_distance_m=0.0,  # touching is allowed
        final_object_pos=np.zeros(3),
        contact_events=[],
    )
    inside = dataclasses.replace(ok, index=1, min_arm_object_distance_m=-0.001)
    grazing = dataclasses.replace(ok, index=2, max_table_force_n=4.9)  # under the 5 N margin
    pushing = dataclasses.replace(ok, index=3, max_table_force_n=5.1)
    kept, dropped = filter_rollouts([ok, inside, grazing, pushing], FilterConfig())
    assert [r.index for r in kept] == [0, 2]
    assert {k: [r.index for r in v] for k, v in dropped.items()} == {
        "arm_through_object": [1],
        "table_contact": [3],
    }


def test_a_closing_on_nothing_is_a_move_and_a_closing_on_the_object_a_grasp():
    """Pivot-grasp's policy narrows its fingers (here to 1.5 cm each) before it tips the box,
    with nothing between them, and later closes them on the box (3 cm each). The first is a
    move to 3 cm, as `Gripper::move` would do it; a grasp would squeeze the fingers shut. Only
    the second, where both pads held the box (control steps 7-9), is a grasp, and the
    rollout's path carries the box's mass. Each action is issued along the path where the
    commanded opening began to move toward it (the narrowing's ramp begins at control step
    2, not at its half-open crossing at 3): rows 4, 10 and 14 at 2 physics steps each."""
    from privreal.distill.rollout import Rollout
    from privreal.distill.segment import PathPiece, segment_rollout

    substeps, steps = 2, 10
    target = np.array([0.04, 0.04, 0.03, 0.015, 0.015, 0.04, 0.04, 0.01, 0.01, 0.01])
    fingers = np.full((steps * substeps + 1, 2), 0.04)
    fingers[2 * substeps + 1 : 5 * substeps + 1] = 0.015  # narrowed, touching nothing
    fingers[7 * substeps + 1 :] = 0.03  # stopped by the 6 cm box
    rollout = Rollout(
        index=0,
        success=True,
        q=np.zeros((steps * substeps + 1, 7)),
        fingers=fingers,
        finger_target=target,
        tcp=np.zeros((steps, 3)),
        goal=np.zeros(3),
        dt_s=0.005,
        substeps=substeps,
        randomization={"object_mass_kg": 0.3},
        max_table_force_n=0.0,
        min_arm_object_distance_m=0.0,
        final_object_pos=np.zeros(3),
        contact_events=[{"kind": "grasp", "first": 7, "last": 9}],
    )
    to_first_pose, path = segment_rollout(
        rollout, np.zeros(7), grasp_force_n=20.0, finger_speed_mps=0.05
    )
    assert isinstance(path, PathPiece) and to_first_pose.gripper == []
    gripper = [(row, a.action, round(a.width_m, 3), a.force_n) for row, a in path.gripper]
    assert gripper == [(4, "move", 0.03, 0.0), (10, "move", 0.08, 0.0), (14, "grasp", 0.06, 20.0)]
    assert (to_first_pose.payload_kg, path.payload_kg) == (0.0, 0.3)
