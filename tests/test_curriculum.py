"""The curriculum steps exactly as Algorithm 1 on a scripted success signal, in every mode."""

import math

import numpy as np
import pytest

from privreal.curriculum import Curriculum
from privreal.errors import BadInput
from privreal.privileges import (
    footprint_normal,
    force_schedule,
    gate_open,
    nearest_box_point,
    virtual_force,
)
from privreal.tasks.config import PrivilegeConfig

CFG = PrivilegeConfig(success_window=10)


def drive(cur: Curriculum, rate: float, max_updates: int = 200) -> list[tuple]:
    """Feed windows of episodes with the given success rate until stage 3; record states."""
    states = [(cur.state.stage, cur.state.delta_r, cur.state.alpha)]
    for it in range(max_updates):
        if cur.state.stage == 3:
            break
        n_ok = round(rate * CFG.success_window)
        outcomes = [True] * n_ok + [False] * (CFG.success_window - n_ok)
        cur.record(outcomes, [cur.state.version] * len(outcomes))
        if cur.update(it):
            states.append((cur.state.stage, cur.state.delta_r, cur.state.alpha))
    return states


def test_full_mode_follows_algorithm_1():
    states = drive(Curriculum("full", CFG), rate=0.8)
    assert states[:4] == [(1, 0.3, 0.85), (1, 0.2, 0.85), (1, 0.1, 0.85), (2, 0.0, 0.85)]
    alphas = [a for stage, _, a in states if stage == 2]
    # alpha_k = 0.85 * 0.9^k while above 0.06: 0.85 * 0.9^25 = 0.0610, then the floor.
    expected = [0.85 * 0.9**k for k in range(26)]
    assert alphas == pytest.approx(expected)
    assert states[-1] == (3, 0.0, 0.06)
    assert len(states) - 1 == 3 + 26  # promotions: 3 table steps, 26 alpha steps


def test_no_stage1_starts_with_force_on_real_table():
    states = drive(Curriculum("no-stage1", CFG), rate=1.0)
    assert states[0] == (2, 0.0, 0.85)
    assert states[-1] == (3, 0.0, 0.06) and len(states) - 1 == 26


def test_no_stage2_goes_from_table_straight_to_stage3():
    states = drive(Curriculum("no-stage2", CFG), rate=1.0)
    assert [s[:2] for s in states] == [(1, 0.3), (1, 0.2), (1, 0.1), (3, 0.0)]


def test_none_is_vanilla_ppo():
    cur = Curriculum("none", CFG)
    assert cur.state.stage == 3
    assert drive(cur, rate=1.0) == [(3, 0.0, 0.06)]


def test_rate_must_exceed_threshold_and_window_must_fill():
    cur = Curriculum("full", CFG)
    cur.record([True] * 7 + [False] * 3, [0] * 10)  # exactly 70 %: not above
    assert not cur.update(0)
    cur = Curriculum("full", CFG)
    cur.record([True] * 9, [0] * 9)  # window not full yet
    assert not cur.update(0)


def test_one_streak_triggers_one_step_and_old_episodes_do_not_count():
    cur = Curriculum("full", CFG)
    cur.record([True] * 30, [0] * 30)
    assert cur.update(0) and cur.state.delta_r == pytest.approx(0.2)
    assert not cur.update(1), "the window was cleared by the change"
    cur.record([True] * 10, [0] * 10)  # episodes that started before the change
    assert not cur.update(2)


def test_state_round_trip():
    cur = Curriculum("full", CFG)
    drive(cur, rate=1.0, max_updates=5)
    cur.record([True] * 4, [cur.state.version] * 4)
    again = Curriculum.from_state_dict(cur.state_dict(), CFG)
    assert again.state == cur.state and again.success_rate == cur.success_rate


