"""Do a policy's rollouts replay open-loop from their recorded joints? The bound on what the
distill pipeline's replays can reach, and what holding the arm at gripper events costs.

    python scripts/recorded_replay.py CKPT [--episodes 16] [--seed 0]

Rolls CKPT's policy out as `distill` does (default randomization) and replays each
successful rollout once in its own recorded world (box pose, size, mass, friction; nominal
servo gains, as `privreal.distill.replay`), driving the servos with the recorded arm joints
at every physics step (with their finite-difference velocities) in two ways:
- `as_recorded`: the fingers' targets as the policy commanded them, step by step;
- `held_at_gripper_events`: as a plan of rest-to-rest arm segments runs it: at each change
  of the gripper's closed state (`privreal.distill.segment`) the arm holds still while the
  fingers move to that phase's target (its narrowest commanded opening when closed, fully
  open when open) at the gripper's speed and settle for 0.3 s, then the recorded joints go on.
Prints one JSON object: per mode, how many replays end in a success the reflex let pass.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from privreal.distill.replay import SETTLE_S, reflex_stopped
from privreal.distill.rollout import Rollout, run_rollouts
from privreal.distill.segment import HALF_OPEN_M
from privreal.tasks.config import TaskConfig
from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint


def replay_recorded(r: Rollout, cfg: TaskConfig, held: bool) -> bool:
    """One open-loop replay of rollout `r`'s recorded joints; True for a success the reflex
    (`ControlConfig.reflex_force_n`) would not have stopped."""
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
    closed = r.finger_target < HALF_OPEN_M  # per control step
    flips = np.flatnonzero(np.diff(closed.astype(int))) + 1
    ends = dict(zip(flips.tolist(), [*flips[1:].tolist(), len(closed)], strict=True))
    finger_speed = cfg.control.finger_speed_mps * r.dt_s  # per finger, m per physics step
    finger = float(r.finger_target[0])
    loads = []  # contact load after every physics step, N
    for c in range(len(closed)):
        if held and c in ends:
            target = float(r.finger_target[c : ends[c]].min()) if closed[c] else 0.04
            arm = r.q[c * r.substeps][None]
            moves = int(np.ceil(abs(target - finger) / finger_speed))
            for k in range(1, moves + int(SETTLE_S / r.dt_s) + 1):
                opening = finger + (target - finger) * min(1.0, k / max(moves, 1))
                env.physics_step(arm, np.array([opening]))
                loads.append(env.contact_load().copy())
            finger = target
        if not held:
            finger = float(r.finger_target[c])
        for t in range(c * r.substeps + 1, (c + 1) * r.substeps + 1):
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
    for mode, held in (("as_recorded", False), ("held_at_gripper_events", True)):
        result[mode] = sum(replay_recorded(r, world, held) for r in wins)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
