"""Trajectory selection on libraries built in memory."""

import math

import numpy as np

from privreal.calib.select import distill_command, select_trajectory
from privreal.trajectory import Library, Trajectory


def traj(tid: str, pose, rate) -> Trajectory:
    return Trajectory(tid, pose, np.zeros(7), [], replay_success_rate=rate)


LIBRARY = Library(
    [
        traj("near_fragile", (0.500, 0.000, 0.00), 0.60),
        traj("near_robust", (0.510, 0.005, math.radians(5)), 0.95),
        traj("far_best", (0.700, 0.200, 0.00), 1.00),
        traj("near_unreplayed", (0.501, 0.000, 0.00), None),
    ],
    {"checkpoint": "runs/push/checkpoint.pt", "robot": "fr3"},
)


def test_most_robust_close_trajectory_wins():
    sel = select_trajectory(LIBRARY, (0.5, 0.0, 0.0), max_distance_m=0.02, max_yaw_deg=10)
    assert sel.chosen.trajectory.id == "near_robust"
    assert sel.candidates == 3
    assert math.isclose(sel.chosen.position_m, math.hypot(0.01, 0.005))
    assert math.isclose(sel.chosen.yaw_deg, 5.0)
    assert math.isclose(sel.chosen.distance, math.hypot(0.01, 0.005) + 0.1 * math.radians(5))
    assert sel.nearest.trajectory.id == "near_fragile"


def test_yaw_threshold_excludes_and_wraps():
    sel = select_trajectory(LIBRARY, (0.5, 0.0, 0.0), max_yaw_deg=4)
    assert sel.chosen.trajectory.id == "near_fragile"
    wrapped = Library([traj("a", (0.5, 0.0, math.radians(179)), 0.9)], {})
    sel = select_trajectory(wrapped, (0.5, 0.0, math.radians(-179)))
    assert sel.chosen is not None and math.isclose(sel.chosen.yaw_deg, -2.0)


def test_a_half_turned_box_is_the_same_box():
    """A cuboid is the same after a half turn: a box measured at 183 deg (a marker read the
    other way round) matches a trajectory distilled at 2 deg, 1 deg off."""
    lib = Library([traj("a", (0.5, 0.0, math.radians(2)), 0.9)], {})
    sel = select_trajectory(lib, (0.5, 0.0, math.radians(183)))
    assert sel.chosen is not None and math.isclose(sel.chosen.yaw_deg, -1.0)
    across = select_trajectory(lib, (0.5, 0.0, math.radians(92)))  # a quarter turn is not
    assert across.chosen is None and math.isclose(across.nearest.yaw_deg, -90.0)
    command = distill_command(lib, (0.5, 0.0, math.pi - 0.5))
    assert "--object-pose 0.5000,0.0000,-0.5000 " in command


def test_unreplayed_ranks_below_measured_rates():
    lib = Library([traj("none", (0.5, 0, 0), None), traj("low", (0.51, 0, 0), 0.1)], {})
    assert select_trajectory(lib, (0.5, 0.0, 0.0)).chosen.trajectory.id == "low"


def test_equal_rates_prefer_the_closer():
    lib = Library([traj("b", (0.515, 0, 0), 0.8), traj("a", (0.505, 0, 0), 0.8)], {})
    assert select_trajectory(lib, (0.5, 0.0, 0.0)).chosen.trajectory.id == "a"


def test_nothing_close_enough_gives_none_and_a_distill_command():
    pose = (0.3, -0.25, -0.5)
    sel = select_trajectory(LIBRARY, pose)
    assert sel.chosen is None and sel.candidates == 0
    assert sel.nearest is not None
    assert distill_command(LIBRARY, pose) == (
        "privreal distill runs/push/checkpoint.pt --episodes 32 "
        "--object-pose 0.3000,-0.2500,-0.5000 --pose-spread 0.0100,0.0873 --robot fr3 "
        "--out traj_0.3000_m0.2500_m0.5000.mcap"
    )


def test_empty_library_and_missing_provenance():
    empty = Library([], {})
    sel = select_trajectory(empty, (0.5, 0.0, 0.0))
    assert sel.chosen is None and sel.nearest is None
    assert distill_command(empty, (0.5, 0, 0)).startswith("privreal distill CHECKPOINT ")
