"""distill: policy -> rollouts -> filter -> segment -> smooth/retime -> check -> replay -> file."""

import dataclasses
import sys
from collections import Counter
from pathlib import Path

import numpy as np
from tqdm import tqdm

from privreal import __version__
from privreal.check import Table, check_trajectory
from privreal.distill.filter import FilterConfig, filter_rollouts
from privreal.distill.replay import replay_trajectory
from privreal.distill.rollout import Policy, Rollout, run_rollouts
from privreal.distill.segment import segment_rollout
from privreal.errors import CheckFailed, RetimeFailed
from privreal.io.atomic import check_writable_target
from privreal.io.library import write_library
from privreal.retime import retime, smooth_and_reduce
from privreal.robot.limits import RobotLimits, load_limits
from privreal.sim.scene import TABLE_TOP_Z, SceneConfig, wall_boxes
from privreal.tasks.config import TaskConfig
from privreal.trajectory import ArmSegment, Library, Trajectory


@dataclasses.dataclass(frozen=True)
class DistillConfig:
    """Pipeline settings; written into the library's provenance."""

    episodes: int = 256
    seed: int = 0
    robot: str = "panda"
    safety: float = 0.5  # fraction of the velocity, acceleration and jerk limits used
    # Extra factor on the jerk limit for retiming. At Franka's published jerk limits the
    # torque rate (M(q) * jerk) reaches 6-10x its 1000 Nm/s limit on these paths; jerk at
    # 0.5 * 0.06 = 3 % of the limit keeps it near 0.6 of its limit (docs/benchmarks.md).
    jerk_scale: float = 0.06
    # Low-pass of the recorded joint path, Hz. 2 Hz moved the hand up to 2.5 cm off the
    # policy's path (0.023-0.026 rad) and no distilled push-grasp replayed to a success; 4 Hz
    # keeps it within about 1 cm (docs/RESULTS.md, section 27).
    smoothing_cutoff_hz: float = 4.0
    # Retime no faster along the path than the policy moved (toppra's path-speed cap from the
    # recorded times): pushed faster, a box slides elsewhere. False: as fast as the limits
    # allow (session 29's push-grasp policy: its trajectories replayed to a success 0.08 of
    # the time on average, against 0.28; docs/RESULTS.md, section 27).
    keep_pace: bool = True
    reduction_tolerance_rad: float = 2e-3
    grasp_force_n: float = 20.0
    replay_perturbations: int = 8
    max_trajectories: int = 16  # most robust kept in the library
    filter: FilterConfig = FilterConfig()


def distill(
    policy: Policy,
    cfg: TaskConfig,
    dcfg: DistillConfig,
    out: Path,
    start_q: np.ndarray | None = None,
    provenance: dict | None = None,
    progress: bool = True,
) -> dict:
    """Run the whole pipeline and write `out` (traj.mcap). Returns the summary.

    Raises CheckFailed (exit 1) when no rollout survives, writing nothing.
    """
    out = Path(out)
    check_writable_target(out)
    limits = load_limits(dcfg.robot)
    start_q = np.asarray(cfg.scene.initial_arm_q if start_q is None else start_q, dtype=float)
    table = scene_table(cfg.scene)
    rollouts = run_rollouts(policy, cfg, dcfg.episodes, dcfg.seed, progress=progress)
    successes = sum(r.success for r in rollouts)
    kept, dropped_rollouts = filter_rollouts(rollouts, dcfg.filter)
    dropped = Counter({reason: len(rs) for reason, rs in dropped_rollouts.items()})
    # The robot-table force peaks of the rollouts dropped for touching the table, N: how
    # far past the filter's margin they went (push-grasp's: 30-91 N, docs/RESULTS.md, 28).
    table_peaks = sorted(
        round(r.max_table_force_n, 1) for r in dropped_rollouts.get("table_contact", [])
    )
    trajectories = []
    for r in tqdm(kept, desc="retime+check", unit="traj", disable=not progress, file=sys.stderr):
        try:
            traj = _trajectory(r, start_q, cfg, dcfg, limits)
        except RetimeFailed:
            dropped["retime_failed"] += 1
            continue
        traj.checks = check_trajectory(traj, limits, table)
        # Hard (Franka "necessary") limits decide; recommended ones (torque, torque rate,
        # Cartesian) stay in the checks for validate to report.
        failed = [name for name, c in traj.checks.items() if c["necessary"] and not c["ok"]]
        if failed:
            dropped[f"check_{failed[0]}"] += 1
            continue
        trajectories.append(traj)
    summary = {
        "rollouts": len(rollouts),
        "successes": successes,
        "dropped": dict(dropped),
        "table_contact_peaks_n": table_peaks,
        "out": str(out),
    }
    if not trajectories:
        raise CheckFailed(
            f"no rollout produced a valid trajectory ({successes} of {len(rollouts)} rollouts "
            f"succeeded; dropped: {dict(dropped) or 'none'}); train the policy further or "
            "distill more episodes"
        )
    prov = {
        "privreal_version": __version__,
        "seed": dcfg.seed,
        "robot": dcfg.robot,
        "limits": limits.to_dict(),
        "task": cfg.task,
        "task_config": cfg.to_dict(),
        "randomization": dataclasses.asdict(cfg.randomization),
        "distill_config": dataclasses.asdict(dcfg),
        "start_q": start_q.tolist(),
        "table_z_m": table.top_z_m,
        "table_xy_bounds_m": list(table.xy_bounds_m),
        "table_walls_m": [list(w) for w in table.walls_m],
        **(provenance or {}),
    }
    for traj in tqdm(
        trajectories, desc="replay", unit="traj", disable=not progress, file=sys.stderr
    ):
        traj.replay_success_rate = replay_trajectory(traj, prov, dcfg.replay_perturbations)
    trajectories.sort(key=lambda t: -(t.replay_success_rate or 0.0))  # stable: ties by index
    trajectories = trajectories[: dcfg.max_trajectories]
    write_library(out, Library(trajectories=trajectories, provenance=prov))
    summary["trajectories"] = len(trajectories)
    summary["best"] = {
        "id": trajectories[0].id,
        "replay_success_rate": trajectories[0].replay_success_rate,
    }
    return summary


