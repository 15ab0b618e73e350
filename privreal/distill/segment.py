"""Turn a rollout into arm paths with the gripper actions issued along them, as a Franka runs it.

The gripper is closed when its commanded per-finger opening is below half-open (0.02 m);
every change of that state is a gripper action. The policy's gripper command is binary and
the commanded opening ramps toward it at the gripper's speed, so the action is issued where
that ramp began, while the arm moves on: holding the arm still at the actions (rest-to-rest
segments between them) makes pivot-grasp's recorded joints replay to no success, issuing them
along the motion to what the rollout did (docs/RESULTS.md, section 40).
A closing is a grasp (libfranka's `Gripper::grasp`, squeezing with a force) only where both
pads held the object during the closed phase; a closing on nothing (pivot-grasp's policy
narrows its fingers before it tips the box) is a move to the width the fingers settled at,
as `Gripper::move` would do it: a grasp there would squeeze the fingers shut.
"""

import dataclasses

import numpy as np

from privreal.distill.rollout import Rollout
from privreal.trajectory import GripperAction

HALF_OPEN_M = 0.02


@dataclasses.dataclass
class PathPiece:
    """A dense arm path q (T, 7) rad sampled every dt_s, the payload held on it (kg: the
    object's mass if it is grasped anywhere along it), and the gripper actions issued along
    it as (row of q, action), in time order."""

    q: np.ndarray
    dt_s: float
    payload_kg: float
    gripper: list[tuple[int, GripperAction]] = dataclasses.field(default_factory=list)


def segment_rollout(
    r: Rollout, start_q: np.ndarray, grasp_force_n: float, finger_speed_mps: float
) -> list[PathPiece]:
    """Two paths: start_q -> the rollout's first pose, then the rollout's own path with its
    gripper actions."""
    closed = r.finger_target < HALF_OPEN_M  # per control step
    flips = np.flatnonzero(np.diff(closed.astype(int))) + 1  # control steps where it flips
    starts = [_ramp_start(r.finger_target, f) for f in flips]  # where each action is issued
    ends = [*flips[1:].tolist(), len(closed)]  # end of each phase
    grasps = [e for e in r.contact_events if e["kind"] == "grasp"]
    speed = 2 * finger_speed_mps  # opening speed, both fingers
    actions: list[tuple[int, GripperAction]] = []
    held = False
    for k, (flip, end) in enumerate(zip(flips.tolist(), ends, strict=True)):
        if closed[flip]:
            # Width the fingers settled at: where the next action began (or the end).
            settled = starts[k + 1] if k + 1 < len(starts) else len(closed)
            width = max(0.0, float(r.fingers[min(settled * r.substeps, len(r.fingers) - 1)].sum()))
            grasp = any(e["first"] < end and e["last"] >= flip for e in grasps)
            held |= grasp
            action = GripperAction(
                "grasp" if grasp else "move",
                width_m=width,
                speed_mps=speed,
                force_n=grasp_force_n if grasp else 0.0,
            )
        else:
            # Open to the widest the policy commanded in this open phase.
            width = float(2 * r.finger_target[flip:end].max())
            action = GripperAction("move", width_m=width, speed_mps=speed)
        row = int(starts[k]) * r.substeps
        actions.append((max(row, actions[-1][0] if actions else 0), action))
    mass = r.randomization.get("object_mass_kg", 0.0)
    return [
        PathPiece(q=np.vstack([start_q, r.q[0]]), dt_s=r.dt_s, payload_kg=0.0),
        PathPiece(q=r.q, dt_s=r.dt_s, payload_kg=mass if held else 0.0, gripper=actions),
    ]


def _ramp_start(target: np.ndarray, flip: int) -> int:
    """The control step where the commanded opening target (C,) m began the monotone ramp
    that crosses half-open at `flip`."""
    direction = np.sign(target[flip] - target[flip - 1])
    k = flip
    while k > 0 and np.sign(target[k] - target[k - 1]) == direction:
        k -= 1
    return k if k == 0 else k + 1  # step 0's ramp may have begun from the initial opening
