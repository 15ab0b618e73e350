"""Is the stage-3 push-grasp feasible in an episode? A fixed script, real table, no force.

    python scripts/scripted_push_turn_grasp.py [--episodes 12] [--randomization default]
        [--push-raise M]

From an ordinary start: turn to pointing down (fingers closed) behind the box's -y face,
push it until it overhangs the +y table edge by about 4 cm, back off and rise, turn back for
the side grasp beyond the edge, go down, move in 2.5 cm, close, lift to the goal. Each move
ends when the TCP is within 8 mm and 0.05 rad of its target or after a step budget. It reads
the box once per move and ignores its yaw, so it is a lower bound on what a policy can do.
`--push-raise M` pushes with the TCP M (m) above the box's mid-height (the demo starts'
script pushes at 0).
Prints one JSON object: the success rate, the failures counted by how and in which move
they ended ("reflex@in": the reflex stopped the robot while it moved in to the grasp), and
per episode success, the control steps to the success (or to the script's end), the box's
overhang after the push and that end.
"""

import argparse
import collections
import json

import numpy as np

from privreal.tasks.config import task_config
from privreal.tasks.env import BoxEnv
from privreal.tasks.scripted import push_turn_grasp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--randomization", default="default")
    parser.add_argument("--push-raise", type=float, default=0.0, metavar="M")
    args = parser.parse_args()
    cfg = task_config("push-grasp", randomization=args.randomization)
    runs = []
    for seed in range(args.episodes):
        env = BoxEnv(cfg, 1, seed=seed, nthread=1)
        env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
        env.reset(np.array([0]))
        run = push_turn_grasp(env, args.push_raise)
        runs.append({k: run[k] for k in ("success", "steps", "overhang_m", "end", "end_move")})
    rate = float(np.mean([r["success"] for r in runs]))
    ends = collections.Counter(f"{r['end']}@{r['end_move']}" for r in runs if not r["success"])
    summary = {"episode_steps": cfg.max_episode_steps, "push_raise_m": args.push_raise}
    print(json.dumps({**summary, "success": rate, "failures": dict(ends), "episodes": runs}))


if __name__ == "__main__":
    main()
