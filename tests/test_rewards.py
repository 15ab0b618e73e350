"""Reward terms against hand-computed values."""

import numpy as np
import pytest

from privreal.tasks import rewards
from privreal.tasks.config import RewardConfig


def test_terms_by_hand():
    cfg = RewardConfig()
    dt = 0.04
    p_obj = np.array([[0.5, 0.0, 0.10], [0.5, 0.0, 0.03]])
    p_tcp = p_obj + np.array([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])  # 10 cm away; at the box
    goal = np.array([[0.5, 0.0, 0.25], [0.5, 0.0, 0.25]])  # 15 cm above box 0
    lowest = np.array([0.07, 0.0])  # box 0 lifted (7 cm > 4 cm), box 1 on the table
    action = np.array([[1.0] + [0.0] * 8, [0.0] * 9])
    prev = np.zeros((2, 9))
    dq = np.array([[1.0, 0, 0, 0, 0, 0, 0], [0.0] * 7])
    terms = rewards.weighted_terms(
        cfg,
        dt,
        p_tcp=p_tcp,
        p_obj=p_obj,
        goal=goal,
        lowest_corner_z=lowest,
        table_z=0.0,
        action=action,
        prev_action=prev,
        dq_arm=dq,
        first_success=np.array([False, True]),
    )
    # reach: 1 - tanh(0.1 / 0.1) = 1 - 0.761594 = 0.238406; at the box: 1.
    assert terms["reach"] == pytest.approx([0.238406 * dt, 1.0 * dt], rel=1e-5)
    assert terms["lift"] == pytest.approx([15 * dt, 0.0])
    # goal coarse: 1 - tanh(0.15 / 0.3) = 1 - 0.462117 = 0.537883; fine: 1 - tanh(3) = 0.004945
    assert terms["goal_coarse"] == pytest.approx([16 * dt * 0.537883, 0.0], rel=1e-5)
    assert terms["goal_fine"] == pytest.approx([5 * dt * 0.0049452, 0.0], rel=1e-4)
    assert terms["action_rate"] == pytest.approx([-1e-4 * dt, 0.0])
    assert terms["joint_vel"] == pytest.approx([-1e-4 * dt, 0.0])
    assert terms["success"] == pytest.approx([0.0, 10.0])
