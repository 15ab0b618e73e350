"""Regenerate tests/golden/: a tiny trajectory library and its franka-csv export.

Run `python scripts/regen_golden.py` after an intended change of the library or export
format, then review the diff of tests/golden/ and commit it. tests/test_export.py checks the
committed files against what this script produces.

The golden trajectory is analytic (septic rest-to-rest polynomials sampled at 1 kHz), so it
does not change when the retimer does: two short Panda moves with a grasp between them, the
fingers narrowing during the first. tests/golden/traj_format1.mcap is the library as format
version 1 wrote it (no timed gripper actions), kept to show that it still reads.
"""

import argparse
from pathlib import Path

import numpy as np

from privreal.io.franka_csv import export_franka_csv
from privreal.io.library import write_library
from privreal.robot.limits import load_limits
from privreal.trajectory import ArmSegment, GripperAction, Library, Trajectory

GOLDEN_DIR = Path(__file__).resolve().parents[1] / "tests" / "golden"
HOME_Q = np.array([0.0, 0.0, 0.0, -1.5708, 0.0, 1.5708, -0.7853])  # rad
HOLD_SAMPLES = 2  # rows repeated at the end of a move


def septic_segment(
    q0: np.ndarray, q1: np.ndarray, duration_ms: int, payload_kg: float = 0.0
) -> ArmSegment:
    """Rest-to-rest move q0 -> q1 (rad, shape (7,)) along s(tau) = 35 tau^4 - 84 tau^5 +
    70 tau^6 - 20 tau^7 over duration_ms + 1 samples at 1 ms, then HOLD_SAMPLES more at
    exactly q1, so that the controller's backward differences (velocity, acceleration) are
    zero at the last row too. Peaks: |dq| = 2.1875 d/T, |ddq| = 7.513 d/T^2,
    |dddq| = 52.5 d/T^3 with d = q1 - q0 and T the duration."""
    tau = np.r_[np.arange(duration_ms + 1), [duration_ms] * HOLD_SAMPLES][:, None] / duration_ms
    T = duration_ms / 1000
    d = np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float)
    s = 35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7
    ds = 140 * tau**3 - 420 * tau**4 + 420 * tau**5 - 140 * tau**6
    dds = 420 * tau**2 - 1680 * tau**3 + 2100 * tau**4 - 840 * tau**5
    q = q0 + s * d
    q[-1 - HOLD_SAMPLES :] = q1
    return ArmSegment(q=q, dq=ds * d / T, ddq=dds * d / T**2, payload_kg=payload_kg)


def golden_provenance() -> dict:
    """Fixed provenance (no version or time stamps, so the golden files are reproducible)."""
    return {
        "privreal_version": "golden",
        "checkpoint_sha256": "0" * 64,
        "seed": 0,
        "randomization": {},
        "robot": "panda",
        "limits": load_limits("panda").to_dict(),
        # the table check runs on the golden export too, with the scene table's footprint
        "table_z_m": 0.0,
        "table_xy_bounds_m": [0.2, 0.8, -0.25, 0.25],
    }


def golden_library() -> Library:
    """One trajectory: a 0.2 s reach narrowing the fingers to 6 cm from 0.1 s on, a grasp,
    a 0.15 s lift with a 0.3 kg payload, an open."""
    reach = HOME_Q + np.array([0.02, 0.015, -0.02, 0.02, -0.02, 0.03, 0.03])
    lift = reach + np.array([0.0, -0.01, 0.0, 0.01, 0.0, -0.01, 0.0])
    approach = septic_segment(HOME_Q, reach, 200)
    approach.gripper_actions = [GripperAction("move", width_m=0.06, speed_mps=0.1, at_s=0.1)]
    traj = Trajectory(
        id="golden_000",
        object_pose=(0.5, 0.0, 0.25),
        start_q=HOME_Q.copy(),
        steps=[
            approach,
            GripperAction("grasp", width_m=0.05, speed_mps=0.05, force_n=20.0),
            septic_segment(reach, lift, 150, payload_kg=0.3),
            GripperAction("move", width_m=0.08, speed_mps=0.1),
        ],
        replay_success_rate=1.0,
        info={"seed": 0, "source": "scripts/regen_golden.py"},
    )
    return Library(trajectories=[traj], provenance=golden_provenance())


def regenerate(out_dir: Path) -> None:
    """Write out_dir/traj.mcap and its export out_dir/franka_csv/."""
    library = golden_library()
    write_library(out_dir / "traj.mcap", library)
    export_franka_csv(
        library.trajectories[0], load_limits("panda"), out_dir / "franka_csv", library.provenance
    )


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    regenerate(GOLDEN_DIR)
    print(f"wrote {GOLDEN_DIR}")
