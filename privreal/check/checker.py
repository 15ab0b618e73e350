"""check_segment and check_trajectory: every check of the stream, name -> result dict."""

import numpy as np

from privreal.check.kinematic import differences, kinematic_checks
from privreal.check.model_based import Table, cartesian_checks, collision_checks, torque_checks
from privreal.check.result import result
from privreal.robot.limits import RobotLimits
from privreal.trajectory import ArmSegment, Trajectory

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
    ended (worst = largest gap / START_TOL_RAD)."""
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
    return out
