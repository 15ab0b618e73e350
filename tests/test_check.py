"""The independent checker on hand-built streams that each break exactly one limit."""

import numpy as np
import pinocchio as pin
import pytest

from privreal.check import Table, check_segment, check_trajectory
from privreal.errors import BadInput
from privreal.report import table_of
from privreal.robot.limits import load_limits
from privreal.robot.pinocchio_model import load_panda
from privreal.trajectory import ArmSegment, Trajectory

PANDA = load_limits("panda")
FR3 = load_limits("fr3")
HOME = np.array([0.0, 0.0, 0.0, -1.5708, 0.0, 1.5708, -0.7853])  # rad
DT = 1e-3
# The simulation scene's table (privreal.sim.scene): top at z = 0, x 0.2..0.8, y -0.25..0.25.
TABLE = Table(0.0, (0.2, 0.8, -0.25, 0.25))
PLANE = Table(0.0, None)  # the same top as an infinite plane (libraries without a footprint)


def smoothstep7(tau: np.ndarray) -> np.ndarray:
    """35 t^4 - 84 t^5 + 70 t^6 - 20 t^7: 0 -> 1 with zero velocity, acceleration and jerk at
    both ends; peak velocity 35/16 (at t = 1/2), for duration 1 and amplitude 1."""
    return tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)


def move(joint: int, amplitude: float, duration: float, q0=HOME, hold: int = 5) -> ArmSegment:
    """Rest-to-rest move of one joint by amplitude (rad) in duration (s), at 1 kHz, plus `hold`
    at-rest rows; dq and ddq are the backward differences (zero at both ends)."""
    n = int(round(duration / DT))
    q = np.repeat(np.asarray(q0, float)[None], n + 1 + hold, axis=0)
    q[: n + 1, joint] += amplitude * smoothstep7(np.arange(n + 1) / n)
    q[n + 1 :, joint] += amplitude
    return _segment(q)


def _segment(q: np.ndarray, payload_kg: float = 0.0) -> ArmSegment:
    dq = np.diff(q, axis=0, prepend=q[:1]) / DT
    ddq = np.diff(dq, axis=0, prepend=dq[:1]) / DT
    return ArmSegment(q=q, dq=dq, ddq=ddq, payload_kg=payload_kg)


def hold(q, n: int = 50, payload_kg: float = 0.0) -> ArmSegment:
    return _segment(np.repeat(np.asarray(q, float)[None], n, axis=0), payload_kg)


def failed(checks: dict) -> set[str]:
    return {name for name, res in checks.items() if not res["ok"]}


def peak_fd_velocity(seg: ArmSegment, joint: int) -> float:
    return float(np.max(np.abs(np.diff(seg.q[:, joint])) / DT))


def test_smooth_slow_move_passes_everything():
    checks = check_segment(move(0, 0.5, 2.0), PANDA, table=TABLE)
    assert failed(checks) == set()
    assert 0.0 < checks["velocity"]["worst"] < 1.0


def test_velocity_two_percent_over_fails_only_velocity():
    # Peak velocity of a 2 s move is 35/16 * A / 2; scale A so the backward difference peak is
    # 1.02 x Panda J1's effective limit 2.129003 rad/s (acc ~3.7 rad/s^2, jerk ~14 rad/s^3).
    unit = move(0, 1.0, 2.0, q0=HOME - [1.0, 0, 0, 0, 0, 0, 0])
    amplitude = 1.02 * PANDA.dq_max_effective[0] / peak_fd_velocity(unit, 0)
    seg = move(0, amplitude, 2.0, q0=HOME - [1.0, 0, 0, 0, 0, 0, 0])
    checks = check_segment(seg, PANDA, table=TABLE)
    assert failed(checks) == {"velocity"}
    assert checks["velocity"]["worst"] == pytest.approx(1.02, abs=1e-9)
    assert checks["velocity"]["at"]["joint"] == 0
    # libfranka: 2.175 - 1e-3 - 3e-3 * (15 - 1e-3) = 2.129003
    assert checks["velocity"]["limit"][0] == pytest.approx(2.129003, abs=1e-9)


def test_acceleration_two_percent_over_fails_only_acceleration():
    # 0.3 s move: acceleration peak ~7.5 A / T^2; jerk ~7x acceleration / T stays < 400.
    unit = move(0, 1.0, 0.3)
    peak = np.max(np.abs(np.diff(unit.q[:, 0], n=2))) / DT**2
    seg = move(0, 1.02 * PANDA.ddq_max_effective[0] / peak, 0.3)
    checks = check_segment(seg, PANDA, table=TABLE)
    assert failed(checks) == {"acceleration"}
    assert checks["acceleration"]["worst"] == pytest.approx(1.02, abs=1e-9)


