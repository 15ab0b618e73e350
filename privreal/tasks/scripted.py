"""A scripted pick-and-lift policy in the env's own action space (reference and fixture).

It reads only the policy observation, so it drives exactly the code path a trained policy
does (observe -> act -> clip -> IK -> physics). It solves the task on a small cube that fits
the gripper from above (`cube_config`), not on the 10 cm wide box.
"""

import dataclasses

import numpy as np

from privreal.sim.scene import SceneConfig
from privreal.tasks.config import ControlConfig, TaskConfig, task_config
from privreal.tasks.env import OBS_LAYOUT, TOP_DOWN_ROT, rotation_error


def _slices() -> dict[str, slice]:
    out, i = {}, 0
    for name, size in OBS_LAYOUT:
        out[name] = slice(i, i + size)
        i += size
    return out


S = _slices()


def cube_config(randomization: str = "none") -> TaskConfig:
    """push-grasp with a 5 cm cube instead of the wide box (graspable from above), starting
    from the scene's default pose (pointing down)."""
    cfg = task_config("push-grasp", randomization=randomization)
    scene = dataclasses.replace(
        cfg.scene, box_size_m=(0.05, 0.05, 0.05), initial_arm_q=SceneConfig().initial_arm_q
    )
    return cfg.replace(scene=scene)


def toward(
    obs: np.ndarray,
    target_pos: np.ndarray,
    target_rot: np.ndarray | None = None,
    max_offset_m: float = 0.02,
) -> np.ndarray:
    """Pose-increment actions (N, 6) that move the TCP toward `target_pos` (N, 3) m and, if
    given, the orientation `target_rot` (3, 3) (columns in world). The position offset is
    at most `max_offset_m` (2 cm: the hand moves about 0.16 m/s, gentle with a held box)."""
    control = ControlConfig()
    step = target_pos - obs[:, S["tcp_pos"]]
    step *= np.minimum(1.0, max_offset_m / (np.linalg.norm(step, axis=1) + 1e-9))[:, None]
    action = np.zeros((len(obs), 6))
    action[:, 0:3] = step / control.pos_step_m
    if target_rot is not None:
        r6 = obs[:, S["tcp_rot6"]].reshape(-1, 3, 2)
        current = np.concatenate([r6, np.cross(r6[:, :, 0], r6[:, :, 1])[:, :, None]], axis=2)
        turn = rotation_error(current, target_rot) / control.rot_step_rad
        peak = np.abs(turn).max(axis=1, keepdims=True)
        action[:, 3:6] = turn / np.maximum(peak, 1.0)  # scaled, not clipped: keeps the axis
    return action


def pick_and_lift(obs: np.ndarray) -> np.ndarray:
    """(N, 60) observation -> (N, 9) action: above the cube, descend, close, lift to the goal."""
    tcp, obj, goal = obs[:, S["tcp_pos"]], obs[:, S["obj_pos"]], obs[:, S["goal"]]
    fingers = obs[:, S["finger_q"]].mean(axis=1)
    centred = np.linalg.norm((tcp - obj)[:, :2], axis=1) < 0.01
    at_grasp = centred & (np.abs(tcp[:, 2] - obj[:, 2] - 0.012) < 0.01)
    closing = at_grasp | (fingers < 0.035)
    holding = fingers < 0.026
    above = obj + np.array([0.0, 0.0, 0.08])
    grasp_point = obj + np.array([0.0, 0.0, 0.012])  # keeps the finger tips off the table
    target = np.where(centred[:, None], grasp_point, above)
    target = np.where(holding[:, None], goal, target)
    target = np.where((closing & ~holding)[:, None], tcp, target)  # hold while closing
    action = np.zeros((len(obs), 9))
    action[:, 0:6] = toward(obs, target, TOP_DOWN_ROT)
    action[:, 6] = np.where(closing, -1.0, 1.0)
    return action
