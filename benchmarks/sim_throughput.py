"""Simulation throughput: the full env step against plain Batch.step of the same model.

Prints one JSON object: env_steps_per_s (physics + privileges + obs + reward, 256 envs,
2 threads), sim_s_per_s, raw_env_steps_per_s (Batch.step with the same substeps, same run),
ratio, gate_from_hand_ratio (the env with PrivilegeConfig.gate_from_hand's distance sensors
against the default env, same actions, same run), and how one PPO iteration splits between
collection and update.
"""

import argparse
import contextlib
import dataclasses
import json
import sys
import time

import mujoco
import numpy as np
import torch

from privreal.curriculum import Curriculum
from privreal.tasks.config import task_config
from privreal.tasks.env import BoxEnv


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--num-envs", type=int, default=256)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    cfg = task_config("push-grasp")
    env = BoxEnv(cfg, args.num_envs, seed=0, nthread=2)
    env.set_privileges(2, 0.0, 0.85, 0)  # stage 2: gate and force computed every step
    env.reset(np.arange(args.num_envs))
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(args.steps, args.num_envs, 9))
    qpos, qvel = env.batch.bind("qpos"), env.batch.bind("qvel")
    ctrl, xfrc = env.batch.bind("ctrl"), env.batch.bind("xfrc_applied")
    hand_cfg = cfg.replace(privileges=dataclasses.replace(cfg.privileges, gate_from_hand=True))
    hand_env = BoxEnv(hand_cfg, args.num_envs, seed=0, nthread=2)
    hand_env.set_privileges(2, 0.0, 0.85, 0)
    full, raw, hand = [], [], []
    for _ in range(args.repeats):  # interleaved, best of N: all see the same machine load
        hand_env.reset(np.arange(args.num_envs))
        t = time.perf_counter()
        for a in actions:
            hand_env.step(a)
        hand.append(args.steps * args.num_envs / (time.perf_counter() - t))
        env.reset(np.arange(args.num_envs))
        start = qpos.copy(), qvel.copy()
        controls = []
        t = time.perf_counter()
        for a in actions:
            env.step(a)
            controls.append((ctrl.copy(), xfrc.copy()))
        full.append(args.steps * args.num_envs / (time.perf_counter() - t))
        # The baseline replays the same controls and forces from the same state: the same
        # physics (contacts, motion), without IK, privileges, observations or rewards.
        qpos[:], qvel[:] = start
        env.batch.forward(stage=mujoco.mjtStage.mjSTAGE_VEL)
        t = time.perf_counter()
        for c, f in controls:
            ctrl[:], xfrc[:] = c, f
            env.batch.step(nstep=cfg.control.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
        raw.append(args.steps * args.num_envs / (time.perf_counter() - t))
    env_sps, raw_sps = max(full), max(raw)

    from rsl_rl.runners import OnPolicyRunner

    from privreal.train.ppo import PPOConfig
    from privreal.train.vecenv import PrivilegedVecEnv

    torch.set_num_threads(1)
    ppo = PPOConfig()
    venv = PrivilegedVecEnv(env, Curriculum("full", cfg.privileges))
    with contextlib.redirect_stdout(sys.stderr):
        runner = OnPolicyRunner(venv, ppo.runner_cfg(), log_dir=None, device="cpu")
    alg, obs = runner.alg, venv.get_observations()
    t0 = time.perf_counter()
    with torch.inference_mode():
        for _ in range(ppo.num_steps_per_env):
            obs, rew, done, extras = venv.step(alg.act(obs))
            alg.process_env_step(obs, rew, done, extras)
        alg.compute_returns(obs)
    t1 = time.perf_counter()
    alg.update()
    t2 = time.perf_counter()
    print(
        json.dumps(
            {
                "num_envs": args.num_envs,
                "substeps": cfg.control.substeps,
                "timestep_s": cfg.scene.timestep_s,
                "env_steps_per_s": round(env_sps, 1),
                "sim_s_per_s": round(env_sps * cfg.control_dt, 1),
                "raw_env_steps_per_s": round(raw_sps, 1),
                "ratio": round(env_sps / raw_sps, 3),
                "gate_from_hand_ratio": round(max(hand) / env_sps, 3),
                "ppo_iteration": {
                    "collect_s": round(t1 - t0, 3),
                    "update_s": round(t2 - t1, 3),
                    "env_steps": ppo.num_steps_per_env * args.num_envs,
                },
            }
        )
    )


if __name__ == "__main__":
    main()