def test_jerk_two_percent_over_fails_only_jerk():
    # One row of joint 7 (light) pushed by d: backward third differences are d (1, -3, 3, -1)
    # / dt^3, peak 3 d / dt^3; set it to 1.02 x 9999.999 rad/s^3 (acceleration 2 d/dt^2 = 6.8).
    q = np.repeat(HOME[None], 40, axis=0)
    d = 1.02 * PANDA.dddq_max_effective[6] * DT**3 / 3
    q[20, 6] += d
    checks = check_segment(_segment(q), PANDA, table=TABLE)
    assert failed(checks) == {"jerk"}
    assert checks["jerk"]["worst"] == pytest.approx(1.02, rel=1e-6)
    assert checks["jerk"]["at"] == {"segment": 0, "sample": 21, "joint": 6}


def test_position_two_percent_over_fails_only_position():
    q = HOME.copy()
    half = (PANDA.q_max[0] - PANDA.q_min[0]) / 2
    q[0] = PANDA.q_max[0] + 0.02 * half  # 1.02 x the half range from the centre (0)
    checks = check_segment(hold(q), PANDA, table=TABLE)
    assert failed(checks) == {"position"}
    assert checks["position"]["worst"] == pytest.approx(1.02)


def test_torque_two_percent_over_fails_only_torque():
    # Arm stretched forward (TCP at x ~0.79 m, z ~0.27 m): gravity torque is affine in the
    # payload; pick the payload that loads the worst joint to 1.02 x its limit.
    q = np.array([0.0, 1.2, 0.0, -0.3, 0.0, 1.5, 0.8])
    tau = [
        pin.computeGeneralizedGravity(load_panda(p).model, load_panda(p).model.createData(), q)
        for p in (0.0, 1.0)
    ]
    ratio0, slope = np.abs(tau[0]) / PANDA.tau_max, np.abs(tau[1] - tau[0]) / PANDA.tau_max
    loaded = slope > 1e-9  # joints the payload's weight acts on
    payload = float(np.min((1.02 - ratio0[loaded]) / slope[loaded]))
    checks = check_segment(hold(q, payload_kg=payload), PANDA, table=TABLE)
    assert failed(checks) == {"torque"}
    assert checks["torque"]["worst"] == pytest.approx(1.02, abs=1e-6)


def test_gravity_torque_at_srdf_default_pose():
    pm = load_panda()
    tau = pin.computeGeneralizedGravity(pm.model, pm.model.createData(), pm.q_default)
    np.testing.assert_allclose(tau, [0, -3.99, -0.64, 22.02, 0.63, 2.28, 0], atol=0.01)


def test_folded_arm_fails_self_collision():
    # Elbow folded fully (q4 = -3.0), shoulder forward and q3 turned: link 2 meets the hand.
    checks = check_segment(hold([0, 1.7, 2.8, -3.0, 0, 0.2, 0]), PANDA, table=None)
    assert "self_collision" in failed(checks)
    assert "panda_link2" in checks["self_collision"]["pair"]
    assert check_segment(hold(HOME), PANDA, table=None)["self_collision"]["ok"]


def test_table_above_links_fails_only_table():
    # At HOME the lowest non-base geometry is link 1's mesh at z = 0.141 m.
    ok = check_segment(hold(HOME), PANDA, table=PLANE)["table"]
    assert ok["ok"] and ok["min_z_m"] == pytest.approx(0.141, abs=2e-3)
    assert ok["limit"] == 0.0 and ok["xy_bounds_m"] is None
    checks = check_segment(hold(HOME), PANDA, table=Table(0.2, None))
    assert failed(checks) == {"table"}


# TCP 4 cm below the table top, pointing down, 0.55 m out along joint 1's angle; the finger
# pads reach 9.5 mm below the TCP. Turning joint 1 turns the arm about the vertical axis, so
# every height stays the same: at q1 = 0 the hand is over the table (TCP (0.55, 0)); at
# q1 = 0.8 it is beyond the table's y = 0.25 edge (TCP (0.383, 0.395); hand and fingers span
# y 0.31..0.48) while the parts of the arm still over the table are 0.37 m up; at q1 = pi/2
# the whole arm is at x < 0.2, nowhere over the table.
LOW_REACH = np.array([0.0, 0.728, 0.0, -2.12, 0.0, 2.848, -0.785])
LOW_REACH_PAD_Z = -0.0496  # m: the finger pads' lowest point


