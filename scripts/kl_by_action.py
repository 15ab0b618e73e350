"""Which actions spend PPO's KL budget: the mean's change between two checkpoints, per action.

    python scripts/kl_by_action.py EARLIER LATER [--episodes 128] [--steps 120] [--seed 5]

The adaptive schedule sets the learning rate so that each update's KL stays near 0.01. For a
Gaussian head with a state-independent std, a mean that moves by d in an action whose std is
s adds d^2 / (2 s^2) to the KL: actions PPO has narrowed spend the budget, and the others'
means move as slowly as theirs. Runs EARLIER's deterministic policy from its own start mix
(ordinary and pre-grasp starts, its demo window, under its curriculum state) for `--steps`
control steps, and prints for those states, per action in the order of `ControlConfig` (x,
y, z moves; x, y, z turns; gripper; force x, y): LATER's std (its floor applied), the mean
|change| of the mean action, and each action's share of the KL of LATER's mean against
EARLIER's (at LATER's std). One JSON object on stdout. Both checkpoints must have Gaussian
heads (e.g. two of a run's `model_N.pt`).
"""

import argparse
import json
from pathlib import Path

import numpy as np

from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint


def kl_by_action(earlier: Path, later: Path, episodes: int, steps: int, seed: int) -> dict:
    first, second = checkpoint.load(earlier), checkpoint.load(later)
    ppo = checkpoint.ppo_config_of(second)
    if ppo.action_distribution != "gaussian":
        raise SystemExit(f"{later} has a beta head: this measures a Gaussian's")
    policy, moved = (checkpoint.policy_from_checkpoint(c) for c in (first, second))
    state = first["infos"]["curriculum"]["state"]
    env = BoxEnv(checkpoint.task_config_of(first), episodes, seed=seed, help_starts=True)
    env.set_privileges(state["stage"], state["delta_r"], state["alpha"], 0)
    env.reset(np.arange(episodes))
    obs, _ = env.observe()
    seen = []
    for _ in range(steps):
        seen.append(obs.copy())
        obs = env.step(policy(obs)).obs
    seen = np.concatenate(seen)  # (steps x episodes, obs)
    change = moved(seen) - policy(seen)  # (N, 9)
    std = np.maximum(
        second["actor_state_dict"]["distribution.std_param"].numpy().astype(float),
        np.asarray(ppo.min_action_std, dtype=float),
    )
    kl = np.mean(change**2 / (2.0 * std**2), axis=0)  # (9,)
    return {
        "iterations": [first["infos"]["iteration"], second["infos"]["iteration"]],
        "states": len(seen),
        "std": np.round(std, 3).tolist(),
        "mean_abs_change": np.round(np.abs(change).mean(axis=0), 4).tolist(),
        "kl_share": np.round(kl / kl.sum(), 3).tolist(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("earlier", type=Path)
    parser.add_argument("later", type=Path)
    parser.add_argument("--episodes", type=int, default=128)
    parser.add_argument("--steps", type=int, default=120)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    print(json.dumps(kl_by_action(args.earlier, args.later, args.episodes, args.steps, args.seed)))


if __name__ == "__main__":
    main()
