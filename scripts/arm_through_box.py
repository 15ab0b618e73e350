"""Which arm links pass through the box in a policy's successful episodes?

    python scripts/arm_through_box.py CKPT [--episodes 96] [--seed 0]

Plays CKPT without privileges in its own task config (`BoxEnv` in record mode, one env per
episode, the episode ends at its first success, as `distill` records it) and tracks each
arm link's signed distance to the box (MuJoCo's geom distance, m, negative inside, read at
most `ARM_DISTANCE_CUTOFF_M`) at every control step. Prints one JSON object: successes, and
per link of the successful episodes how many went inside the box and the deepest distance
(cm). With `SceneConfig.arm_object_collision` the links cannot go inside at the real table.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from privreal.sim.scene import ARM_BODIES
from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--episodes", type=int, default=96)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    ckpt = checkpoint.load(args.checkpoint)
    cfg = checkpoint.task_config_of(ckpt)
    policy = checkpoint.policy_from_checkpoint(ckpt)
    n = args.episodes
    env = BoxEnv(cfg, n, seed=args.seed, nthread=2, record=True)
    adr = [env._sensor_adr[f"{b}_object_distance"] for b in ARM_BODIES]
    nearest = np.full((n, len(ARM_BODIES)), np.inf)
    done, success = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    obs, _ = env.observe()
    while not done.all():  # finished envs reset and go on; their rows no longer count
        result = env.step(policy(obs))
        obs = result.obs
        nearest[~done] = np.minimum(nearest[~done], env._sensor[~done][:, adr])
        success |= result.success & ~done
        done |= result.terminated | result.truncated | result.success
    inside = nearest[success] < 0
    print(
        json.dumps(
            {
                "checkpoint": str(args.checkpoint),
                "episodes": n,
                "successes": int(success.sum()),
                "inside_by_link": {
                    b: int(k) for b, k in zip(ARM_BODIES, inside.sum(axis=0), strict=True)
                },
                "deepest_cm_by_link": {
                    b: round(float(d) * 100, 1)
                    for b, d in zip(
                        ARM_BODIES, nearest[success].min(axis=0, initial=np.inf), strict=True
                    )
                },
                "successes_with_a_link_inside": int(inside.any(axis=1).sum()),
            }
        )
    )


if __name__ == "__main__":
    main()
