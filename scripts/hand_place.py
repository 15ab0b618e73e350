"""Where a checkpoint's deterministic policy puts its hand relative to the box, over time.

    python scripts/hand_place.py CHECKPOINT --stage S [--alpha A] [--episodes 64] [--seed 5]

Ordinary starts (what `play` and the curriculum count) in the physics of a chosen stage.
Prints one JSON object: success; the median TCP position in the box's frame (cm: x along
its 15 cm length, y across it, +y its side toward the table edge at the start, z up from its
centre) at chosen times and at the first step the gate opens, with the share of episodes
whose hand touches the box then; the share of gate-open steps with the TCP over the box's
footprint or beyond its ends (|x| > half length); and the resting box's x-y travel (m).
"""

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint

TIMES_S = (0.4, 1.0, 1.6, 2.4, 4.0, 8.0, 12.0)


def hand_place(path: Path, stage: int, alpha: float | None, episodes: int, seed: int) -> dict:
    """alpha: the virtual force's scale in stage 2 (None: its floor)."""
    ckpt = checkpoint.load(path)
    cfg = checkpoint.task_config_of(ckpt)
    cfg = cfg.replace(privileges=dataclasses.replace(cfg.privileges, pregrasp_start_fraction=0.0))
    policy = checkpoint.policy_from_checkpoint(ckpt)
    env = BoxEnv(cfg, episodes, seed=seed, help_starts=False)
    env.set_privileges(stage, 0.0, alpha or cfg.privileges.alpha_min, 0)
    env.reset(np.arange(episodes))
    obs, _ = env.observe()
    half = env.half_size.copy()
    steps = {round(t / env.dt): t for t in TIMES_S if round(t / env.dt) < env.max_steps}
    at_time = {}
    first_gate = np.full((episodes, 3), np.nan)
    first_touch = np.zeros(episodes, dtype=bool)
    gate_steps = over_box = beyond_end = 0
    travel = np.zeros(episodes)
    success = np.zeros(episodes, dtype=bool)
    active = np.ones(episodes, dtype=bool)
    for step in range(env.max_steps):
        box_xy, resting = env.object_pos()[:, :2].copy(), env.box_resting()
        result = env.step(policy(obs))
        obs = result.obs
        success |= result.success & active
        # A finished episode's state is already its successor's (env.step resets it).
        live = active & ~(result.terminated | result.truncated)
        to_tcp = env.tcp_pos() - env.object_pos()
        local = np.einsum("nji,nj->ni", env._object_rot(), to_tcp) * 100.0  # box frame, cm
        gate = live & env.gate
        new = gate & np.isnan(first_gate[:, 0])
        first_gate[new] = local[new]
        first_touch[new] = env.hand_object_contact()[0][new] > 0
        inside = np.all(np.abs(local[:, :2]) < half[:, :2] * 100.0, axis=1)
        gate_steps += gate.sum()
        over_box += (gate & inside).sum()
        beyond_end += (gate & (np.abs(local[:, 0]) > half[:, 0] * 100.0)).sum()
        moved = np.linalg.norm(env.object_pos()[:, :2] - box_xy, axis=1)
        travel += np.where(live & resting, moved, 0.0)
        if step + 1 in steps and live.any():
            at_time[f"{steps[step + 1]:.1f}s"] = {
                "episodes": int(live.sum()),
                "tcp_in_box_frame_cm": np.median(local[live], axis=0).round(1).tolist(),
                "touching": float(np.mean(env.hand_object_contact()[0][live] > 0)),
            }
        active = live
    opened = ~np.isnan(first_gate[:, 0])
    return {
        "checkpoint": str(path),
        "stage": stage,
        "alpha": alpha,
        "episodes": episodes,
        "success": float(success.mean()),
        "median_tcp_in_box_frame_cm": at_time,
        "gate_opened": float(opened.mean()),
        "at_first_gate_open": {
            "tcp_in_box_frame_cm": (
                np.median(first_gate[opened], axis=0).round(1).tolist() if opened.any() else None
            ),
            "touching": float(first_touch[opened].mean()) if opened.any() else None,
        },
        "gate_open_tcp_over_box": float(over_box / gate_steps) if gate_steps else None,
        "gate_open_tcp_beyond_an_end": float(beyond_end / gate_steps) if gate_steps else None,
        "resting_box_travel_m": {
            "mean": float(travel.mean()),
            "share_over_10cm": float(np.mean(travel > 0.1)),
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--stage", type=int, default=2)
    parser.add_argument("--alpha", type=float, default=None)
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    result = hand_place(args.checkpoint, args.stage, args.alpha, args.episodes, args.seed)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
