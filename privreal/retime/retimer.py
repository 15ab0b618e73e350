"""Retime a joint path into a rest-to-rest 1 kHz stream a Franka accepts.

toppra gives the near time-optimal profile under velocity and acceleration limits; a chain of
offline ruckig segments between toppra knot states every `knot_spacing_s` adds the jerk limit.
"""

import dataclasses

import numpy as np

from privreal.errors import BadInput
from privreal.retime.ruckig_chain import Knots, make_reachable, sample_chain, solve_chain
from privreal.retime.toppra_profile import path_through, time_optimal
from privreal.robot.limits import RobotLimits
from privreal.trajectory import ARM_DOF, CONTROL_DT, CONTROL_RATE_HZ, ArmSegment

N_REST = 3  # extra at-rest copies of the final state: backward dq, ddq are 0 at the last row
SAME_WAYPOINT_RAD = 1e-9  # consecutive waypoints closer than this (max-norm) are one waypoint
ENVELOPE_PAD_RAD = 0.01  # position padding when bounding FR3 velocity limits over a segment
# toppra plans with these fractions of the chain's velocity and acceleration limits: the
# headroom lets each ruckig segment catch up what the jerk limit costs it (at a velocity limit
# a position deficit could never be recovered and ruckig would take a long detour).
TOPPRA_VELOCITY_SHARE = 0.997
ROUNDING_MARGIN = 1e-6  # ruckig's limits are met to ~1e-10 relative: keep below them at safety 1
DEVIATION_STRIDE = 5  # path deviation is measured every 5 ms (toppra evaluation is slow)
TOPPRA_ACCELERATION_SHARE = 0.99


@dataclasses.dataclass
class RetimeResult:
    """segment: the 1 kHz stream. toppra_duration_s: duration of the toppra profile the chain
    follows (s). path_deviation_rad: max |q - q_toppra| over samples and joints (rad), toppra
    evaluated at the time each sample's ruckig segment maps to. waypoint_times_s: (N,) s from
    the stream's first row, when it passes each input waypoint (the time of the toppra state
    there, mapped as for the deviation), on the 1 ms grid."""

    segment: ArmSegment
    toppra_duration_s: float
    path_deviation_rad: float
    waypoint_times_s: np.ndarray


