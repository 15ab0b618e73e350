"""Time-optimal path parametrization (toppra) under joint velocity and acceleration limits."""

from collections.abc import Callable

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint
from toppra.algorithm.algorithm import ParameterizationReturnCode
from toppra.parametrizer import ParametrizeConstAccel

from privreal.errors import RetimeFailed

toppra.setup_logging("WARNING")

# Added to a speed cap's joint bounds: a joint with dq/ds = 0 keeps a bound toppra can meet.
CAP_FLOOR_RAD_S = 1e-6

VelocityBounds = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def path_through(waypoints: np.ndarray) -> toppra.SplineInterpolator:
    """Cubic spline through waypoints (N, 7) rad, parametrized by cumulative joint distance (rad).

    Consecutive waypoints must differ (see `dedupe`).
    """
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))]
    bc = "natural" if len(waypoints) > 2 else "clamped"
    return toppra.SplineInterpolator(s, waypoints, bc_type=bc)


class TimedPath(ParametrizeConstAccel):
    """toppra's constant-acceleration trajectory (callable as traj(t, order)), which also
    says when it reaches a path position."""

    def __init__(self, path, gridpoints: np.ndarray, velocities: np.ndarray):
        super().__init__(path, gridpoints, velocities)
        self._grid_s = np.asarray(gridpoints, dtype=float)
        v = np.asarray(velocities, dtype=float)
        # Constant acceleration between gridpoints: dt = 2 ds / (v_i + v_i+1).
        self._grid_t = np.r_[0.0, np.cumsum(2 * np.diff(self._grid_s) / (v[:-1] + v[1:]))]

    def time_at(self, s: np.ndarray) -> np.ndarray:
        """Times (s) at which the trajectory passes path positions s (rad of joint distance),
        linear between gridpoints."""
        return np.interp(s, self._grid_s, self._grid_t)


def time_optimal(
    path: toppra.SplineInterpolator,
    velocity_bounds: VelocityBounds | np.ndarray,
    acc_max: np.ndarray,
    gridpoints: int,
    path_speed_cap: Callable[[float], float] | None = None,
):
    """Time-optimal rest-to-rest toppra trajectory along `path`.

    velocity_bounds: either a (7,) symmetric limit (rad/s) or a function q (7,) -> (lower,
    upper) rad/s for position-dependent limits (FR3). acc_max: (7,) rad/s^2. gridpoints: number
    of toppra stages. path_speed_cap: s -> the largest path speed ds/dt (rad/s of joint
    distance) allowed at s, as the joint bounds |dq/ds| * cap (None: no cap). Uses
    ParametrizeConstAccel so the acceleration between gridpoints is the one toppra planned.
    Returns a TimedPath.
    """
    if callable(velocity_bounds):
        robot = velocity_bounds
    else:
        robot = lambda q: (-velocity_bounds, velocity_bounds)  # noqa: E731
    if callable(velocity_bounds) or path_speed_cap is not None:

        def vlim(s: float) -> np.ndarray:
            lo, hi = robot(path(s))
            if path_speed_cap is not None:
                cap = np.abs(path(s, 1)) * path_speed_cap(s) + CAP_FLOOR_RAD_S
                lo, hi = np.maximum(lo, -cap), np.minimum(hi, cap)
            return np.c_[lo, hi]

        vel = toppra.constraint.JointVelocityConstraintVarying(vlim)
    else:
        vel = toppra.constraint.JointVelocityConstraint(np.c_[-velocity_bounds, velocity_bounds])
    acc = toppra.constraint.JointAccelerationConstraint(np.c_[-acc_max, acc_max])
    grid = np.linspace(path.path_interval[0], path.path_interval[1], gridpoints + 1)
    algo = toppra.algorithm.TOPPRA(
        [vel, acc], path, gridpoints=grid, parametrizer="ParametrizeConstAccel"
    )
    algo.compute_parameterization(0.0, 0.0)
    data = algo.problem_data
    if data.return_code != ParameterizationReturnCode.Ok:
        raise RetimeFailed("toppra found no time parametrization; check the waypoints and limits")
    return TimedPath(path, data.gridpoints, data.sd_vec)
