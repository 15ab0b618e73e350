"""The trajectory library's data model, shared by distill, validate, export and select.

A real Franka moves its arm and its gripper with separate commands, so a trajectory is an
ordered list of steps: arm segments (1 kHz joint streams, rest to rest) and gripper actions.
A gripper action is either a step of its own (the arm at rest) or timed within an arm segment:
issued at `at_s` into the segment while the arm moves, from a second thread of control
(libfranka's `Gripper` is its own connection; privreal.robot.runner uses a process, since
pylibfranka's blocking gripper calls hold Python's GIL). A policy that narrows its fingers or grasps
while its arm moves (pivot-grasp tips the box so) needs the second kind.
"""

import dataclasses
import math
from typing import Literal

import numpy as np

from privreal.errors import BadInput

ARM_DOF = 7
CONTROL_RATE_HZ = 1000  # the Franka's command rate (libfranka's 1 kHz loop)
CONTROL_DT = 1 / CONTROL_RATE_HZ  # s


def fold_box_yaw(yaw_rad: float) -> float:
    """The box's yaw in [-pi/2, pi/2), rad: a cuboid lying on the table is the same after a
    half turn about the vertical, so a pose and its half-turned twin are one pose."""
    return (yaw_rad + math.pi / 2) % math.pi - math.pi / 2


@dataclasses.dataclass
class ArmSegment:
    """One rest-to-rest arm motion sampled on an exact 1 kHz grid.

    q, dq, ddq: joint positions, velocities, accelerations, shape (T, 7), rad, rad/s, rad/s^2.
    Row i is at t = i * 1 ms. payload_kg: mass held in the hand during the segment, or from its
    timed grasp on (kg; the checks assume it for the whole segment). gripper_actions: actions
    issued during the motion, in time order, each with its `at_s`.
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    payload_kg: float = 0.0
    gripper_actions: list["GripperAction"] = dataclasses.field(default_factory=list)
    type: Literal["arm"] = "arm"

    @property
    def duration_s(self) -> float:
        return (len(self.q) - 1) / CONTROL_RATE_HZ  # 3.772, not 3.7720000000000002


@dataclasses.dataclass
class GripperAction:
    """A Franka Hand command.

    action: 'move' (to a width) or 'grasp' (close on an object with a force).
    width_m: target opening (0 .. 0.08 m); speed_mps: opening speed, m/s; force_n: grasp
    force, N. at_s: None for a step of its own between arm segments; else the time into its
    arm segment (s, on the 1 ms grid) at which it is issued.
    """

    action: Literal["move", "grasp"]
    width_m: float
    speed_mps: float
    force_n: float = 0.0
    at_s: float | None = None
    type: Literal["gripper"] = "gripper"

    def to_dict(self) -> dict:
        """The action as written in a library and a plan (this key order; at_s only when
        timed)."""
        out = {
            "type": self.type,
            "action": self.action,
            "width_m": self.width_m,
            "speed_mps": self.speed_mps,
            "force_n": self.force_n,
        }
        return out if self.at_s is None else {**out, "at_s": self.at_s}

    @classmethod
    def from_dict(cls, d: dict) -> "GripperAction":
        """Inverse of to_dict (KeyError/TypeError on a malformed dict)."""
        return cls(d["action"], d["width_m"], d["speed_mps"], d["force_n"], d.get("at_s"))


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
