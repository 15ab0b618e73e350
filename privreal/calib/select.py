"""Choose the trajectory to replay for a measured box pose.

A trajectory is a candidate when its initial object pose is within max_distance_m (in x, y)
and max_yaw_deg (yaw modulo the box's half turn, in [-90, 90) deg) of the measured pose.
Among candidates the most robust one wins: the highest replay_success_rate (trajectories
never replayed rank below any measured rate), then the smallest combined distance
    distance = position_m + yaw_weight_m_per_rad * |yaw difference, rad|.
"""

import dataclasses
import math
import shlex

from privreal.trajectory import Library, Trajectory, fold_box_yaw


@dataclasses.dataclass
class Match:
    """A trajectory and how far its initial object pose is from the measured one:
    position_m (x, y) m, yaw_deg (signed, trajectory minus measured), distance (see above)."""

    trajectory: Trajectory
    position_m: float
    yaw_deg: float
    distance: float

    def summary(self) -> dict:
        return {
            "trajectory": self.trajectory.id,
            "object_pose": list(self.trajectory.object_pose),
            "replay_success_rate": self.trajectory.replay_success_rate,
            "position_m": self.position_m,
            "yaw_deg": self.yaw_deg,
            "distance": self.distance,
        }


@dataclasses.dataclass
class Selection:
    """chosen: the trajectory to replay, or None. nearest: the closest trajectory by combined
    distance, chosen or not (None for an empty library). candidates: how many were close."""

    chosen: Match | None
    nearest: Match | None
    candidates: int


def match(traj: Trajectory, pose: tuple[float, float, float], yaw_weight_m_per_rad: float) -> Match:
    """How far `traj` starts from `pose` (x, y, yaw), m, m, rad."""
    tx, ty, tyaw = traj.object_pose
    position = math.hypot(tx - pose[0], ty - pose[1])
    dyaw = fold_box_yaw(tyaw - pose[2])
    return Match(traj, position, math.degrees(dyaw), position + yaw_weight_m_per_rad * abs(dyaw))


def select_trajectory(
    library: Library,
    pose: tuple[float, float, float],
    max_distance_m: float = 0.02,
    max_yaw_deg: float = 10.0,
    yaw_weight_m_per_rad: float = 0.1,
) -> Selection:
    """The most robust trajectory of `library` that starts close enough to `pose`."""
    matches = [match(t, pose, yaw_weight_m_per_rad) for t in library.trajectories]
    close = [m for m in matches if m.position_m <= max_distance_m and abs(m.yaw_deg) <= max_yaw_deg]

    def robustness(m: Match) -> tuple[float, float]:
        rate = m.trajectory.replay_success_rate
        return (-1.0 if rate is None else rate, -m.distance)

    chosen = max(close, key=robustness) if close else None
    nearest = min(matches, key=lambda m: m.distance) if matches else None
    return Selection(chosen, nearest, len(close))


def distill_command(
    library: Library,
    pose: tuple[float, float, float],
    max_distance_m: float = 0.02,
    max_yaw_deg: float = 10.0,
) -> str:
    """The `privreal distill` command line that makes trajectories for `pose`, from the
    library's provenance (its checkpoint and robot) where recorded, with the yaw folded into
    [-pi/2, pi/2) (a half-turned box is the same box; the policies trained near yaw 0).

    Its pose randomization spans half of the selection's tolerances around `pose` (x and y
    each within max_distance_m / 2, so at most 0.71 max_distance_m away; yaw within
    max_yaw_deg / 2), so every trajectory it writes is close enough to be selected. Its 32
    rollouts (the demo's; distill's default is 256) fill most of the library's 16 places in
    a tenth of the time."""
    checkpoint = library.provenance.get("checkpoint", "CHECKPOINT")
    robot = library.provenance.get("robot", "panda")
    x, y, yaw = (f"{v:.4f}" for v in (pose[0], pose[1], fold_box_yaw(pose[2])))
    spread = f"{max_distance_m / 2:.4f},{math.radians(max_yaw_deg) / 2:.4f}"
    out = f"traj_{x}_{y}_{yaw}.mcap".replace("-", "m")
    return shlex.join(
        [
            "privreal",
            "distill",
            str(checkpoint),
            "--episodes",
            "32",
            "--object-pose",
            f"{x},{y},{yaw}",
            "--pose-spread",
            spread,
            "--robot",
            str(robot),
            "--out",
            out,
        ]
    )
