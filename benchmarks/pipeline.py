"""The distillation pipeline, end to end and per stage; prints one JSON object.

distill_s: `distill` with 256 episodes (rollouts, filter, segment, smooth, retime, check,
replay, MCAP) on this machine, of the shipped push-grasp policy (policies/push_grasp.pt, its
task and default randomization); rollout_s: the rollouts alone in the same run (the baseline
the rest is measured against). The retime/validation figures come from retime_check.py.
Run: python benchmarks/pipeline.py [--episodes 256]
"""

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from retime_check import measure  # noqa: E402

from privreal.distill.pipeline import DistillConfig, distill  # noqa: E402
from privreal.distill.rollout import run_rollouts  # noqa: E402
from privreal.paths import POLICIES_DIR  # noqa: E402
from privreal.train import checkpoint  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=256)
    args = parser.parse_args()
    ckpt = checkpoint.load(POLICIES_DIR / "push_grasp.pt")
    cfg = checkpoint.task_config_of(ckpt)
    policy = checkpoint.policy_from_checkpoint(ckpt)
    t0 = time.perf_counter()
    run_rollouts(policy, cfg, args.episodes, seed=0, progress=False)
    rollout_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = distill(
            policy,
            cfg,
            DistillConfig(episodes=args.episodes),
            Path(tmp) / "traj.mcap",
            progress=False,
        )
        distill_s = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "episodes": args.episodes,
                "successes": summary["successes"],
                "trajectories": summary["trajectories"],
                "dropped": summary["dropped"],
                "distill_s": round(distill_s, 1),
                "rollout_s": round(rollout_s, 1),
                "distill_over_rollout": round(distill_s / rollout_s, 2),
                **measure(),
            }
        )
    )


if __name__ == "__main__":
    main()
