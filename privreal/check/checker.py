"""check_segment and check_trajectory: every check of the stream, name -> result dict."""

import numpy as np

from privreal.check.kinematic import differences, kinematic_checks
from privreal.check.model_based import Table, cartesian_checks, collision_checks, torque_checks
from privreal.check.result import result
from privreal.robot.limits import RobotLimits
from privreal.trajectory import CONTROL_DT, ArmSegment, GripperAction, Trajectory

START_TOL_RAD = 1e-9  # start_q vs the first row, and each segment's start vs the previous end
# Conditions whose violation aborts the motion or hits something: Franka's "necessary"
# conditions for joint streams (limits of q, dq, ddq, dddq; at rest at both ends; first command
# equal to the current pose) plus collisions. The others are reported with necessary False:
# torque and torque rate are Franka's "recommended" conditions (its own controller shapes the
# torque), and the Cartesian and elbow limits bind Cartesian motion generators, not joint ones.
NECESSARY = frozenset(
    {
        "position",
        "velocity",
        "acceleration",
        "jerk",
        "at_rest",
        "start",
        "self_collision",
        "table",
        "columns",
    }
)


def check_segment(
    seg: ArmSegment, limits: RobotLimits, table: Table | None, index: int = 0
) -> dict[str, dict]:
    """All checks of one segment (q (T, 7) rad at 1 kHz); table: the table top and footprint
    in the robot base frame, None to skip the table check. index: reported as at.segment.

    Each result: {"ok", "worst" (fraction of the limit used), "limit" (SI), "at", "necessary"
    (see NECESSARY)} and for some checks more keys (pair, min_z_m, xy_bounds_m).
    """
    dq, ddq, _ = differences(seg.q)
    out = kinematic_checks(seg, limits, index)
    out.update(torque_checks(seg, dq, ddq, limits, index))
    out.update(cartesian_checks(seg, limits, index))
    out.update(collision_checks(seg, table, index))
    for name, res in out.items():
        res["necessary"] = name in NECESSARY
    return out


def _worse(a: dict, b: dict) -> dict:
    """The worse of two results of one check: a failing one first, then the larger ratio
    (NaN counts as infinitely bad, so it can never hide behind a passing result)."""

    def badness(r: dict) -> tuple[bool, float]:
        w = r["worst"]
        if w is None:
            return (not r["ok"], -float("inf"))
        return (not r["ok"], float("inf") if w != w else w)

    return b if badness(b) > badness(a) else a


def check_trajectory(traj: Trajectory, limits: RobotLimits, table: Table | None) -> dict[str, dict]:
    """Worst result of each check over the trajectory's arm segments, plus `start`: start_q
    equals the first row of the first segment and every segment starts where the previous one
    ended (worst = largest gap / START_TOL_RAD), and `gripper` (see gripper_check)."""
    segments = traj.arm_segments
    out: dict[str, dict] = {}
    for i, seg in enumerate(segments):
        for name, res in check_segment(seg, limits, table, i).items():
            out[name] = _worse(out[name], res) if name in out else res
    starts = [traj.start_q] + [s.q[-1] for s in segments[:-1]]
    gaps = [np.max(np.abs(seg.q[0] - q0)) for seg, q0 in zip(segments, starts, strict=True)]
    if gaps:
        i = int(np.argmax(gaps))
        out["start"] = result(gaps[i] / START_TOL_RAD, START_TOL_RAD, i, 0, None, necessary=True)
    out["gripper"] = gripper_check(traj, limits)
    return out


def gripper_check(traj: Trajectory, limits: RobotLimits) -> dict:
    """Every gripper action within the hand's limits (width 0 .. max_width_m, speed up to
    max_speed_mps and above 0, force 0 .. max_force_n), and every timed one issued within its
    arm segment, after the one before it (at_s 0 .. duration_s, non-decreasing); a gripper
    step of its own has no at_s. worst: the largest fraction of a limit used (a width, speed,
    force or time outside its range: infinite). at.segment: the arm segment the action is in
    or follows (-1: before the first); at.sample: its row (timed actions)."""
    hand = limits.gripper
    worst, where = 0.0, (-1, None)
    segment = -1
    for step in traj.steps:
        if isinstance(step, ArmSegment):
            segment += 1
            previous = 0.0
            for action in step.gripper_actions:
                at = action.at_s if action.at_s is not None else -1.0
                timing = at / max(step.duration_s, CONTROL_DT) if at >= previous else np.inf
                ratio = max(_action_ratio(action, hand), timing)
                if not ratio <= worst:  # NaN too
                    worst, where = ratio, (segment, int(round(at / CONTROL_DT)))
                previous = max(previous, at)
        else:
            ratio = _action_ratio(step, hand) if step.at_s is None else np.inf
            if not ratio <= worst:
                worst, where = ratio, (segment, None)
    limit = {k: hand[k] for k in ("max_width_m", "max_speed_mps", "max_force_n")}
    worst = float(worst) if worst == worst else np.inf  # NaN: as bad as it gets
    return result(worst, limit, where[0], where[1], None, necessary=True)


def _action_ratio(action: GripperAction, hand: dict[str, float]) -> float:
    """Largest fraction of the hand's width, speed and force limits one action uses."""
    if action.width_m < 0 or action.speed_mps <= 0 or action.force_n < 0:
        return np.inf
    return max(
        action.width_m / hand["max_width_m"],
        action.speed_mps / hand["max_speed_mps"],
        action.force_n / hand["max_force_n"],
    )
