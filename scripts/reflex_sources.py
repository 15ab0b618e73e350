"""Which contact would trip the reflex first: a checkpoint's deterministic policy from
ordinary starts with the reflex off, per source the 5-step median of its largest world-axis
force against the reflex's 20 N.

    python scripts/reflex_sources.py CHECKPOINT [--stage 1 --delta-r 0.3] [--episodes 32]

Sources: the robot's contacts with the box, with the virtual table, and with pivot-grasp's
walls' copies on it (`robot_walls`). Each episode counts once, for the source that passes
first (or "none"); its step is the control step (from 0) whose window first passes. One JSON
object on stdout.
"""

import argparse
import dataclasses
import json

import numpy as np

from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint

SOURCES = {"box": "robot_object", "table": "robot_table", "walls": "robot_walls"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--stage", type=int, default=1)
    parser.add_argument("--delta-r", type=float, default=0.3)
    parser.add_argument("--alpha", type=float, default=0.85)
    parser.add_argument("--episodes", type=int, default=32)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    ckpt = checkpoint.load(args.checkpoint)
    cfg, policy = checkpoint.task_config_of(ckpt), checkpoint.policy_from_checkpoint(ckpt)
    threshold, window = cfg.control.reflex_force_n, cfg.control.reflex_window_steps
    cfg = cfg.replace(
        privileges=dataclasses.replace(cfg.privileges, pregrasp_start_fraction=0.0),
        control=dataclasses.replace(cfg.control, reflex_force_n=None),
    )
    n = args.episodes
    env = BoxEnv(cfg, n, seed=args.seed)
    env.set_privileges(args.stage, args.delta_r, args.alpha, 0)
    env.reset(np.arange(n))
    sources = {k: env._sensor_adr[v] for k, v in SOURCES.items() if v in env._sensor_adr}
    obs, _ = env.observe()
    loads = []  # per control step (n, S) N, S = len(sources)
    for _ in range(env.max_steps - 1):  # the last step would reset every env
        obs = env.step(policy(obs)).obs
        s = env._sensor
        loads.append(
            np.stack([np.abs(s[:, a + 1 : a + 4]).max(axis=1) for a in sources.values()], 1)
        )
    loads = np.array(loads)
    median = np.stack(
        [np.median(loads[t - window + 1 : t + 1], axis=0) for t in range(window - 1, len(loads))]
    )
    over = median > threshold  # (T - window + 1, n, S): median[j] ends at step j + window - 1
    first = np.where(over.any(axis=0), over.argmax(axis=0) + window - 1, len(loads))  # (n, S)
    counts = dict.fromkeys([*sources, "none"], 0)
    for i in range(n):
        j = int(np.argmin(first[i]))
        counts[list(sources)[j] if first[i, j] < len(loads) else "none"] += 1
    print(
        json.dumps(
            {
                "checkpoint": args.checkpoint,
                "iteration": ckpt["infos"]["iteration"],
                "stage": args.stage,
                "delta_r_m": args.delta_r,
                "episodes": n,
                "first_over_threshold": counts,
                "median_first_step": {
                    k: float(np.median(first[first[:, j] < len(loads), j]))
                    if (first[:, j] < len(loads)).any()
                    else None
                    for j, k in enumerate(sources)
                },
            }
        )
    )


if __name__ == "__main__":
    main()
