"""Do a policy's rollouts replay open-loop from their recorded joints? The bound on what the
distill pipeline's replays can reach, and what holding the arm for the gripper costs.

    python scripts/recorded_replay.py CKPT [--episodes 16] [--seed 0]

Rolls CKPT's policy out as `distill` does (default randomization) and replays each
successful rollout once in its own recorded world (box pose, size, mass, friction; nominal
servo gains, as `privreal.distill.replay`), driving the servos with the recorded arm joints
at every physics step (with their finite-difference velocities), in four ways:
- `as_recorded`: the fingers' targets as the policy commanded them, step by step;
- `timed`: the gripper actions `privreal.distill.segment` makes of the rollout, each issued
  at its row while the joints go on (as distill's plans run them);
- `held_at_grasps`: the same, but the arm holds still from a grasp's row (and a release's)
  until the fingers have reached its width, and 0.3 s more;
- `held_at_gripper_events`: the arm held so for every action (a plan of rest-to-rest arm
  segments between gripper steps, as distill made them before session 44).
Prints one JSON object: per mode, how many replays end in a success the reflex let pass.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from privreal.distill.pipeline import DistillConfig
from privreal.distill.replay import SETTLE_S, finger_command, reflex_stopped
from privreal.distill.rollout import Rollout, run_rollouts
from privreal.distill.segment import segment_rollout
from privreal.tasks.config import TaskConfig
from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint


def replay_recorded(r: Rollout, cfg: TaskConfig, mode: str) -> bool:
    """One open-loop replay of rollout `r`'s recorded joints in `mode` (see above); True for a
    success the reflex (`ControlConfig.reflex_force_n`) would not have stopped."""
    env = BoxEnv(cfg, 1, seed=0, nthread=1)
    drawn = r.randomization
    env.place(
        np.arange(1),
        r.q[0][None],
        np.asarray(r.object_pose, dtype=float)[None],
        np.array([drawn["object_mass_kg"]]),
        np.array([drawn["friction_scale"]]),
        goal=r.final_object_pos[None],
        half_size=np.asarray(drawn["object_half_size_m"])[None],
    )
    dq = np.gradient(r.q, r.dt_s, axis=0)  # (T, 7) rad/s
    grasp_force_n = DistillConfig().grasp_force_n
    path = segment_rollout(r, r.q[0], grasp_force_n, cfg.control.finger_speed_mps)[1]
    actions = dict(path.gripper)  # row -> action (rows are distinct: one per control step)
    finger = goal = float(r.finger_target[0])
    rate = 0.0  # m per physics step
    loads = []  # contact load after every physics step, N
    holding = False
    for t in range(1, len(r.q)):
        action = actions.get(t - 1)
        if mode != "as_recorded" and action is not None:
            goal, rate = finger_command(action, cfg.scene.finger_kp, r.dt_s)
            grasp_or_release = action.action == "grasp" or holding
            holding = action.action == "grasp"
            if mode == "held_at_gripper_events" or (mode == "held_at_grasps" and grasp_or_release):
                moving = int(np.ceil(abs(goal - finger) / rate))
                for _ in range(moving + int(SETTLE_S / r.dt_s)):
                    finger += float(np.clip(goal - finger, -rate, rate))
                    env.physics_step(r.q[t - 1][None], np.array([finger]))
                    loads.append(env.contact_load().copy())
        if mode == "as_recorded":
            finger = float(r.finger_target[(t - 1) // r.substeps])
        else:
            finger += float(np.clip(goal - finger, -rate, rate))
        env.physics_step(r.q[t][None], np.array([finger]), dq[t][None])
        loads.append(env.contact_load().copy())
    stopped = reflex_stopped(np.array(loads), cfg.control)[0]
    return bool(env.success()[0] and not stopped)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    ckpt = checkpoint.load(args.checkpoint)
    cfg = checkpoint.task_config_of(ckpt)
    policy = checkpoint.policy_from_checkpoint(ckpt)
    rollouts = run_rollouts(policy, cfg, args.episodes, args.seed, progress=False)
    wins = [r for r in rollouts if r.success]
    world = cfg.replace(randomization=cfg.randomization.__class__(level="none"))
    result = {"rollouts": len(rollouts), "successes": len(wins)}
    for mode in ("as_recorded", "timed", "held_at_grasps", "held_at_gripper_events"):
        result[mode] = sum(replay_recorded(r, world, mode) for r in wins)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
