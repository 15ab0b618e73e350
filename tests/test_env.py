"""Environment smoke tests over every task and curriculum mode; determinism; model data."""

import numpy as np
import pytest

from privreal.curriculum import Curriculum
from privreal.robot.limits import load_limits
from privreal.sim.scene import ARM_JOINTS, build_model
from privreal.tasks.config import CURRICULUM_MODES, TASKS, from_dict, task_config
from privreal.tasks.env import BoxEnv
from privreal.train.vecenv import PrivilegedVecEnv


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("mode", CURRICULUM_MODES)
def test_smoke_every_task_and_mode(task, mode):
    cfg = task_config(task)
    venv = PrivilegedVecEnv(BoxEnv(cfg, 4, seed=1, nthread=1), Curriculum(mode, cfg.privileges))
    venv.env.reset(np.arange(4))  # resets pick up the curriculum's privileges
    obs, rew, done, extras = venv.step(__import__("torch").zeros(4, 9))
    assert obs["policy"].shape == (4, 60) and obs["critic"].shape == (4, 68)
    assert rew.shape == (4,) and done.shape == (4,) and extras["time_outs"].shape == (4,)
    assert bool(obs["policy"].isfinite().all()) and bool(rew.isfinite().all())
    assert (venv.env.stage == venv.curriculum.state.stage).all()


def rollout(seed: int, steps: int = 30) -> np.ndarray:
    env = BoxEnv(task_config("push-grasp"), 3, seed=seed, nthread=2)
    actions = np.random.default_rng(seed).uniform(-1, 1, size=(steps, 3, 9))
    for a in actions:
        env.step(a)
    return env._qpos.copy()


def test_same_seed_same_rollout():
    assert np.array_equal(rollout(5), rollout(5))
    assert not np.array_equal(rollout(5), rollout(6))


def test_actions_are_clipped_in_the_env():
    env_a = BoxEnv(task_config("push-grasp", "none"), 1, seed=0, nthread=1)
    env_b = BoxEnv(task_config("push-grasp", "none"), 1, seed=0, nthread=1)
    env_a.step(np.full((1, 9), 1.0))
    env_b.step(np.full((1, 9), 50.0))
    assert np.array_equal(env_a._qpos, env_b._qpos)


def test_config_round_trip():
    cfg = task_config("pivot-grasp", "strong")
    assert from_dict(cfg.to_dict()) == cfg


def test_mujoco_model_agrees_with_limits_file():
    model = build_model(task_config("push-grasp").scene)
    limits = load_limits("panda")
    ranges = np.array([model.jnt_range[model.joint(j).id] for j in ARM_JOINTS])
    assert np.allclose(ranges[:, 0], limits.q_min) and np.allclose(ranges[:, 1], limits.q_max)
    assert list(ARM_JOINTS) == list(limits.joint_names)
    ctrl = np.array([model.actuator_ctrlrange[model.actuator(j).id] for j in ARM_JOINTS])
    assert np.allclose(ctrl[:, 0], limits.q_min) and np.allclose(ctrl[:, 1], limits.q_max)


def test_recording_keeps_every_physics_step():
    cfg = task_config("push-grasp", "none")
    env = BoxEnv(cfg, 2, seed=0, nthread=1, record=True)
    env.step(np.zeros((2, 9)))
    assert env.substep_qpos.shape == (2, cfg.control.substeps, 9)
    assert np.allclose(env.substep_qpos[:, -1], env._qpos[:, :9])


def test_logged_episode_return_is_the_whole_episode_across_iterations():
    import torch

    cfg = task_config("push-grasp", "none")
    venv = PrivilegedVecEnv(BoxEnv(cfg, 2, seed=0, nthread=1), Curriculum("none", cfg.privileges))
    total = np.zeros(2)
    for step in range(cfg.max_episode_steps):
        if step % 24 == 0:
            venv.reset_stats()  # a new PPO iteration
        _, reward, _, _ = venv.step(torch.zeros(2, 9))
        total += reward.numpy()
    assert venv.stats["place_episodes"][0] == 2  # both from ordinary starts
    assert np.allclose(sorted(venv.stats["returns"]), sorted(total), rtol=1e-5)


def test_gripper_is_binary_and_moves_at_the_hands_speed():
    """a[6] < 0 closes, a[6] >= 0 opens, each finger's target moving 0.05 m/s x 40 ms = 2 mm
    per control step, whatever the magnitude."""
    env = BoxEnv(task_config("push-grasp", "none"), 2, seed=0, nthread=1)
    action = np.zeros((2, 9))
    action[:, 6] = [-0.01, 0.0]
    targets = []
    for _ in range(3):
        env.step(action)
        targets.append(env.finger_target.copy())
    assert np.allclose(targets, [[0.038, 0.04], [0.036, 0.04], [0.034, 0.04]])
    action[0, 6] = 1.0
    env.step(action)
    assert env.finger_target[0] == pytest.approx(0.036)
