"""The runner against a stand-in robot: what reaches the controller, in what order, when.

The plan is the golden trajectory exported for the FR3 and read back from its files. The
stand-in (fake_franka) only records; what it records is judged by libfranka's own rules:
every stream starts at the robot's q_d and passes libfranka's limitRate unchanged.
"""

import importlib.util
import json
import subprocess
from pathlib import Path

import numpy as np
import pylibfranka
import pytest
from fake_franka import FakeGripper, FakeRobot, gripper_calls
from libfranka_ref import limit_with
from privreal_cli.app import app
from typer.testing import CliRunner

from privreal.errors import BadInput, CheckFailed, RobotStopped
from privreal.io.franka_csv import export_franka_csv, read_franka_csv
from privreal.robot import runner
from privreal.robot.limits import load_limits
from privreal.trajectory import ArmSegment, GripperAction

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("regen_golden", ROOT / "scripts/regen_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

FR3 = load_limits("fr3")


@pytest.fixture
def plan(tmp_path):
    """(trajectory read back from an FR3 export of the golden one, its provenance)."""
    traj = golden.golden_library().trajectories[0]
    export_franka_csv(traj, FR3, tmp_path / "replay", golden.golden_provenance())
    library = read_franka_csv(tmp_path / "replay")
    return runner.checked_plan(library, FR3), library.provenance


@pytest.fixture
def gripper_log(tmp_path, monkeypatch):
    path = tmp_path / "gripper.jsonl"
    monkeypatch.setenv("FAKE_GRIPPER_LOG", str(path))
    return path


def run(plan, robot, **kwargs) -> dict:
    traj, provenance = plan
    with runner.GripperProcess("10.0.0.2", FakeGripper) as gripper:
        return runner.run_plan(traj, FR3, provenance, robot, gripper, **kwargs)


def test_streams_every_row_in_order_and_gripper_steps_between(plan, gripper_log):
    traj, _ = plan
    robot = FakeRobot(traj.start_q)
    report = run(plan, robot)
    segments = [s for s in traj.steps if isinstance(s, ArmSegment)]
    assert [s["kind"] for s in report["streams"]] == ["plan"] * len(segments)
    assert len(robot.streams) == len(segments)
    for got, seg in zip(robot.streams, segments, strict=True):
        assert got["mode"] == pylibfranka.ControllerMode.JointImpedance
        np.testing.assert_array_equal(np.array(got["q"]), seg.q)  # row k at cycle k
        assert np.array_equal(got["start_q_d"], seg.q[0])  # starts where the robot is
        assert got["finished"]
        q = np.array(got["q"])
        assert np.max(np.abs(limit_with(q, FR3) - q)) <= 1e-9  # libfranka's own rules
    assert robot.loads == [s.payload_kg for s in segments]
    assert robot.collision_behavior[0] == runner.COLLISION_TORQUE_NM
    # The gripper: connected once, then the timed move, the grasp step and the open step.
    calls = gripper_calls(gripper_log)
    assert [c["call"] for c in calls] == ["connect", "move", "grasp", "move"]
    assert calls[2]["args"] == [0.05, 0.05, 20.0, 0.005, 0.005]
    # The grasp step ran with the arm at rest: after the first stream, before the second.
    assert robot.streams[0]["t"][-1] < calls[2]["t"] < robot.streams[1]["t"][0]


def test_a_timed_action_is_queued_at_its_tick_while_the_arm_moves(plan, gripper_log):
    traj, _ = plan
    robot = FakeRobot(traj.start_q)
    report = run(plan, robot)
    (sent,) = report["streams"][0]["gripper_sent"]
    assert sent == {"action": "move", "tick": 100, "row": 100}  # at_s 0.1
    move = gripper_calls(gripper_log)[1]
    times = robot.streams[0]["t"]
    assert times[99] < move["t"]  # not before its time ...
    assert move["t"] < times[-1]  # ... and while the arm still moves


def test_a_late_cycle_skips_a_row_and_stays_on_time(plan, gripper_log):
    traj, _ = plan
    robot = FakeRobot(traj.start_q, late={50})
    report = run(plan, robot)
    seg = traj.steps[0]
    q = np.array(robot.streams[0]["q"])
    assert len(q) == len(seg.q) - 1 and report["streams"][0]["commands"] == len(seg.q) - 1
    np.testing.assert_array_equal(q[:50], seg.q[:50])
    np.testing.assert_array_equal(q[50:], seg.q[51:])  # cycle 50 came at 51 ms: row 51


def test_the_first_cycle_sends_the_first_row_whatever_time_it_reports(plan, gripper_log):
    traj, _ = plan
    robot = FakeRobot(traj.start_q, first_period_s=0.005)
    run(plan, robot)
    np.testing.assert_array_equal(np.array(robot.streams[0]["q"]), traj.steps[0].q)


def test_an_arm_a_hair_off_the_start_is_brought_there_first(plan, gripper_log):
    traj, _ = plan
    q_d = traj.start_q + np.r_[0.004, -0.002, 0, 0, 0, 0, 0.001]
    robot = FakeRobot(q_d)
    report = run(plan, robot)
    assert [s["kind"] for s in report["streams"][:2]] == ["approach", "plan"]
    lead = np.array(robot.streams[0]["q"])
    assert np.array_equal(lead[0], q_d) and np.array_equal(lead[-1], traj.start_q)
    assert np.max(np.abs(limit_with(lead, FR3) - lead)) <= 1e-9
    np.testing.assert_array_equal(np.array(robot.streams[1]["q"]), traj.steps[0].q)


def test_a_robot_resting_off_its_last_command_is_brought_back_holding_its_load(plan, gripper_log):
    traj, _ = plan
    robot = FakeRobot(traj.start_q, settle=np.r_[0, 2e-6, 0, 0, 0, 0, 0])
    report = run(plan, robot)
    assert [s["kind"] for s in report["streams"]] == ["plan", "approach", "plan"]
    second = traj.steps[2]
    assert second.payload_kg > 0 and robot.loads == [0.0, second.payload_kg, second.payload_kg]
    lead = np.array(robot.streams[1]["q"])
    assert np.array_equal(lead[0], traj.steps[0].q[-1] + robot.settle)
    assert np.array_equal(lead[-1], second.q[0])
    assert np.max(np.abs(limit_with(lead, FR3) - lead)) <= 1e-9


def test_a_long_approach_needs_consent(plan, gripper_log):
    traj, _ = plan
    q_d = traj.start_q + np.r_[0.3, 0, 0, 0, 0, 0, 0]
    robot = FakeRobot(q_d)
    with pytest.raises(CheckFailed, match="0.300 rad from step 0's start.*--allow-approach"):
        run(plan, robot)
    assert robot.streams == []  # nothing moved
    report = run(plan, FakeRobot(q_d), allow_approach=True)
    assert report["streams"][0]["kind"] == "approach"


def test_a_failed_grasp_ends_the_plan_at_rest(plan, gripper_log, monkeypatch):
    monkeypatch.setenv("FAKE_GRASP_FAILS", "1")
    traj, _ = plan
    robot = FakeRobot(traj.start_q)
    with pytest.raises(RobotStopped, match=r"step 1 \(grasp\) failed: no object within 5 mm"):
        run(plan, robot)
    assert len(robot.streams) == 1 and robot.streams[0]["finished"]


def test_only_a_checked_fr3_plan_is_run(tmp_path):
    traj = golden.golden_library().trajectories[0]
    export_franka_csv(traj, load_limits("panda"), tmp_path / "panda", golden.golden_provenance())
    with pytest.raises(BadInput, match="for the panda; pylibfranka.*FR3 only"):
        runner.checked_plan(read_franka_csv(tmp_path / "panda"), load_limits("panda"))
    export_franka_csv(traj, FR3, tmp_path / "fr3", golden.golden_provenance())
    csv = tmp_path / "fr3" / "segment_000.csv"
    lines = csv.read_text().splitlines()
    t, q1, *rest = lines[120].split(",")
    lines[120] = ",".join([t, repr(float(q1) + 0.001), *rest])  # a 1 mrad spike
    csv.write_text("\n".join(lines) + "\n")
    with pytest.raises(CheckFailed, match="fails its checks for the fr3"):
        runner.checked_plan(read_franka_csv(tmp_path / "fr3"), FR3)


def test_schedule_lists_each_step_and_its_timed_actions(plan):
    traj, _ = plan
    steps = runner.schedule(traj)
    assert [s["type"] for s in steps] == ["arm", "gripper", "arm", "gripper"]
    assert steps[0]["rows"] == len(traj.steps[0].q)
    assert steps[0]["gripper"] == [
        {**GripperAction("move", 0.06, 0.1, 0.0, 0.1).to_dict(), "tick": 100}
    ]


@pytest.fixture
def fr3_export(tmp_path) -> Path:
    export_franka_csv(
        golden.golden_library().trajectories[0], FR3, tmp_path / "fr3", golden.golden_provenance()
    )
    return tmp_path / "fr3"


def test_cli_dry_run_checks_and_lists_the_steps(fr3_export):
    result = CliRunner().invoke(app, ["execute", str(fr3_export), "--dry-run", "--json"])
    assert result.exit_code == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["ok"] and out["dry_run"] and out["robot"] == "fr3"
    assert [s["type"] for s in out["steps"]] == ["arm", "gripper", "arm", "gripper"]
    assert "step 0: arm 0.202 s (203 rows), payload 0.00 kg; move to 60.0 mm at 0.100 s" in (
        result.stderr
    )


@pytest.mark.parametrize(
    "args, message",
    [
        ([], "give the robot's address with --robot-ip"),
        (["--robot-ip", "127.0.0.1"], "pass --yes"),  # no terminal to ask on
    ],
)
def test_cli_refuses_to_run_unasked(fr3_export, args, message):
    result = CliRunner().invoke(app, ["execute", str(fr3_export), *args])
    assert result.exit_code == 2 and message in result.stderr and result.stdout == ""


def test_cli_with_no_robot_there_says_so_in_one_line(fr3_export):
    """The real pylibfranka, connecting to an address where no FCI listens."""
    result = subprocess.run(
        ["privreal", "execute", str(fr3_export), "--robot-ip", "127.0.0.1", "--yes"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 1 and result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert lines == [
        "error: cannot connect to the robot at 127.0.0.1: libfranka: Connection to FCI "
        "refused. Please install FCI feature or enable FCI mode in Desk."
    ]


def test_a_gripper_that_is_not_there_is_reported_in_one_line():
    """The real pylibfranka.Gripper, in the runner's spawned gripper process."""
    with pytest.raises(RobotStopped, match="^the gripper did not connect: libfranka: Connection"):
        with runner.GripperProcess("127.0.0.1"):
            pass