def turned(q1: float) -> np.ndarray:
    q = LOW_REACH.copy()
    q[0] = q1
    return q


def tcp_position(q: np.ndarray) -> np.ndarray:
    pm = load_panda()
    data = pm.model.createData()
    pin.forwardKinematics(pm.model, data, q)
    return pin.updateFramePlacement(pm.model, data, pm.tcp_frame).translation


def test_low_reach_places_the_hand_where_the_table_tests_rely_on():
    np.testing.assert_allclose(tcp_position(turned(0.0)), [0.550, 0.0, -0.040], atol=1e-3)
    np.testing.assert_allclose(tcp_position(turned(0.8)), [0.383, 0.395, -0.040], atol=1e-3)
    # the hand reaches about 0.085 m from the TCP in x and y: beyond the edge at q1 = 0.8
    assert tcp_position(turned(0.8))[1] - 0.1 > TABLE.xy_bounds_m[3]


def test_hand_below_the_top_beyond_the_edge_fails_only_the_infinite_plane():
    seg = hold(turned(0.8))
    beyond = check_segment(seg, PANDA, table=TABLE)
    assert failed(beyond) == set()
    assert beyond["table"]["worst"] == 0.0
    assert beyond["table"]["min_z_m"] == pytest.approx(0.373, abs=2e-3)  # link 5, over the top
    assert beyond["table"]["xy_bounds_m"] == [0.2, 0.8, -0.25, 0.25]
    plane = check_segment(seg, PANDA, table=PLANE)
    assert failed(plane) == {"table"}
    assert plane["table"]["min_z_m"] == pytest.approx(LOW_REACH_PAD_Z, abs=1e-3)
    # 1 + depth / 1 cm: 4.96 cm deep reads 5.96
    assert plane["table"]["worst"] == pytest.approx(1 - plane["table"]["min_z_m"] / 0.01)
    assert plane["table"]["worst"] == pytest.approx(5.96, abs=0.1)


def test_hand_below_the_top_over_the_table_fails_both():
    beyond = check_segment(hold(turned(0.8)), PANDA, table=PLANE)["table"]
    for table in (TABLE, PLANE):
        checks = check_segment(hold(turned(0.0)), PANDA, table=table)
        assert failed(checks) == {"table"}
        # the same pads, at the same height as beyond the edge (joint 1 keeps heights)
        assert checks["table"]["min_z_m"] == pytest.approx(beyond["min_z_m"], abs=1e-9)
        assert checks["table"]["worst"] == pytest.approx(beyond["worst"], abs=1e-6)


def test_a_finger_through_a_footprint_with_none_of_its_vertices_fails():
    """A 1 mm column of table under the left finger's pad: no mesh vertex or box corner lies
    in it, so only an exact mesh test sees the finger reach 1.9 cm below its top."""
    x, y = 0.5975, 0.0  # the centre of the left finger's lowest box (half-extents >= 7.6 mm)
    column = Table(-0.03, (x - 5e-4, x + 5e-4, y - 5e-4, y + 5e-4))
    res = check_segment(hold(turned(0.0)), PANDA, table=column)["table"]
    assert res["min_z_m"] is None or res["min_z_m"] > -0.03, "no vertex is in the column"
    assert not res["ok"] and res["worst"] > 1.0
    assert res["at"]["sample"] == 0
    above = check_segment(hold(turned(0.0)), PANDA, table=Table(-0.06, column.xy_bounds_m))
    assert above["table"]["ok"], "the pads end 4.96 cm below the TCP's plane: 6 cm is clear"


def test_a_hand_in_a_wall_fails_the_table_check():
    """The table 20 cm below the pads (clear), a 4 cm wall standing through the left
    finger (x 0.60, the pads down to z -0.05): the table check fails with the wall there,
    passes with it 30 cm off to the side."""
    low = (0.2, 0.8, -0.25, 0.25)
    through = Table(-0.25, low, ((0.6, 0.0, -0.02, 0.02, 0.05, 0.03),))
    res = check_segment(hold(turned(0.0)), PANDA, table=through)["table"]
    assert not res["ok"] and res["worst"] > 1.0 and res["at"]["sample"] == 0
    aside = Table(-0.25, low, ((0.6, 0.3, -0.02, 0.02, 0.05, 0.03),))
    assert check_segment(hold(turned(0.0)), PANDA, table=aside)["table"]["ok"]


