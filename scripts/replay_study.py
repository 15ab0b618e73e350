"""How well do a policy's distilled trajectories replay open-loop? One distill, its rates.

    python scripts/replay_study.py CKPT [--episodes 96] [--seed 0] [--set NAME=JSON ...]

Runs `privreal.distill.pipeline.distill` on CKPT's rollouts (default randomization) with
`DistillConfig` fields changed by `--set` (e.g. `smoothing_cutoff_hz=2.0`, `keep_pace=false`),
keeping every trajectory that passes the checks, into a temporary library, and prints one
JSON object: the config changes, rollouts, successes, what was dropped, and each kept
trajectory's replay success rate (1 nominal + 8 perturbed open-loop replays), best first.
"""

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

from privreal.distill.pipeline import DistillConfig, distill
from privreal.io.library import read_library
from privreal.train import checkpoint


def _name_value(text: str) -> tuple[str, object]:
    name, sep, value = text.partition("=")
    if not sep or name not in DistillConfig.__dataclass_fields__:
        raise argparse.ArgumentTypeError(f"{text!r} is not DISTILLCONFIG_FIELD=JSON")
    return name, json.loads(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--episodes", type=int, default=96)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--set", type=_name_value, action="append", default=[])
    args = parser.parse_args()
    ckpt = checkpoint.load(args.checkpoint)
    changes = dict(args.set)
    dcfg = dataclasses.replace(
        DistillConfig(episodes=args.episodes, seed=args.seed, max_trajectories=args.episodes),
        **changes,
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "study.mcap"
        summary = distill(
            checkpoint.policy_from_checkpoint(ckpt),
            checkpoint.task_config_of(ckpt),
            dcfg,
            out,
            progress=False,
        )
        rates = [t.replay_success_rate for t in read_library(out).trajectories]
    print(
        json.dumps(
            {
                "set": changes,
                "rollouts": summary["rollouts"],
                "successes": summary["successes"],
                "dropped": summary["dropped"],
                "replay_success_rates": [round(r, 3) for r in rates],
                "mean_replay_success_rate": round(sum(rates) / len(rates), 3) if rates else None,
            }
        )
    )


if __name__ == "__main__":
    main()
