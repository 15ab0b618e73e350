"""Split a rollout into rest-to-rest arm paths and gripper actions, as a real Franka runs it.

The gripper is closed when its commanded per-finger opening is below half-open (0.02 m);
every change of that state is a gripper event. Between events the arm path is one segment.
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
    """A dense arm path q (T, 7) rad sampled every dt_s, with the payload held (kg)."""

    q: np.ndarray
    dt_s: float
    payload_kg: float


def segment_rollout(
    r: Rollout, start_q: np.ndarray, grasp_force_n: float, finger_speed_mps: float
) -> list[PathPiece | GripperAction]:
    """Steps: [start_q -> first pose], then arm paths separated by gripper actions."""
    closed = r.finger_target < HALF_OPEN_M  # per control step
    events = np.flatnonzero(np.diff(closed.astype(int))) + 1  # control steps where it flips
    steps: list[PathPiece | GripperAction] = [
        PathPiece(q=np.vstack([start_q, r.q[0]]), dt_s=r.dt_s, payload_kg=0.0)
    ]
    mass = r.randomization.get("object_mass_kg", 0.0)
    bounds = [0, *events.tolist(), len(closed)]
    grasps = [e for e in r.contact_events if e["kind"] == "grasp"]
    holding = False
    for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        if k > 0:
            if closed[a]:
                # Width the fingers settled at after closing (end of this closed phase).
                end_row = min(b * r.substeps, len(r.fingers) - 1)
                width = float(r.fingers[end_row].sum())
                holding = any(e["first"] < b and e["last"] >= a for e in grasps)
                steps.append(
                    GripperAction(
                        "grasp" if holding else "move",
                        width_m=width,
                        speed_mps=2 * finger_speed_mps,
                        force_n=grasp_force_n if holding else 0.0,
                    )
                )
            else:
                holding = False
                # Open to the widest the policy commanded in this open phase (the target at
                # the flip itself has only just crossed half-open).
                width = float(2 * r.finger_target[a:b].max())
                steps.append(GripperAction("move", width_m=width, speed_mps=2 * finger_speed_mps))
        rows = r.q[a * r.substeps : b * r.substeps + 1]
        if len(rows) >= 2:
            steps.append(PathPiece(q=rows, dt_s=r.dt_s, payload_kg=mass if holding else 0.0))
    return steps
