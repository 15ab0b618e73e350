"""A scripted pick-and-lift policy in the env's own action space (reference and fixture).

It reads only the policy observation, so it drives exactly the code path a trained policy
does (observe -> act -> clip -> IK -> physics). It solves the task on a small cube that fits
the gripper from above (`cube_config`), not on the 10 cm wide box.
"""

import dataclasses

import numpy as np

from privreal.tasks.config import ControlConfig, TaskConfig, task_config
from privreal.tasks.env import OBS_LAYOUT


def _slices() -> dict[str, slice]:
    out, i = {}, 0
    for name, size in OBS_LAYOUT:
        out[name] = slice(i, i + size)
        i += size
    return out


S = _slices()


def cube_config(randomization: str = "none") -> TaskConfig:
    """push-grasp with a 5 cm cube instead of the wide box (graspable from above)."""
    cfg = task_config("push-grasp", randomization=randomization)
    return cfg.replace(scene=dataclasses.replace(cfg.scene, box_size_m=(0.05, 0.05, 0.05)))


def pick_and_lift(obs: np.ndarray) -> np.ndarray:
    """(N, 57) observation -> (N, 9) action: above the cube, descend, close, lift to the goal."""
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
    control = ControlConfig()
    center, half = np.asarray(control.workspace_center_m), np.asarray(control.workspace_half_m)
    # Hold still while the fingers close, else aim at the target (absolute pose actions).
    step = target - tcp  # at most 2 cm per control step (0.5 m/s)
    target = tcp + step * np.minimum(1.0, 0.02 / (np.linalg.norm(step, axis=1) + 1e-9))[:, None]
    target = np.where((closing & ~holding)[:, None], tcp, target)
    action = np.zeros((len(obs), 9))
    action[:, 0:3] = np.clip((target - center) / half, -1.0, 1.0)
    action[:, 6] = np.where(closing, -1.0, 1.0)
    return action
