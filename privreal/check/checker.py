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
    arm segment (at_s 0 .. duration_s), after the one before it, and once the one before it
    has finished; a gripper step of its own has no at_s.

    libfranka's `Gripper::move` and `grasp` block until the fingers arrive, so a runner
    cannot send a timed action while the previous one still runs: it would be late, and the
    arm would move on without it. An action takes |width change| / speed (the hand starts at
    its widest, as the replay's does); a step of its own waits for the gripper to be free,
    with the arm at rest, so only a timed action can be late. worst: the largest fraction of a
    limit used, or of the time to the next timed action the one before it takes (a width,
    speed, force or time out of range: infinite). at.segment: the arm segment the action is
    in or follows (-1: before the first); at.sample: its row (timed actions)."""
    hand = limits.gripper
    worst, where = 0.0, (-1, None)
    segment = -1
    clock = 0.0  # s: when the current step starts, on the runner's clock
    width = hand["max_width_m"]  # m: where the previous action leaves the fingers
    busy_from, busy_until = 0.0, 0.0  # s: the previous action's start and finish
    for step in traj.steps:
        if isinstance(step, ArmSegment):
            segment += 1
            previous = 0.0
            for action in step.gripper_actions:
                at = action.at_s if action.at_s is not None else -1.0
                timing = at / max(step.duration_s, CONTROL_DT) if at >= previous else np.inf
                start = clock + at
                busy = _busy_fraction(busy_from, busy_until, start)
                ratio = max(_action_ratio(action, hand), timing, busy)
                if not ratio <= worst:  # NaN too
                    worst, where = ratio, (segment, int(round(at / CONTROL_DT)))
                previous = max(previous, at)
                busy_from, busy_until = start, start + _duration_s(action, width)
                width = action.width_m
            clock += step.duration_s
        else:
            ratio = _action_ratio(step, hand) if step.at_s is None else np.inf
            if not ratio <= worst:
                worst, where = ratio, (segment, None)
            busy_from = max(clock, busy_until)
            busy_until = clock = busy_from + _duration_s(step, width)
            width = step.width_m
    limit = {k: hand[k] for k in ("max_width_m", "max_speed_mps", "max_force_n")}
    worst = float(worst) if worst == worst else np.inf  # NaN: as bad as it gets
    return result(worst, limit, where[0], where[1], None, necessary=True)


def _duration_s(action: GripperAction, width_m: float) -> float:
    """How long `action` keeps the gripper busy from an opening of width_m (s)."""
    return abs(action.width_m - width_m) / action.speed_mps if action.speed_mps > 0 else np.inf


def _busy_fraction(busy_from: float, busy_until: float, start: float) -> float:
    """Fraction of the time from the previous action's start to `start` (s) that it takes."""
    if busy_until <= busy_from:
        return 0.0
    return (busy_until - busy_from) / (start - busy_from) if start > busy_from else np.inf


def _action_ratio(action: GripperAction, hand: dict[str, float]) -> float:
    """Largest fraction of the hand's width, speed and force limits one action uses."""
    if action.width_m < 0 or action.speed_mps <= 0 or action.force_n < 0:
        return np.inf
    return max(
        action.width_m / hand["max_width_m"],
        action.speed_mps / hand["max_speed_mps"],
        action.force_n / hand["max_force_n"],
    )