def test_the_demo_window_moves_earlier_on_demo_success_and_stops_at_step_0():
    """advance 25, rate 0.5, window (60, 160): a full window of demo starts above 50 %
    moves it to (35, 135), then (10, 110), then (0, 100), where it stays. Exactly 50 %, a
    window not full, ordinary successes, episodes begun before a move and stage 1 move
    nothing. Stage 2 moves it too, a promotion decided first (and clearing the demo window)."""
    cfg = PrivilegeConfig(
        success_window=10,
        pregrasp_demo_steps=(60, 160),
        pregrasp_demo_advance_steps=25,
        pregrasp_demo_advance_rate=0.5,
    )
    cur = Curriculum("none", cfg)
    assert cur.state.demo_steps == [60, 160]

    def feed(n_ok: int, n: int = 10, demo: bool = True, version=None) -> bool:
        v = cur.state.version if version is None else version
        cur.record([True] * n_ok + [False] * (n - n_ok), [v] * n, demo=demo)
        return cur.update(0)

    assert not feed(5), "exactly 50 %: not above"
    cur = Curriculum("none", cfg)
    assert not feed(10, demo=False), "ordinary successes do not move it"
    assert not feed(9, n=9)
    assert feed(1, n=1) and cur.state.demo_steps == [35, 135]
    assert cur.state.version == 1 and cur.state.history[-1]["demo_steps"] == [35, 135]
    assert not feed(10, version=0), "begun before the move"
    assert feed(6) and cur.state.demo_steps == [10, 110]
    assert feed(10) and cur.state.demo_steps == [0, 100]
    assert not feed(10) and cur.state.demo_steps == [0, 100] and cur.state.version == 3
    again = Curriculum.from_state_dict(cur.state_dict(), cfg)
    assert again.state == cur.state and again._demo_window == cur._demo_window

    staged = Curriculum("full", cfg)
    staged.record([True] * 10, [0] * 10, demo=True)
    assert not staged.update(0) and staged.state.demo_steps == [60, 160], "no demos in stage 1"
    staged = Curriculum("no-stage1", cfg)  # stage 2, alpha 0.85
    staged.record([True] * 10, [0] * 10, demo=True)
    assert staged.update(0) and staged.state.demo_steps == [35, 135]
    assert (staged.state.stage, staged.state.alpha) == (2, 0.85)
    staged.record([True] * 10, [1] * 10, demo=True)
    staged.record([True] * 10, [1] * 10)
    assert staged.update(1) and staged.state.demo_steps == [35, 135], "a promotion first"
    assert staged.state.alpha == pytest.approx(0.765) and not staged._demo_window


def test_unknown_mode_is_bad_input():
    with pytest.raises(BadInput):
        Curriculum("sometimes", CFG)


@pytest.mark.parametrize(
    ("dist_m", "rel_speed", "alpha", "expected"),
    [
        (0.017, 0.010, 0.06, True),  # 1.7 cm < 1.8 cm and 1 cm/s < 1.5 cm/s
        (0.019, 0.010, 0.06, False),  # too far
        (0.017, 0.020, 0.06, False),  # moving apart too fast
        (0.25, 0.20, 0.85, True),  # 0.25 < 0.255 m and 0.20 < 0.2125 m/s
        (0.25, 0.22, 0.85, False),  # faster than a hand follows
        (0.26, 0.00, 0.85, False),
    ],
)
def test_gate_truth_table(dist_m, rel_speed, alpha, expected):
    p_obj = np.array([[dist_m, 0.0, 0.0]])
    v_obj = np.array([[0.0, rel_speed, 0.0]])
    zero = np.zeros((1, 3))
    distance = np.linalg.norm(p_obj, axis=1)
    got = gate_open(distance, v_obj, zero, np.array([alpha]), delta_p_m=0.3, delta_v_mps=0.25)
    assert bool(got[0]) is expected
    assert math.isclose(CFG.delta_p_m, 0.3) and math.isclose(CFG.delta_v_mps, 0.25)