def test_arm_nowhere_over_the_footprint_reports_no_height():
    res = check_segment(hold(turned(np.pi / 2)), PANDA, table=TABLE)["table"]
    assert res["ok"] and res["worst"] == 0.0
    assert res["min_z_m"] is None and res["at"]["sample"] is None


def test_table_of_provenance():
    assert table_of({"table_z_m": 0.0, "table_xy_bounds_m": [0.2, 0.8, -0.25, 0.25]}) == TABLE
    assert table_of({"table_z_m": 0.0}) == PLANE  # libraries written before the footprint
    assert table_of({}) is None
    wall = [0.5, 0.26, 0.03, 0.3, 0.01, 0.03]
    walled = table_of(
        {"table_z_m": 0.0, "table_xy_bounds_m": list(TABLE.xy_bounds_m), "table_walls_m": [wall]}
    )
    assert walled == Table(0.0, TABLE.xy_bounds_m, (tuple(wall),))
    for bad in (
        {"table_z_m": 0.0, "table_xy_bounds_m": [0.8, 0.2, -0.25, 0.25]},
        {"table_z_m": 0.0, "table_xy_bounds_m": [0.2, 0.8]},
        {"table_z_m": "top", "table_xy_bounds_m": [0.2, 0.8, -0.25, 0.25]},
        {"table_xy_bounds_m": [0.2, 0.8, -0.25, 0.25]},
        {"table_z_m": 0.0, "table_xy_bounds_m": [0.2, 0.8, -0.25, 0.25], "table_walls_m": [[0.5]]},
        {"table_z_m": 0.0, "table_xy_bounds_m": [0.2, 0.8, -0.25, 0.25], "table_walls_m": [0.5]},
    ):
        with pytest.raises(BadInput):
            table_of(bad)


def test_ending_in_motion_fails_only_at_rest():
    full = move(0, 0.5, 2.0)
    seg = _segment(full.q[:1000])  # cut at mid-move: last row moves at ~0.55 rad/s
    checks = check_segment(seg, PANDA, table=TABLE)
    assert failed(checks) == {"at_rest"}
    assert checks["at_rest"]["at"]["sample"] == 999


def test_fr3_elbow_faster_than_1p5_fails_only_elbow():
    # FR3 elbow limit 1.5 rad/s < its J3 limit 2.619 rad/s: a 1.6 rad/s J3 move.
    q0 = np.array([0.0, 0.0, -1.0, -1.5708, 0.0, 1.5708, 0.0])
    unit = move(2, 1.0, 2.0, q0=q0)
    seg = move(2, 1.6 / peak_fd_velocity(unit, 2), 2.0, q0=q0)
    checks = check_segment(seg, FR3, table=TABLE)
    assert failed(checks) == {"elbow_velocity"}
    assert not checks["elbow_velocity"]["necessary"]
    assert checks["elbow_velocity"]["worst"] == pytest.approx(1.6 / 1.5)


def test_trajectory_worst_segment_and_start():
    slow, fast = move(0, 0.2, 2.0), move(0, 0.2, 1.0, q0=HOME + [0.2, 0, 0, 0, 0, 0, 0])
    traj = Trajectory(id="t", object_pose=(0.5, 0.0, 0.0), start_q=HOME.copy(), steps=[slow, fast])
    checks = check_trajectory(traj, PANDA, table=TABLE)
    assert failed(checks) == set()
    assert checks["velocity"]["at"]["segment"] == 1
    traj.start_q = HOME + 1e-6
    assert failed(check_trajectory(traj, PANDA, table=TABLE)) == {"start"}


def test_stale_or_nan_stored_columns_fail_only_columns():
    seg = move(0, 0.3, 1.0)
    limits = load_limits("panda")
    stale = ArmSegment(q=seg.q, dq=np.zeros_like(seg.dq), ddq=seg.ddq)  # dq never filled in
    assert failed(check_segment(stale, limits, None)) == {"columns"}
    nan = ArmSegment(q=seg.q, dq=seg.dq, ddq=seg.ddq.copy())
    nan.ddq[len(nan.ddq) // 2, 3] = np.nan
    assert failed(check_segment(nan, limits, None)) == {"columns"}
