"""Joint-space checks of a 1 kHz stream, as the Franka controller judges it.

The controller differentiates commanded positions by backward differences at dt = 1 ms; before
the first command the robot rests at the first pose, so the stream is differentiated with
three copies of its first row in front (velocity, acceleration, jerk then start from rest).
"""

import numpy as np

from privreal.check.result import worst_of
from privreal.robot.limits import RobotLimits
from privreal.trajectory import CONTROL_DT, ArmSegment

POSITION_MARGIN_RAD = 0.0  # kept from each joint's [q_min, q_max]; 0: the hard limits
AT_REST_TOL = 1e-6  # |dq| (rad/s) and |ddq| (rad/s^2) allowed at the first and last rows
ELBOW_JOINT = 2  # libfranka's elbow is joint 3 (index 2)


def differences(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Backward differences of q (T, 7) rad at 1 ms from rest: dq, ddq, dddq, each (T, 7).

    Row k of each uses rows <= k of q (rad/s, rad/s^2, rad/s^3); rows before 0 are q[0].
    """
    padded = np.vstack([np.repeat(q[:1], 3, axis=0), q])
    dq = np.diff(padded, axis=0) / CONTROL_DT
    ddq = np.diff(dq, axis=0) / CONTROL_DT
    dddq = np.diff(ddq, axis=0) / CONTROL_DT
    return dq[2:], ddq[1:], dddq


def kinematic_checks(seg: ArmSegment, limits: RobotLimits, index: int) -> dict[str, dict]:
    """position, velocity, acceleration, jerk, elbow_velocity and at_rest of one segment.

    position: worst = |q - centre| / half range of [q_min, q_max] shrunk by the margin.
    velocity: against libfranka's effective limit (FR3: velocity_bounds at the previous row).
    at_rest: stored dq, ddq at the first and last rows and the backward differences at the last
    row, against AT_REST_TOL (the reported limit).
    """
    q = seg.q
    dq, ddq, dddq = differences(q)
    lo = limits.q_min + POSITION_MARGIN_RAD
    hi = limits.q_max - POSITION_MARGIN_RAD
    mid, half = (hi + lo) / 2, (hi - lo) / 2
    prev_q = np.vstack([q[:1], q[:-1]])  # libfranka evaluates FR3 limits at the last command
    v_lo, v_hi = limits.velocity_bounds(prev_q)
    with np.errstate(divide="ignore", invalid="ignore"):
        v_ratio = np.where(dq >= 0, dq / v_hi, dq / v_lo)
    v_ratio = np.where(dq == 0, 0.0, np.nan_to_num(v_ratio, nan=np.inf, posinf=np.inf))
    elbow = limits.cartesian["elbow_velocity"]
    a_max, j_max = limits.ddq_max_effective, limits.dddq_max_effective
    start = np.maximum(np.abs(seg.dq[0]), np.abs(seg.ddq[0]))
    end = np.max(np.abs([seg.dq[-1], seg.ddq[-1], dq[-1], ddq[-1]]), axis=0)
    rest = worst_of(np.stack([start, end]) / AT_REST_TOL, AT_REST_TOL, index)
    rest["at"]["sample"] = 0 if rest["at"]["sample"] == 0 else len(q) - 1
    return {
        "position": worst_of(np.abs(q - mid) / half, np.c_[lo, hi], index),
        "velocity": worst_of(v_ratio, limits.dq_max_effective, index),
        "acceleration": worst_of(np.abs(ddq) / a_max, a_max, index),
        "jerk": worst_of(np.abs(dddq) / j_max, j_max, index),
        "elbow_velocity": worst_of(np.abs(dq[:, ELBOW_JOINT]) / elbow, elbow, index),
        "at_rest": rest,
        "columns": _columns(seg, dq, ddq, limits, index),
    }


def _columns(
    seg: ArmSegment, dq: np.ndarray, ddq: np.ndarray, limits: RobotLimits, index: int
) -> dict:
    """The stored dq, ddq (exported as CSV columns) agree with the positions: within one
    tick's worth of acceleration (for dq) or jerk (for ddq) of the backward differences, so
    a file whose columns are stale, garbage or NaN cannot pass."""
    tol_v = limits.ddq_max_effective * CONTROL_DT
    tol_a = limits.dddq_max_effective * CONTROL_DT
    with np.errstate(invalid="ignore"):
        ratio = np.maximum(np.abs(seg.dq - dq) / tol_v, np.abs(seg.ddq - ddq) / tol_a)
    ratio = np.nan_to_num(ratio, nan=np.inf)
    return worst_of(ratio, {"dq_rad_s": tol_v.tolist(), "ddq_rad_s2": tol_a.tolist()}, index)
