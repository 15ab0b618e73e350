"""The trajectory library's data model, shared by distill, validate, export and select.

A real Franka moves its arm and its gripper with separate commands, so a trajectory is an
ordered list of steps: arm segments (1 kHz joint streams, rest to rest) and gripper actions.
"""

import dataclasses
from typing import Literal

import numpy as np

from privreal.errors import BadInput

ARM_DOF = 7
CONTROL_DT = 1e-3  # s, the Franka's command period


@dataclasses.dataclass
class ArmSegment:
    """One rest-to-rest arm motion sampled on an exact 1 kHz grid.

    q, dq, ddq: joint positions, velocities, accelerations, shape (T, 7), rad, rad/s, rad/s^2.
    Row i is at t = i * 1 ms. payload_kg: mass held in the hand during the segment (kg).
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    payload_kg: float = 0.0
    type: Literal["arm"] = "arm"

    @property
    def duration_s(self) -> float:
        return (len(self.q) - 1) * CONTROL_DT


@dataclasses.dataclass
class GripperAction:
    """A Franka Hand command between arm segments.

    action: 'move' (to a width) or 'grasp' (close on an object with a force).
    width_m: target opening (0 .. 0.08 m); speed_mps: finger speed; force_n: grasp force.
    """

    action: Literal["move", "grasp"]
    width_m: float
    speed_mps: float
    force_n: float = 0.0
    type: Literal["gripper"] = "gripper"

    def to_dict(self) -> dict:
        """The step as written in a library and a plan (this key order)."""
        return {
            "type": self.type,
            "action": self.action,
            "width_m": self.width_m,
            "speed_mps": self.speed_mps,
            "force_n": self.force_n,
        }


Step = ArmSegment | GripperAction


@dataclasses.dataclass
class Trajectory:
    """One distilled trajectory.

    id: unique within a library. object_pose: initial (x, y, yaw) of the box in the robot base
    frame (m, m, rad). start_q: (7,) configuration the first segment starts from, rad.
    checks: name -> {"ok", "worst", "limit"} from the checker. replay_success_rate: fraction of
    perturbed open-loop replays that succeeded (None when not replayed). info: rollout details
    (seed, randomization drawn, contact events).
    """

    id: str
    object_pose: tuple[float, float, float]
    start_q: np.ndarray
    steps: list[Step]
    checks: dict[str, dict] = dataclasses.field(default_factory=dict)
    replay_success_rate: float | None = None
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def arm_segments(self) -> list[ArmSegment]:
        return [s for s in self.steps if isinstance(s, ArmSegment)]


@dataclasses.dataclass
class Library:
    """A trajectory library, as stored in traj.mcap. provenance: version, checkpoint sha256,
    seed, randomization, robot and limits used, resolved config."""

    trajectories: list[Trajectory]
    provenance: dict

    def get(self, trajectory_id: str) -> Trajectory:
        for traj in self.trajectories:
            if traj.id == trajectory_id:
                return traj
        known = ", ".join(t.id for t in self.trajectories) or "none"
        raise BadInput(f"no trajectory {trajectory_id!r} in the library (ids: {known})")

    def most_robust(self) -> Trajectory:
        """The trajectory with the highest replay success rate (ties: first in file)."""
        return max(self.trajectories, key=lambda t: t.replay_success_rate or 0.0)
