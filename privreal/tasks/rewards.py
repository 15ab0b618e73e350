"""Reward terms of the IsaacLab lift task, as small pure functions over batched arrays.

No term rewards pushing, edges or pivoting: those behaviours must emerge. Each term returns
(N,) and is weighted (and multiplied by the control dt) by `weighted_terms`.
"""

import numpy as np

from privreal.tasks.config import RewardConfig


def reaching(p_tcp: np.ndarray, p_obj: np.ndarray, std_m: float) -> np.ndarray:
    """1 - tanh(||p_tcp - p_obj|| / std), (N,)."""
    return 1.0 - np.tanh(np.linalg.norm(p_tcp - p_obj, axis=-1) / std_m)


def lifted(lowest_corner_z: np.ndarray, table_z: float, height_m: float) -> np.ndarray:
    """1 where the box's lowest corner is `height_m` above the table top, else 0, (N,).

    Using the lowest corner, not the centre, means a box stood on its end is not lifted.
    """
    return (lowest_corner_z > table_z + height_m).astype(float)


def goal_tracking(p_obj: np.ndarray, goal: np.ndarray, is_lifted: np.ndarray, std_m: float):
    """lifted * (1 - tanh(||p_obj - goal|| / std)), (N,)."""
    return is_lifted * (1.0 - np.tanh(np.linalg.norm(p_obj - goal, axis=-1) / std_m))


def action_rate(action: np.ndarray, prev_action: np.ndarray) -> np.ndarray:
    """||a_t - a_{t-1}||^2, (N,)."""
    return np.sum((action - prev_action) ** 2, axis=-1)


def joint_velocity(dq: np.ndarray) -> np.ndarray:
    """||dq||^2 over the arm joints, (N,)."""
    return np.sum(dq**2, axis=-1)


def weighted_terms(
    cfg: RewardConfig,
    dt: float,
    *,
    p_tcp: np.ndarray,
    p_obj: np.ndarray,
    goal: np.ndarray,
    lowest_corner_z: np.ndarray,
    table_z: float,
    action: np.ndarray,
    prev_action: np.ndarray,
    dq_arm: np.ndarray,
    first_success: np.ndarray,
) -> dict[str, np.ndarray]:
    """Every weighted term by name, (N,) each; the reward is their sum."""
    is_lifted = lifted(lowest_corner_z, table_z, cfg.lift_height_m)
    return {
        "reach": cfg.reach * dt * reaching(p_tcp, p_obj, cfg.reach_std_m),
        "lift": cfg.lift * dt * is_lifted,
        "goal_coarse": cfg.goal_coarse
        * dt
        * goal_tracking(p_obj, goal, is_lifted, cfg.goal_coarse_std_m),
        "goal_fine": cfg.goal_fine
        * dt
        * goal_tracking(p_obj, goal, is_lifted, cfg.goal_fine_std_m),
        "action_rate": cfg.action_rate * dt * action_rate(action, prev_action),
        "joint_vel": cfg.joint_vel * dt * joint_velocity(dq_arm),
        "success": cfg.success_bonus * first_success.astype(float),
    }