def dedupe(waypoints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints (N, 7) without consecutive repeats, and the indices (M,) of the rows kept; the
    last row stays exactly waypoints[-1]."""
    keep = [0]
    for i in range(1, len(waypoints)):
        if np.max(np.abs(waypoints[i] - waypoints[keep[-1]])) > SAME_WAYPOINT_RAD:
            keep.append(i)
    out = waypoints[keep].copy()
    if len(out) > 1:
        out[-1] = waypoints[-1]
    return out, np.asarray(keep)


def _path_speed_cap(waypoints: np.ndarray, times_s: np.ndarray):
    """s -> the path speed (joint distance per second, as `path_through` measures s) at which
    the recorded motion went from waypoint to waypoint (M, 7) at times_s (M,) s, constant
    between two waypoints; unbounded between two passed at the same time."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))]
    dt = np.diff(times_s)
    speed = np.divide(np.diff(s), dt, out=np.full(len(dt), np.inf), where=dt > 0)

    def cap(at: float) -> float:
        return float(speed[np.clip(np.searchsorted(s, at, side="right") - 1, 0, len(dt) - 1)])

    return cap


class _Bounds:
    """Joint velocity bounds the retimer plans with, rad/s, from the robot's limits.

    safety scales the limit; a further cap v_lim - a_lim^2 / (2 j_lim) keeps libfranka's
    velocity-dependent acceleration clamp a <= (j_lim / a_lim) (v_lim - v) from ever binding.
    """

    def __init__(self, limits: RobotLimits, safety: float):
        self.limits = limits
        self.safety = safety
        a, j = limits.ddq_max_effective, limits.dddq_max_effective
        self.cap = a**2 / (2 * j)

    def __call__(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.limits.velocity_bounds(q)
        hi = np.maximum(np.minimum(self.safety * hi, hi - self.cap), 0.0)
        lo = np.minimum(np.maximum(self.safety * lo, lo + self.cap), 0.0)
        return lo, hi


def _toppra_bounds(bounds: _Bounds, pad: np.ndarray):
    """TOPPRA_VELOCITY_SHARE of the bounds anywhere within `pad` (7,) rad of q: never above the
    bounds of a ruckig segment through q, whose envelope `_knots` pads by ENVELOPE_PAD_RAD."""

    def velocity(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        share = TOPPRA_VELOCITY_SHARE
        return share * bounds(q - pad)[0], share * bounds(q + pad)[1]

    return velocity


def _knots(traj, waypoints: np.ndarray, bounds: _Bounds, spacing: float) -> Knots:
    duration = traj.duration
    t = np.arange(1, int(duration / spacing) + 1) * spacing
    t = np.r_[t[t < duration - 0.5 * spacing], duration]
    q = traj(t)
    q[-1] = waypoints[-1]
    prev = np.vstack([waypoints[:1], q[:-1]])
    lo = bounds(np.minimum(prev, q) - ENVELOPE_PAD_RAD)[0]
    hi = bounds(np.maximum(prev, q) + ENVELOPE_PAD_RAD)[1]
    return Knots(t=t, q=q, v=traj(t, 1), a=traj(t, 2), v_lo=lo, v_hi=hi)


def _deviation(traj, t_end: np.ndarray, durations: np.ndarray, q: np.ndarray) -> float:
    """Max |q - toppra(t')| over every DEVIATION_STRIDE-th row of q (T, 7).

    t' maps the time within each ruckig segment (durations (S,) s) linearly onto toppra's time
    between its start and end knots (t_end (S,) s)."""
    q = q[::DEVIATION_STRIDE]
    starts = np.r_[0.0, np.cumsum(durations)]
    t = np.arange(len(q)) * CONTROL_DT * DEVIATION_STRIDE
    i = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(durations) - 1)
    t_knot = np.r_[0.0, t_end]
    frac = np.clip((t - starts[i]) / durations[i], 0.0, 1.0)
    t_ref = t_knot[i] + frac * (t_knot[i + 1] - t_knot[i])
    return float(np.max(np.abs(q - traj(t_ref))))


def _stream_times(tau: np.ndarray, t_end: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """Stream times (s, rounded to 1 ms) of toppra times tau: the inverse of `_deviation`'s map
    (ruckig segment k runs toppra's time from knot k to knot k + 1, t_end (S,) s, linearly)."""
    t_knot = np.r_[0.0, t_end]
    starts = np.r_[0.0, np.cumsum(durations)]
    i = np.clip(np.searchsorted(t_knot, tau, side="right") - 1, 0, len(durations) - 1)
    span = t_knot[i + 1] - t_knot[i]
    frac = np.clip(np.divide(tau - t_knot[i], span, out=np.zeros_like(tau), where=span > 0), 0, 1)
    ticks = np.round((starts[i] + frac * durations[i]) / CONTROL_DT)
    return ticks / CONTROL_RATE_HZ  # 3.772, not 3.7720000000000002


def retime(
    waypoints: np.ndarray,
    limits: RobotLimits,
    safety: float = 0.5,
    knot_spacing_s: float = 0.02,
    gridpoints: int | None = None,
    waypoint_times_s: np.ndarray | None = None,
) -> RetimeResult:
    """Retime waypoints (N, 7) rad into a rest-to-rest 1 kHz stream.

    safety: fraction (0, 1] of libfranka's effective velocity, acceleration and jerk limits
    used. knot_spacing_s: toppra time between ruckig knots, s. gridpoints: toppra stages
    (default 10 per waypoint interval, 500 .. 1000). waypoint_times_s: (N,) s, when a recorded
    motion passed each waypoint: the stream then never goes faster along the path than it
    did (a push keeps the pace the box moved at); None: as fast as the limits allow. The
    stream starts exactly at waypoints[0] and ends at rest at waypoints[-1]; its backward
    differences at 1 ms obey the limits.
    """
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[1] != ARM_DOF or len(waypoints) == 0:
        raise BadInput(f"waypoints must have shape (N, {ARM_DOF}), got {waypoints.shape}")
    if not np.all(np.isfinite(waypoints)):
        raise BadInput("waypoints contain NaN or infinite values; clean the path first")
    if not 0.0 < safety <= 1.0:
        raise BadInput(f"safety must be in (0, 1], got {safety}")
    if waypoint_times_s is not None:
        waypoint_times_s = np.asarray(waypoint_times_s, dtype=float)
        if waypoint_times_s.shape != (len(waypoints),) or np.any(np.diff(waypoint_times_s) < 0):
            raise BadInput(
                f"waypoint_times_s must be {len(waypoints)} non-decreasing times, got "
                f"shape {waypoint_times_s.shape}"
            )
    path_wp, kept = dedupe(waypoints)
    # Row of path_wp each input waypoint lies at (a repeat at the row it repeats).
    at_row = np.searchsorted(kept, np.arange(len(waypoints)), side="right") - 1
    times = None if waypoint_times_s is None else waypoint_times_s[kept]
    if len(path_wp) == 1:
        q = np.repeat(waypoints[:1], N_REST + 1, axis=0)
        seg = ArmSegment(q=q, dq=np.zeros_like(q), ddq=np.zeros_like(q))
        return RetimeResult(seg, 0.0, 0.0, np.zeros(len(waypoints)))
    if len(path_wp) == 2:
        path_wp = np.vstack([path_wp[0], path_wp.mean(axis=0), path_wp[1]])
        times = None if times is None else np.r_[times[0], times.mean(), times[1]]
        at_row *= 2
    bounds = _Bounds(limits, safety)
    a_max = safety * (1 - ROUNDING_MARGIN) * limits.ddq_max_effective
    j_max = safety * (1 - ROUNDING_MARGIN) * limits.dddq_max_effective
    if gridpoints is None:
        gridpoints = int(np.clip(10 * (len(path_wp) - 1), 500, 1000))
    if limits.velocity_model is None:
        velocity = TOPPRA_VELOCITY_SHARE * bounds(limits.q_min)[1]
    else:  # a segment spans at most v * knot_spacing_s
        pad = ENVELOPE_PAD_RAD + safety * limits.velocity_model.vmax * knot_spacing_s
        velocity = _toppra_bounds(bounds, pad)
    traj = time_optimal(
        path_through(path_wp),
        velocity,
        TOPPRA_ACCELERATION_SHARE * a_max,
        gridpoints,
        None if times is None else _path_speed_cap(path_wp, times),
    )
    knots = _knots(traj, path_wp, bounds, knot_spacing_s)
    make_reachable(knots, a_max, j_max)
    chain, ends = solve_chain(path_wp[0], knots, a_max, j_max)
    q, dq, ddq = sample_chain(chain, CONTROL_DT, N_REST)
    durations = np.array([c.duration for c in chain])
    seg = ArmSegment(q=q, dq=dq, ddq=ddq)
    s_rows = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path_wp, axis=0), axis=1))]
    tau = traj.time_at(s_rows[at_row])
    return RetimeResult(
        segment=seg,
        toppra_duration_s=float(traj.duration),
        path_deviation_rad=_deviation(traj, knots.t[ends], durations, q),
        waypoint_times_s=_stream_times(tau, knots.t[ends], durations),
    )


def retime_path(waypoints: np.ndarray, limits: RobotLimits, safety: float = 0.5) -> ArmSegment:
    """The 1 kHz stream of `retime` (see there): q, dq, ddq (T, 7) rad, rad/s, rad/s^2."""
    return retime(waypoints, limits, safety).segment