def test_nearest_box_point_and_the_gate_from_it_over_the_boxs_top():
    # A 15 x 10 x 6 cm box at (0.5, 0, 0.03) turned 90 deg about z: its long side along y.
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    n = 5
    centre, rot = np.tile([0.5, 0.0, 0.03], (n, 1)), np.tile(turn, (n, 1, 1))
    half = np.tile([0.075, 0.05, 0.03], (n, 1))
    p = np.array(
        [
            [0.5, -0.12, 0.02],  # behind the -y end, below the top: 4.5 cm from it
            [0.6, 0.01, 0.03],  # beside the +x side
            [0.5, 0.01, 0.02],  # inside: the point itself
            [0.5, 0.0, 0.07],  # 1 cm over the top
            [0.5, 0.0, 0.1],  # 4 cm over the top
        ]
    )
    expected = [[0.5, -0.075, 0.02], [0.55, 0.01, 0.03], p[2], [0.5, 0.0, 0.06], [0.5, 0.0, 0.06]]
    np.testing.assert_allclose(nearest_box_point(p, centre, rot, half, 0.05), expected, atol=1e-12)
    only_below_top = nearest_box_point(p, centre, rot, half, 0.0)
    np.testing.assert_allclose(only_below_top[:3], expected[:3], atol=1e-12)
    assert np.all(np.isinf(only_below_top[3:]))
    # The gate at alpha 0.2 (6 cm): from the nearest points with 0.1 m x alpha = 2 cm over
    # the top allowed, all but the hand 4 cm over it; from the centre, only those within 6 cm.
    zero, alpha = np.zeros((n, 3)), np.full(n, 0.2)
    point = nearest_box_point(p, centre, rot, half, 0.1 * alpha)
    dist = np.linalg.norm(point - p, axis=1)
    opened = gate_open(dist, zero, zero, alpha, delta_p_m=0.3, delta_v_mps=0.25)
    assert opened.tolist() == [True, True, True, True, False]
    dist = np.linalg.norm(centre - p, axis=1)
    from_centre = gate_open(dist, zero, zero, alpha, delta_p_m=0.3, delta_v_mps=0.25)
    assert from_centre.tolist() == [False, False, True, True, False]


def test_footprint_normal_points_from_the_hand_to_the_nearest_side_and_is_zero_over_the_box():
    # A box yawed 90 deg (its x along world y), 15 x 10 cm, centre (0.5, 0).
    n = 3
    centre = np.tile([0.5, 0.0, 0.03], (n, 1))
    rot = np.tile([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], (n, 1, 1))
    half = np.tile([0.075, 0.05, 0.03], (n, 1))
    p = np.array([[0.5, -0.2, 0.1], [0.6, 0.1, 0.1], [0.52, 0.01, 0.2]])
    # Beyond the box's -x end (world -y): along +y. Off its corner (0.55, 0.075): toward it,
    # (-0.05, -0.025) / 0.0559. Over the box: nothing.
    expected = [[0.0, 1.0], [-0.894427, -0.447214], [0.0, 0.0]]
    np.testing.assert_allclose(footprint_normal(p, centre, rot, half), expected, atol=1e-6)


@pytest.mark.parametrize(
    ("push_dir", "action", "cone_deg", "expected"),
    [
        ((0.0, 1.0), (0.0, 1.0), 90.0, (0.0, 3.0)),  # hand at -y: +y pushes away, kept
        ((0.0, 1.0), (0.0, -1.0), 90.0, (0.0, 0.0)),  # toward the hand: removed
        ((0.0, 1.0), (1.0, -1.0), 90.0, (2.121320, 0.0)),  # 3 N at -45 deg: sideways stays
        ((0.6, 0.8), (0.0, -1.0), 90.0, (1.44, -1.08)),  # (0, -3) + 2.4 N x (0.6, 0.8)
        ((0.0, 0.0), (0.0, -1.0), 90.0, (0.0, 0.0)),  # hand over the box: nothing
        # 30 deg: 3 N at 45 deg off +y, onto the edge (sin 30, cos 30): 3 / sqrt 2 x 1.366 N
        ((0.0, 1.0), (1.0, 1.0), 30.0, (1.448889, 2.509549)),
        ((0.0, 1.0), (-1.0, 1.0), 30.0, (-1.448889, 2.509549)),
        ((0.0, 1.0), (0.5, 1.0), 30.0, (1.341641, 2.683282)),  # 26.6 deg: inside, 3 N kept
        ((0.0, 1.0), (1.0, 0.0), 30.0, (0.75, 1.299038)),  # across: 3 x sin 30 on the edge
        # The hand beyond the box's +x end: +y is 90 deg off, 3 x sin 30 N along the edge
        ((-1.0, 0.0), (0.0, 1.0), 30.0, (-1.299038, 0.75)),
        ((0.0, 1.0), (1.0, -1.0), 30.0, (0.0, 0.0)),  # 135 deg off: nothing on the edge
    ],
)
def test_virtual_force_through_a_cone(push_dir, action, cone_deg, expected):
    action, push_dir = np.array([action]), np.array([push_dir])
    force = virtual_force(action, np.array([True]), np.array([3.0]), push_dir, cone_deg)
    np.testing.assert_allclose(force[0], [*expected, 0.0], atol=1e-6)
    off = virtual_force(action, np.array([False]), np.array([3.0]), push_dir, cone_deg)
    np.testing.assert_array_equal(off, 0.0)
    free = virtual_force(action, np.array([True]), np.array([3.0]))
    np.testing.assert_allclose(free[0], [*(3.0 * action[0] / max(1.0, np.hypot(*action[0]))), 0.0])
    assert np.linalg.norm(free[0]) <= 3.0 + 1e-9, "never more than scale_n"


