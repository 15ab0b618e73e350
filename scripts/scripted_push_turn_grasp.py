"""Is the stage-3 push-grasp feasible in an episode? A fixed script, real table, no force.

    python scripts/scripted_push_turn_grasp.py [--episodes 12] [--randomization default]
        [--push-raise M] [--table-half-y M] [--armature KGM2]

From an ordinary start: turn to pointing down (fingers closed) behind the box's -y face,
push it until it overhangs the +y table edge by about 4 cm, back off and rise, turn back for
the side grasp beyond the edge, go down, move in 2.5 cm, close, lift to the goal. Each move
ends when the TCP is within 8 mm and 0.05 rad of its target or after a step budget. It reads
the box once per move and ignores its yaw, so it is a lower bound on what a policy can do.
`--push-raise M` pushes with the TCP M (m) above the box's mid-height (the demo starts'
script pushes at 0). `--table-half-y` sets the table's half width (push-grasp's: 0.2 m, the
+y edge there), `--armature` every arm joint's armature in place of robots/panda.toml's
(Menagerie's 0.1 kg m^2 reproduces the servo chatter of docs/RESULTS.md, section 21).
Prints one JSON object: the success rate, the share of control steps in which a servo
chattered (some arm joint's velocity changed sign between at least 4 of the 7 pairs of
consecutive physics steps, above 0.3 rad/s both times), the failures counted by how and in
which move they ended ("reflex@in": the reflex stopped the robot while it moved in to the
grasp), and per episode the box's start x (m), success, the control steps to the success
(or to the script's end), the box's overhang after the push and that end.
"""

import argparse
import collections
import dataclasses
import json

import numpy as np

from privreal.sim import scene
from privreal.tasks.config import task_config
from privreal.tasks.env import BoxEnv
from privreal.tasks.scripted import push_turn_grasp


def count_chatter(env: BoxEnv) -> list[bool]:
    """Wrap env.step (env made with record=True) to append, per control step, whether a
    servo chattered in it (`BoxEnv.servo_chatter`); returns the list it appends to."""
    step, chattered = env.step, []

    def recording_step(action):
        result = step(action)
        chattered.append(bool(env.servo_chatter()[0]))
        return result

    env.step = recording_step
    return chattered


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--randomization", default="default")
    parser.add_argument("--push-raise", type=float, default=0.0, metavar="M")
    parser.add_argument("--table-half-y", type=float, default=None, metavar="M")
    parser.add_argument("--armature", type=float, default=None, metavar="KGM2")
    args = parser.parse_args()
    cfg = task_config("push-grasp", randomization=args.randomization)
    if args.table_half_y is not None:
        half = (cfg.scene.table_half_xy[0], args.table_half_y)
        cfg = cfg.replace(scene=dataclasses.replace(cfg.scene, table_half_xy=half))
    if args.armature is not None:
        sim = {**scene.sim_params(), "armature": [args.armature] * 7}
        scene.sim_params = lambda: sim
    runs, chattered = [], []
    for seed in range(args.episodes):
        env = BoxEnv(cfg, 1, seed=seed, nthread=1, record=True)
        env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
        env.reset(np.array([0]))
        steps = count_chatter(env)
        box_x = round(float(env.object_pos()[0, 0]), 3)
        run = push_turn_grasp(env, args.push_raise)
        chattered += steps
        keys = ("success", "steps", "overhang_m", "end", "end_move")
        runs.append({"box_x_m": box_x, **{k: run[k] for k in keys}})
    rate = float(np.mean([r["success"] for r in runs]))
    ends = collections.Counter(f"{r['end']}@{r['end_move']}" for r in runs if not r["success"])
    summary = {
        "episode_steps": cfg.max_episode_steps,
        "push_raise_m": args.push_raise,
        "table_half_xy_m": list(cfg.scene.table_half_xy),
        "armature_kgm2": scene.sim_params()["armature"],
        "success": rate,
        "chattering_step_share": round(float(np.mean(chattered)), 3),
    }
    print(json.dumps({**summary, "failures": dict(ends), "episodes": runs}))


if __name__ == "__main__":
    main()
