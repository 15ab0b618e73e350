"""The retimer: hand-computed optimal durations, degenerate paths, and randomized paths
against the independent checker."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from privreal.check import Table, check_segment
from privreal.errors import BadInput
from privreal.retime import retime, retime_path, smooth_and_reduce
from privreal.retime.samples import HOME_Q, random_smooth_path
from privreal.retime.toppra_profile import path_through, time_optimal
from privreal.robot.limits import load_limits
from privreal.trajectory import ArmSegment

PANDA = load_limits("panda")
PLANE = Table(0.0, None)  # table top at z = 0, no footprint: the strictest table check
FR3 = load_limits("fr3")


def failed_necessary(checks: dict) -> set[str]:
    return {n for n, r in checks.items() if r["necessary"] and not r["ok"]}


def test_single_joint_move_matches_hand_computed_optimum():
    # Panda J1 by D = 1 rad at safety 0.5: v = 0.5 * 2.129 = 1.0645 rad/s,
    # a = 0.5 * 14.999 = 7.4995 rad/s^2, j = 0.5 * 7499.999 = 3749.9995 rad/s^3.
    # 7-phase profile reaching v and a: T = D / v + v / a + a / j
    #   = 0.93941 + 0.14194 + 0.00200 = 1.08335 s.
    v, a, j, dist = 1.0645, 7.4995, 3749.9995, 1.0
    t_opt = dist / v + v / a + a / j
    assert t_opt == pytest.approx(1.08335, abs=1e-4)
    wp = np.stack([HOME_Q, HOME_Q + [dist, 0, 0, 0, 0, 0, 0]])
    seg = retime_path(wp, PANDA, safety=0.5)
    assert seg.duration_s >= t_opt - 2e-3  # never faster than the optimum (1 ms grid + rest)
    assert seg.duration_s == pytest.approx(t_opt, rel=0.02)
    np.testing.assert_array_equal(seg.q[0], wp[0])
    np.testing.assert_allclose(seg.q[-1], wp[-1], atol=1e-12)
    assert np.all(seg.q[:, 1:] == seg.q[0, 1:])  # the other joints never move


def test_toppra_alone_fails_the_jerk_check():
    wp = random_smooth_path(3, n_waypoints=20)
    # At 0.8 of the limits toppra's acceleration jumps 0 -> ~12 rad/s^2 in one 1 ms tick at the
    # start: 12000 rad/s^3 > 7500 (RESEARCH.md: toppra alone passed 0 of 30 paths at 0.8).
    a = 0.8 * PANDA.ddq_max_effective
    traj = time_optimal(path_through(wp), 0.8 * PANDA.dq_max_effective, a, 500)
    t = np.arange(int(traj.duration / 1e-3) + 1) * 1e-3
    seg = ArmSegment(q=traj(t), dq=traj(t, 1), ddq=traj(t, 2))
    checks = check_segment(seg, PANDA, table=None)
    assert not checks["jerk"]["ok"]
    assert checks["jerk"]["worst"] > 1.2


def test_all_equal_waypoints_give_a_short_rest_segment():
    res = retime(np.repeat(HOME_Q[None], 5, axis=0), PANDA)
    assert 2 <= len(res.segment.q) <= 10 and res.toppra_duration_s == 0.0
    assert np.all(res.segment.q == HOME_Q)
    assert failed_necessary(check_segment(res.segment, PANDA, table=PLANE)) == set()


def test_duplicate_waypoints_change_nothing():
    wp = random_smooth_path(4, n_waypoints=12)
    doubled = np.repeat(wp, 2, axis=0)
    np.testing.assert_array_equal(retime_path(doubled, PANDA).q, retime_path(wp, PANDA).q)


def test_bad_inputs_are_refused():
    with pytest.raises(BadInput):
        retime(np.zeros((3, 6)), PANDA)
    with pytest.raises(BadInput):
        retime(np.full((3, 7), np.nan), PANDA)


def test_smooth_and_reduce_keeps_ends_and_tolerance():
    rng = np.random.default_rng(0)
    dense = random_smooth_path(5, n_waypoints=3000)
    noisy = dense + rng.normal(0, 1e-3, dense.shape)
    wp, times = smooth_and_reduce(noisy, dt=1 / 300, cutoff_hz=5.0, tolerance_rad=2e-3)
    assert 3 <= len(wp) < 300 and times.shape == (len(wp),)
    np.testing.assert_array_equal(wp[0], noisy[0])
    np.testing.assert_array_equal(wp[-1], noisy[-1])
    # the dense path's sample times: from 0 to the last row's, on its 1/300 s grid
    assert times[0] == 0.0 and times[-1] == pytest.approx(2999 / 300)
    assert np.all(np.diff(times) > 0) and np.allclose(times * 300, np.round(times * 300))
    # every waypoint lies within 5 mrad of the clean path (noise sigma 1 mrad is filtered out)
    gap = np.abs(wp[:, None, :] - dense[None, :, :]).max(axis=2).min(axis=1)
    assert gap.max() < 5e-3


def test_retimed_stream_is_near_toppra_in_time_and_space():
    res = retime(random_smooth_path(6), PANDA)
    assert res.segment.duration_s / res.toppra_duration_s <= 1.01
    assert res.path_deviation_rad <= 1.5e-3


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 10_000),
    n_waypoints=st.integers(2, 30),
    robot=st.sampled_from([PANDA, FR3]),
    safety=st.sampled_from([0.3, 0.5, 0.8, 1.0]),
)
def test_random_paths_pass_the_independent_checker(seed, n_waypoints, robot, safety):
    wp = random_smooth_path(seed, n_waypoints=n_waypoints, amplitude_rad=0.25)
    seg = retime_path(wp, robot, safety=safety)
    checks = check_segment(seg, robot, table=PLANE)
    assert failed_necessary(checks) == set(), {n: checks[n] for n in failed_necessary(checks)}
    for name in ("velocity", "acceleration", "jerk"):
        assert checks[name]["worst"] <= safety + 1e-6
    np.testing.assert_array_equal(seg.q[0], wp[0])
    np.testing.assert_allclose(seg.q[-1], wp[-1], atol=1e-9)
    assert np.all(seg.dq[[0, -1]] == 0) and np.all(seg.ddq[[0, -1]] == 0)


def test_a_recorded_pace_caps_the_stream_where_it_was_slow_and_only_there():
    # Joint 1 moves 0.2 rad at 0.05 rad/s (4 s), then 0.6 rad at 0.5 rad/s (1.2 s): both well
    # under the limit at safety 0.5 (1.06 rad/s), which alone would take about 0.9 s.
    slow, fast = np.linspace(0.0, 0.2, 41), np.linspace(0.2, 0.8, 61)[1:]
    angle = np.r_[slow, fast]
    times = np.r_[np.linspace(0.0, 4.0, 41), 4.0 + np.linspace(0.0, 1.2, 61)[1:]]
    wp = HOME_Q + np.outer(angle, [1, 0, 0, 0, 0, 0, 0])
    free = retime(wp, PANDA, safety=0.5).segment
    paced = retime(wp, PANDA, safety=0.5, waypoint_times_s=times).segment
    assert free.duration_s < 1.2
    assert paced.duration_s >= 5.2 - 0.01  # rest to rest: no part is quicker than recorded
    travelled = paced.q[:, 0] - HOME_Q[0]
    # within the slow part the joint never passes its recorded 0.05 rad/s (1 % for ruckig; the
    # jerk limit blurs the change of pace over the last 0.01 rad)...
    assert np.abs(paced.dq[travelled < 0.19, 0]).max() <= 0.05 * 1.01
    # ...and then speeds up to the fast part's pace, not held at the slow one
    assert np.abs(paced.dq[:, 0]).max() == pytest.approx(0.5, rel=0.02)
    checks = check_segment(paced, PANDA, table=PLANE)
    assert failed_necessary(checks) == set()


@pytest.mark.parametrize("paced", [True, False])
def test_the_stream_passes_each_waypoint_when_it_says(paced):
    """Joint 1 alone goes 0.2 rad slowly, then 0.6 rad fast, monotonically, with a waypoint
    repeated at 0.2 rad: the time the stream first reaches each waypoint's angle (a search
    along the stream, independent of the time map) is the reported time, to 2 ms."""
    angle = np.r_[np.linspace(0.0, 0.2, 41), 0.2, np.linspace(0.2, 0.8, 61)[1:]]
    times = np.r_[np.linspace(0.0, 4.0, 41), 4.0, 4.0 + np.linspace(0.0, 1.2, 61)[1:]]
    wp = HOME_Q + np.outer(angle, [1, 0, 0, 0, 0, 0, 0])
    res = retime(wp, PANDA, safety=0.5, waypoint_times_s=times if paced else None)
    travelled = res.segment.q[:, 0] - HOME_Q[0]
    reached = np.searchsorted(travelled, angle - 1e-9) * 1e-3  # s
    assert np.abs(res.waypoint_times_s - reached).max() <= 2e-3
    assert res.waypoint_times_s[41] == res.waypoint_times_s[40]  # the repeat
    if paced:  # the slow part keeps its recorded 4 s
        assert res.waypoint_times_s[40] == pytest.approx(4.0, abs=0.05)


def test_waypoint_times_must_match_the_waypoints_and_not_go_back():
    wp = random_smooth_path(1, n_waypoints=5)
    with pytest.raises(BadInput, match="waypoint_times_s"):
        retime(wp, PANDA, waypoint_times_s=np.arange(4.0))
    with pytest.raises(BadInput, match="waypoint_times_s"):
        retime(wp, PANDA, waypoint_times_s=np.array([0.0, 1.0, 0.5, 2.0, 3.0]))
