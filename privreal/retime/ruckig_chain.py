"""A chain of offline ruckig state-to-state segments through toppra knot states, sampled at 1 kHz.

Each segment goes from the state ruckig actually reached at the end of the previous one to the
next knot (position, velocity, acceleration of the toppra profile), with `minimum_duration` equal
to toppra's time between the knots, so the chain follows toppra in time and in space while
ruckig keeps velocity, acceleration and jerk inside their limits at every instant. Backward
differences of samples of such a motion are averages of its derivatives, so they obey the same
limits. Intermediate ruckig waypoints are never used (the open version calls a cloud API).
"""

import dataclasses
from itertools import accumulate

import numpy as np
import ruckig

from privreal.errors import RetimeFailed


@dataclasses.dataclass
class Knots:
    """Target states of the chain. t: (K,) s; q, v, a: (K, 7) rad, rad/s, rad/s^2.

    v_lo, v_hi: (K, 7) velocity bounds of the segment that ends at each knot, rad/s.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    v_lo: np.ndarray
    v_hi: np.ndarray


def make_reachable(knots: Knots, a_max: np.ndarray, j_max: np.ndarray) -> None:
    """Clamp knot states in place so that a jerk-limited motion can pass through them.

    Velocity inside the bounds of both adjacent segments; |a| <= a_max; and |a| <= sqrt(2 j d)
    with d the distance of v to the nearer bound: a motion with |jerk| <= j through (v, a) has
    velocity v + a|a| / (2 j) just after (and v - a|a| / (2 j) just before) the knot.
    """
    lo = np.minimum(knots.v_lo, 0.0)
    hi = np.maximum(knots.v_hi, 0.0)
    lo[:-1] = np.maximum(lo[:-1], lo[1:])
    hi[:-1] = np.minimum(hi[:-1], hi[1:])
    knots.v = np.clip(knots.v, lo, hi)
    room = np.minimum(hi - knots.v, knots.v - lo)
    a_reach = np.sqrt(2.0 * j_max * np.maximum(room, 0.0)) * (1.0 - 1e-6)  # ruckig rounds
    knots.a = np.clip(knots.a, -np.minimum(a_max, a_reach), np.minimum(a_max, a_reach))
    knots.v[-1] = 0.0
    knots.a[-1] = 0.0


MAX_STRETCH = 1.2  # a segment may take this times toppra's time between its knots
MAX_SKIP = 8  # knots a segment may pass over when the next one is not reachable in time


def solve_chain(
    q0: np.ndarray, knots: Knots, a_max: np.ndarray, j_max: np.ndarray
) -> tuple[list[ruckig.Trajectory], np.ndarray]:
    """Offline ruckig trajectories from rest at q0 (7,) rad through the knots.

    Each segment starts from the state ruckig reached at the end of the previous one and aims
    at the next knot; when that takes more than MAX_STRETCH times toppra's time (a knot state
    no jerk-limited motion reaches in time), it aims at a later knot instead, up to MAX_SKIP
    knots on, keeping the least stretched. Returns the trajectories and the knot index each one
    ends at, shape (S,).
    """
    dof = len(q0)
    otg = ruckig.Ruckig(dof)
    inp = ruckig.InputParameter(dof)
    inp.max_acceleration = a_max
    inp.max_jerk = j_max
    inp.current_position, inp.current_velocity, inp.current_acceleration = (
        q0,
        np.zeros(dof),
        np.zeros(dof),
    )
    t_knot = np.r_[0.0, knots.t]
    out, ends = [], []
    i = 0  # knot index (into t_knot) of the current state
    while i < len(knots.t):
        best = None
        for k in range(i + 1, min(i + 1 + MAX_SKIP, len(knots.t) + 1)):
            inp.min_velocity = knots.v_lo[i:k].max(axis=0)  # tightest bounds of the
            inp.max_velocity = knots.v_hi[i:k].min(axis=0)  # knot intervals it spans
            traj = _solve(otg, inp, knots, k - 1, t_knot[k] - t_knot[i])
            stretch = traj.duration / (t_knot[k] - t_knot[i])
            if best is None or stretch < best[0]:
                best = (stretch, k, traj)
            if stretch <= MAX_STRETCH:
                break
        _, i, traj = best
        out.append(traj)
        ends.append(i - 1)
        p, v, a = traj.at_time(traj.duration)
        inp.current_position, inp.current_velocity, inp.current_acceleration = p, v, a
    return out, np.asarray(ends)


def _solve(
    otg: ruckig.Ruckig, inp: ruckig.InputParameter, knots: Knots, k: int, duration: float
) -> ruckig.Trajectory:
    """Ruckig trajectory from inp's current state to knot k, at least `duration` s long."""
    inp.target_position = knots.q[k]
    inp.target_velocity = knots.v[k]
    inp.target_acceleration = knots.a[k]
    inp.minimum_duration = duration
    traj = ruckig.Trajectory(len(knots.q[k]))
    result = otg.calculate(inp, traj)
    if result != ruckig.Result.Working:
        raise RetimeFailed(f"ruckig failed towards knot {k} ({result}); lower the safety factor")
    return traj


def _pieces(trajs: list[ruckig.Trajectory], dof: int) -> list[np.ndarray]:
    """Constant-jerk pieces per joint: arrays (P, 5) of (t_start, p, v, a, j), global time.

    Time-synchronized profiles of all joints end together at each segment's duration, so the
    pieces of consecutive segments abut; a last piece holds the final state. Pieces of zero
    duration are kept: searchsorted never selects them.
    """
    rows: list[list] = [[] for _ in range(dof)]
    t0 = 0.0
    for traj in trajs:
        for d, prof in enumerate(traj.profiles[0]):
            brake = prof.brake
            t = t0
            if brake.duration > 0:
                for k in range(2):
                    rows[d].append((t, brake.p[k], brake.v[k], brake.a[k], brake.j[k]))
                    t += brake.t[k]
            start = list(accumulate(prof.t[:6], initial=t))
            rows[d].extend(zip(start, prof.p[:7], prof.v[:7], prof.a[:7], prof.j, strict=True))
        t0 += traj.duration
    for d, prof in enumerate(trajs[-1].profiles[0]):
        rows[d].append((t0, prof.p[7], 0.0, 0.0, 0.0))  # hold the final state at rest
    return [np.asarray(r) for r in rows]


def sample_chain(
    trajs: list[ruckig.Trajectory], dt: float, n_rest: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample the chain at t = k * dt, k = 0 .. ceil(duration / dt) + n_rest.

    Returns q, dq, ddq of shape (T, 7) (rad, rad/s, rad/s^2): exact values of the continuous
    motion; after its end the final state is held.
    """
    dof = trajs[0].degrees_of_freedom
    duration = sum(traj.duration for traj in trajs)
    n = int(np.ceil(duration / dt - 1e-9)) + n_rest + 1
    t = np.arange(n) * dt
    q, dq, ddq = (np.empty((n, dof)) for _ in range(3))
    for d, pc in enumerate(_pieces(trajs, dof)):
        idx = np.searchsorted(pc[:, 0], t, side="right") - 1
        tau = t - pc[idx, 0]
        p0, v0, a0, j = pc[idx, 1], pc[idx, 2], pc[idx, 3], pc[idx, 4]
        q[:, d] = p0 + tau * (v0 + tau * (a0 / 2 + tau * j / 6))
        dq[:, d] = v0 + tau * (a0 + tau * j / 2)
        ddq[:, d] = a0 + tau * j
    return q, dq, ddq
