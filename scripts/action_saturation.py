"""How often a checkpoint's mean action lies beyond the env's clip, per action dimension.

    python scripts/action_saturation.py CHECKPOINT [--stage 3] [--episodes 64] [--steps 200]
        [--seed 4]

Runs the deterministic policy from ordinary starts and from pre-grasp starts (the
checkpoint's own mix, its demo window included) for `--steps` control steps in the physics of
`--stage` (delta_r 0, alpha at its floor) and prints, per start kind, the share of steps whose
mean action lies beyond 1 (every sample of a Gaussian there is clipped alike once it is
beyond 1 by two or three std) and beyond 1.5, and the median |mean|, per dimension in the
order of `ControlConfig` (x, y, z moves; x, y, z turns; gripper; force x, y), with the
policy's std. One JSON object on stdout.
"""

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint


def saturation(path: Path, stage: int, episodes: int, steps: int, seed: int) -> dict:
    ckpt = checkpoint.load(path)
    cfg = checkpoint.task_config_of(ckpt)
    window = ckpt["infos"]["curriculum"]["state"]["demo_steps"]
    if checkpoint.ppo_config_of(ckpt).action_distribution != "gaussian":
        raise SystemExit(f"{path} has a beta head: its mean lies within the clip by construction")
    policy = checkpoint.policy_from_checkpoint(ckpt)
    std = ckpt["actor_state_dict"]["distribution.std_param"].numpy().astype(float)
    out = {"iteration": ckpt["infos"]["iteration"], "std": np.round(std, 3).tolist()}
    for helped in (False, True):
        pc = dataclasses.replace(
            cfg.privileges,
            pregrasp_start_fraction=float(helped),
            pregrasp_demo_steps=window and tuple(window),
        )
        env = BoxEnv(cfg.replace(privileges=pc), episodes, seed=seed, help_starts=helped)
        env.set_privileges(stage, 0.0, cfg.privileges.alpha_min, 0)
        env.reset(np.arange(episodes))
        obs, _ = env.observe()
        means = []
        for _ in range(steps):
            action = policy(obs)
            means.append(action)
            obs = env.step(action).obs
        m = np.abs(np.concatenate(means))
        out["helped" if helped else "ordinary"] = {
            "beyond_1": np.round((m > 1.0).mean(axis=0), 3).tolist(),
            "beyond_1.5": np.round((m > 1.5).mean(axis=0), 3).tolist(),
            "median_abs_mean": np.round(np.median(m, axis=0), 3).tolist(),
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--stage", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--seed", type=int, default=4)
    args = parser.parse_args()
    result = saturation(args.checkpoint, args.stage, args.episodes, args.steps, args.seed)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