def scene_table(scene: SceneConfig) -> Table:
    """The scene's real table (top, footprint and walls, robot base frame), as the checks
    judge it."""
    (cx, cy), (hx, hy) = scene.table_center_xy, scene.table_half_xy
    walls = tuple((*centre, *half) for _, centre, half in wall_boxes(scene))
    return Table(TABLE_TOP_Z, (cx - hx, cx + hx, cy - hy, cy + hy), walls)


def _trajectory(
    r: Rollout, start_q: np.ndarray, cfg: TaskConfig, dcfg: DistillConfig, limits: RobotLimits
) -> Trajectory:
    steps = []
    retime_limits = dataclasses.replace(limits, dddq_max=limits.dddq_max * dcfg.jerk_scale)
    pieces = segment_rollout(r, start_q, dcfg.grasp_force_n, cfg.control.finger_speed_mps)
    current = start_q
    for piece in pieces:
        rows = np.array([row for row, _ in piece.gripper], dtype=int)
        if len(piece.q) <= 2:  # a move to the rollout's first pose: as fast as allowed
            waypoints, times = piece.q, None
            at = np.zeros(len(rows), dtype=int)
        else:
            waypoints, times = smooth_and_reduce(
                piece.q,
                piece.dt_s,
                dcfg.smoothing_cutoff_hz,
                dcfg.reduction_tolerance_rad,
                keep_rows=rows,
            )
            at = np.searchsorted(np.round(times / piece.dt_s).astype(int), rows)
            times = times if dcfg.keep_pace else None
        # Start exactly where the previous segment ended (ruckig lands within ~1e-8 rad).
        waypoints = np.vstack([current, waypoints[1:]])
        res = retime(waypoints, retime_limits, dcfg.safety, waypoint_times_s=times)
        current = res.segment.q[-1]
        actions = [
            dataclasses.replace(action, at_s=float(res.waypoint_times_s[k]))
            for k, (_, action) in zip(at, piece.gripper, strict=True)
        ]
        steps.append(
            ArmSegment(
                q=res.segment.q,
                dq=res.segment.dq,
                ddq=res.segment.ddq,
                payload_kg=piece.payload_kg,
                gripper_actions=actions,
            )
        )
    info = {
        "rollout": r.index,
        "goal": r.goal.tolist(),
        "randomization": r.randomization,
        "max_table_force_n": r.max_table_force_n,
        "min_arm_object_distance_m": r.min_arm_object_distance_m,
        "contact_events": r.contact_events,
        "final_object_pos": r.final_object_pos.tolist(),
    }
    return Trajectory(
        id=f"traj_{r.index:04d}", object_pose=r.object_pose, start_q=start_q, steps=steps, info=info
    )
