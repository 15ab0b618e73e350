"""Is the stage-3 push-grasp feasible in an episode? A fixed script, real table, no force.

    python scripts/scripted_push_turn_grasp.py [--episodes 12] [--randomization default]

From an ordinary start: turn to pointing down (fingers closed) behind the box's -y face,
push it until it overhangs the +y table edge by about 4 cm, back off and rise, turn back for
the side grasp beyond the edge, go down, move in 2.5 cm, close, lift to the goal. Each move
ends when the TCP is within 8 mm and 0.05 rad of its target or after a step budget. It reads
the box once per move and ignores its yaw, so it is a lower bound on what a policy can do.
Prints one JSON object: the success rate, and per episode success, the control steps the
script used and the box's overhang after the push.
"""

import argparse
import json

import numpy as np

from privreal.sim.scene import TABLE_TOP_Z
from privreal.tasks.config import task_config
from privreal.tasks.env import SIDE_GRASP_ROT, BoxEnv, rotation_error
from privreal.tasks.scripted import toward

# Pointing down with the fingers along y: the side grasp turned 90 deg about x.
PUSH_ROT = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]) @ SIDE_GRASP_ROT


def episode(env: BoxEnv) -> dict:
    """Run the script in env 0 (already reset to stage 3) until its end or the episode's."""
    cfg = env.cfg
    edge = cfg.scene.table_center_xy[1] + cfg.scene.table_half_xy[1]
    half_y, mid = env.half_size[0, 1], TABLE_TOP_Z + env.half_size[0, 2]
    obs, _ = env.observe()
    state = {"obs": obs, "success": False, "steps": 0}

    def move(target, rot, grip, budget):
        for i in range(budget):
            tcp_rot = env._site_xmat[0, env._tcp_site].reshape(1, 3, 3)
            near = np.linalg.norm(env.tcp_pos()[0] - target) < 0.008
            if i > 3 and near and np.linalg.norm(rotation_error(tcp_rot, rot)) < 0.05:
                return
            action = np.zeros((1, 9))
            action[:, :6] = toward(state["obs"], np.asarray(target, dtype=float)[None], rot)
            action[0, 6] = grip
            result = env.step(action)
            state["obs"], state["steps"] = result.obs, state["steps"] + 1
            state["success"] |= bool(result.success[0])
            if result.terminated[0] or result.truncated[0]:
                raise StopIteration

    box = env.object_pos()[0].copy()
    pushed = box
    try:
        behind = box[1] - half_y - 0.04
        move((box[0], behind, mid + 0.12), PUSH_ROT, -1, 60)
        move((box[0], behind, mid), PUSH_ROT, -1, 30)
        push_to = edge + 0.04 - 2 * half_y - 0.026  # the TCP's y for a 4 cm overhang
        move((env.object_pos()[0, 0], push_to, mid), PUSH_ROT, -1, 80)
        pushed = env.object_pos()[0].copy()
        move((pushed[0], push_to - 0.02, mid), PUSH_ROT, -1, 6)
        move((pushed[0], push_to - 0.02, mid + 0.12), PUSH_ROT, -1, 25)
        box = env.object_pos()[0].copy()
        end = box[1] + half_y
        move((box[0], end + 0.06, mid + 0.12), SIDE_GRASP_ROT, 1, 50)
        move((box[0], end + 0.06, mid), SIDE_GRASP_ROT, 1, 30)
        move((box[0], end - 0.025, mid), SIDE_GRASP_ROT, 1, 25)
        move((box[0], end - 0.025, mid), SIDE_GRASP_ROT, -1, 15)
        move((box[0], end - 0.025, 0.2), SIDE_GRASP_ROT, -1, 30)
        move(env.goal[0], SIDE_GRASP_ROT, -1, 60)
    except StopIteration:
        pass
    overhang = pushed[1] + half_y - edge
    return {"success": state["success"], "steps": state["steps"], "overhang_m": round(overhang, 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--randomization", default="default")
    args = parser.parse_args()
    cfg = task_config("push-grasp", randomization=args.randomization)
    runs = []
    for seed in range(args.episodes):
        env = BoxEnv(cfg, 1, seed=seed, nthread=1)
        env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
        env.reset(np.array([0]))
        runs.append(episode(env))
    rate = float(np.mean([r["success"] for r in runs]))
    print(json.dumps({"episode_steps": cfg.max_episode_steps, "success": rate, "episodes": runs}))


if __name__ == "__main__":
    main()