def test_force_schedule_keeps_the_gate_and_fades_the_force_below_fade_alpha():
    alpha = np.array([0.85, 0.06, 0.03, 0.006])
    gate, force = force_schedule(alpha, 6.0, scales_with_alpha=False, fade_alpha=None)
    np.testing.assert_allclose(gate, alpha)
    np.testing.assert_allclose(force, [6.0, 6.0, 6.0, 6.0])
    gate, force = force_schedule(alpha, 6.0, scales_with_alpha=True, fade_alpha=None)
    np.testing.assert_allclose(force, [5.1, 0.36, 0.18, 0.036])
    gate, force = force_schedule(alpha, 6.0, scales_with_alpha=False, fade_alpha=0.06)
    np.testing.assert_allclose(gate, [0.85, 0.06, 0.06, 0.06])
    np.testing.assert_allclose(force, [6.0, 6.0, 3.0, 0.6])
    gate, force = force_schedule(alpha, 6.0, False, 0.06, fade_shrinks_gate=True)
    np.testing.assert_allclose(gate, alpha)
    np.testing.assert_allclose(force, [6.0, 6.0, 3.0, 0.6])


def test_privilege_config_refuses_ignored_fade_options_wide_cones_shares_and_bad_demo_windows():
    with pytest.raises(BadInput, match="force_scales_with_alpha off"):
        PrivilegeConfig(force_fade_alpha=0.06)  # the force scales with alpha by default
    with pytest.raises(BadInput, match="needs force_fade_alpha"):
        PrivilegeConfig(fade_shrinks_gate=True)
    PrivilegeConfig(force_fade_alpha=0.06, force_scales_with_alpha=False, fade_shrinks_gate=True)
    for cone in (0.0, 120.0):
        with pytest.raises(BadInput, match="outside"):
            PrivilegeConfig(force_cone_deg=cone)
    for steps in ((100, 50), (50, 50), (-10, 50)):
        with pytest.raises(BadInput, match="not a step range"):
            PrivilegeConfig(pregrasp_demo_steps=steps)
    PrivilegeConfig(pregrasp_demo_steps=(50, 100))
    for name in ("pregrasp_start_fraction", "pregrasp_demo_share", "pregrasp_demo_keep_share"):
        with pytest.raises(BadInput, match=f"{name} 1.5 is outside"):
            PrivilegeConfig(**{name: 1.5, "pregrasp_demo_steps": (50, 100)})
    for field in ("pregrasp_demo_advance_steps", "pregrasp_demo_keep_share"):
        with pytest.raises(BadInput, match="set pregrasp_demo_steps too"):
            PrivilegeConfig(**{field: 1})
    for steps, rate in ((-25, 0.5), (25, 1.0)):
        with pytest.raises(BadInput, match="must be >= 0"):
            PrivilegeConfig(
                pregrasp_demo_steps=(50, 100),
                pregrasp_demo_advance_steps=steps,
                pregrasp_demo_advance_rate=rate,
            )
