"""Rollouts under domain randomization, no privileges, recorded at physics rate."""

import dataclasses

import numpy as np
from tqdm import tqdm

from privreal.tasks.config import TaskConfig
from privreal.tasks.env import BoxEnv
from privreal.train.evaluate import Policy

TABLE_CONTACT_N = 0.5  # robot <-> table force that counts as touching, N


@dataclasses.dataclass
class Rollout:
    """One recorded episode; it ends at its first success (the object held at the goal), when
    the object falls, or at the time limit.

    q: arm joints at every physics step (T, 7) rad, row 0 the initial state; fingers: (T, 2) m;
    finger_target: per-finger opening commanded at each control step (C,) m; dt_s: physics
    step; tcp: TCP position per control step (C, 3) m; goal (3,) m; randomization: what was
    drawn at reset; max_table_force_n: largest robot <-> table contact force;
    min_arm_object_distance_m: closest the arm links (not the hand: they do not collide with
    the box in simulation) came to the box, at control steps, negative inside it; contact_events:
    intervals of control steps [first, last] with robot <-> table contact ("table") and with
    the object between both finger pads ("grasp").
    """

    index: int
    success: bool
    q: np.ndarray
    fingers: np.ndarray
    finger_target: np.ndarray
    tcp: np.ndarray
    goal: np.ndarray
    dt_s: float
    substeps: int
    randomization: dict
    max_table_force_n: float
    min_arm_object_distance_m: float
    final_object_pos: np.ndarray
    contact_events: list[dict]

    @property
    def object_pose(self) -> tuple[float, float, float]:
        return tuple(self.randomization["object_pose"])


def run_rollouts(
    policy: Policy,
    cfg: TaskConfig,
    episodes: int,
    seed: int,
    nthread: int = 2,
    max_envs: int = 128,
    progress: bool = True,
) -> list[Rollout]:
    """`episodes` deterministic-policy episodes in stage-3 physics, each recorded."""
    out: list[Rollout] = []
    bar = tqdm(total=episodes, desc="rollouts", unit="ep", disable=not progress)
    round_seed = seed
    while len(out) < episodes:
        n = min(max_envs, episodes - len(out))
        env = BoxEnv(cfg, n, seed=round_seed, nthread=nthread, record=True)
        round_seed += 1
        out += _one_round(env, policy, first_index=len(out))
        bar.update(n)
    bar.close()
    return out


def _one_round(env: BoxEnv, policy: Policy, first_index: int) -> list[Rollout]:
    n = env.num_envs
    drawn = [dict(d) for d in env.randomization_drawn]
    goal = env.goal.copy()
    start = np.concatenate([env.arm_q(), env.finger_q()], axis=1)  # (n, 9): arm, fingers
    qs = [[start[i][None]] for i in range(n)]
    targets = [[] for _ in range(n)]
    tcps = [[] for _ in range(n)]
    table_force = [[] for _ in range(n)]
    arm_distance = np.full(n, np.inf)
    grasped = [[] for _ in range(n)]
    active = np.ones(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    final_obj = np.zeros((n, 3))
    obs, _ = env.observe()
    while active.any():
        r = env.step(policy(obs))
        for i in np.flatnonzero(active):
            qs[i].append(env.substep_qpos[i])
            targets[i].append(env.step_finger_target[i])
            tcps[i].append(env.step_tcp_pos[i])
            table_force[i].append(r.robot_table_force[i])
            arm_distance[i] = min(arm_distance[i], env.step_arm_object_distance[i])
            grasped[i].append(bool((r.pad_contacts[i] > 0).all()))
        done = (r.terminated | r.truncated | r.success) & active  # ends at the goal
        success[done] = r.success[done]
        final_obj[done] = env.step_object_pos[done]
        active &= ~done
        obs = r.obs
    rollouts = []
    for i in range(n):
        q = np.concatenate(qs[i])
        rollouts.append(
            Rollout(
                index=first_index + i,
                success=bool(success[i]),
                q=q[:, :7],
                fingers=q[:, 7:9],
                finger_target=np.array(targets[i]),
                tcp=np.array(tcps[i]),
                goal=goal[i],
                dt_s=env.cfg.scene.timestep_s,
                substeps=env.cfg.control.substeps,
                randomization=drawn[i],
                max_table_force_n=float(max(table_force[i])),
                min_arm_object_distance_m=float(arm_distance[i]),
                final_object_pos=final_obj[i],
                contact_events=_intervals(np.array(table_force[i]) > TABLE_CONTACT_N, "table")
                + _intervals(np.array(grasped[i]), "grasp"),
            )
        )
    return rollouts


def _intervals(flags: np.ndarray, kind: str) -> list[dict]:
    """Runs of True in flags (C,) as [{"kind", "first", "last"}] (control-step indices)."""
    edges = np.diff(np.r_[0, flags.astype(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [
        {"kind": kind, "first": int(a), "last": int(b)} for a, b in zip(starts, ends, strict=True)
    ]
