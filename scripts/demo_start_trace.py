"""What a checkpoint's deterministic policy does from demo or ordinary starts.

    python scripts/demo_start_trace.py CHECKPOINT [--demo-steps LO HI] [--own-stage]
        [--episodes 128] [--seed 3]
        [--hold-steps STEPS --hold-dims D ... [--hold-values V ...] [--hold-until-overhang M]]

Every episode starts at a state of the task's scripted rollouts (push-turn-grasp, or the
pivot-grasp's tip and grasp) from control steps [LO, HI) (`PrivilegeConfig.pregrasp_demo_steps`),
or without `--demo-steps` at an ordinary start, and runs to its end, in stage 3 or with
`--own-stage` under the checkpoint's curriculum state (stage, Delta_R, alpha). Printed as one
JSON object: success; where the starts have the TCP (median, cm: behind the box's -y face,
above its top; for an upright box not yet turned); the TCP's median displacement (x, y, z;
cm) and the box's median y travel (cm, + toward the table edge) after 5,
10, 20 and 30 steps; the mean action of the first 10 steps (x, y, z moves, and the turns about
x, y, z; before the env's clip to [-1, 1]); the share of episodes ended by the box falling off
the table (or a diverged simulation); and the episodes the reflex ended, by which contact was
pressing (the robot on the table, or the hand on the box: the one above `reflex_force_n` in
more of the four steps before), with the rollout step (start step plus episode step; for an
ordinary start the episode step), the TCP's height above the table (cm) and the hand's tilt
from pointing down (deg) at the last step before the reflex, as medians and ranges, the hand's
geoms that touched the box at the last step it pressed above the limit (episodes per geom:
"panda_hand body" is the housing), and the median over those episodes of the hand's force on
the box (x, y, z; N, world; median of the four steps). And success split by whether the
box's drawn mass and friction let it slide under the virtual force's full strength at the
stage played (its sliding friction mu m g below force_max_n x alpha where the stage has the
force, mu the larger of the box's and the table's coefficients, as MuJoCo takes it; stage 3
has no force, so every box is "above"): which starts the force could have pushed alone.
`--hold-steps STEPS --hold-dims D ...` is an intervention: over each episode's first STEPS
steps the policy's actions D (indices into the action: 2 the z move, 3-5 the turns) are
replaced by 0 (the TCP keeps its height or its orientation, as the script's push does), so
that whether the hand's rise or its turn is what ends the push can be measured, or by
`--hold-values V ...` (one per dim, in the action's units: `--hold-dims 1 2 --hold-values 0
-0.45` lowers the hand 0.9 cm a step in place, as the pivot script does before it touches
the face), so that whether a motion the policy does not make is what it lacks can be. With
`--hold-until-overhang M` an episode's hold ends early, once its box overhangs the table's +y
edge by M (m, the box's yaw ignored; the script pushes to 0.04).
"""

import argparse
import collections
import copy
import dataclasses
import json
from pathlib import Path

import mujoco
import numpy as np

from privreal.sim.scene import HAND_BODIES, TABLE_TOP_Z
from privreal.tasks.config import PrivilegeConfig, TaskConfig
from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint

AFTER_STEPS = (5, 10, 20, 30)


def demo_start_config(cfg: TaskConfig, demo_steps: tuple[int, int] | None) -> TaskConfig:
    """`cfg` with every start a demo start from control steps [LO, HI) of the scripted
    rollouts (64 of them if `cfg` has none), none from the keep share; with `demo_steps`
    None, every start ordinary."""
    demo = demo_steps is not None
    pc = dataclasses.replace(
        cfg.privileges,
        pregrasp_start_fraction=float(demo),
        pregrasp_demo_episodes=cfg.privileges.pregrasp_demo_episodes
        or PrivilegeConfig().pregrasp_demo_episodes,
        pregrasp_demo_share=1.0,
        pregrasp_demo_steps=demo_steps,
        pregrasp_demo_keep_share=0.0,
        # without a window there is none to move (ordinary starts)
        pregrasp_demo_advance_steps=cfg.privileges.pregrasp_demo_advance_steps if demo else 0,
    )
    return cfg.replace(privileges=pc)


def trace(
    path: Path,
    demo_steps: tuple[int, int] | None,
    episodes: int,
    seed: int,
    own_stage: bool = False,
    hold_steps: int = 0,
    hold_dims: tuple[int, ...] = (),
    hold_until_overhang_m: float = np.inf,
    hold_values: tuple[float, ...] | None = None,
) -> dict:
    held = np.zeros(len(hold_dims)) if hold_values is None else np.asarray(hold_values)
    if held.shape != (len(hold_dims),):
        raise SystemExit(f"--hold-values: {len(held)} values for {len(hold_dims)} --hold-dims")
    ckpt = checkpoint.load(path)
    demo = demo_steps is not None
    cfg = demo_start_config(checkpoint.task_config_of(ckpt), demo_steps)
    policy = checkpoint.policy_from_checkpoint(ckpt)
    env = BoxEnv(cfg, episodes, seed=seed, help_starts=demo)
    state = ckpt["infos"]["curriculum"]["state"]
    if own_stage:
        env.set_privileges(state["stage"], state["delta_r"], state["alpha"], 0)
    else:
        env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
    env.reset(np.arange(episodes))
    start_step = np.maximum(env.demo_step, 0)
    limit = cfg.control.reflex_force_n
    slide_n = env.box_sliding_friction_n()
    force_n = np.where(env.force_active(), env.privilege_schedule()[1], 0.0)  # (episodes,) N
    obs, _ = env.observe()
    tcp0, box0 = env.tcp_pos().copy(), env.object_pos().copy()
    behind_face = box0[:, 1] - env.half_size[:, 1] - tcp0[:, 1]  # (episodes,) m, the -y face
    above_top = tcp0[:, 2] - box0[:, 2] - env.half_size[:, 2]
    active = np.ones(episodes, dtype=bool)
    success = np.zeros(episodes, dtype=bool)
    table_press, hand_press = np.zeros((2, episodes, 4), dtype=bool)  # the last 4 steps
    hand_force = np.zeros((episodes, 4, 3))  # the hand's force on the box, N, world
    displacement, first_moves, reflexes = {}, [], []
    edge = cfg.scene.table_center_xy[1] + cfg.scene.table_half_xy[1]
    holding = np.ones(episodes, dtype=bool)
    fell = np.zeros(episodes, dtype=int)
    touching = [[] for _ in range(episodes)]  # hand geoms on the box, last step above limit
    model = copy.deepcopy(env.model)  # given each env's box size for the contact query
    data = mujoco.MjData(model)
    for t in range(env.max_steps):
        action = policy(obs)
        if t < 10:
            first_moves.append(action[:, :6].copy())
        holding &= env.object_pos()[:, 1] + env.half_size[:, 1] - edge < hold_until_overhang_m
        if t < hold_steps:
            action[np.ix_(holding, list(hold_dims))] = held
        height = env.tcp_pos()[:, 2] - TABLE_TOP_Z
        tilt = env._site_xmat[:, env._tcp_site, 8].copy()  # z of the TCP's z axis (a view)
        result = env.step(action)
        obs = result.obs
        success |= result.success & active
        fell += result.terminated & ~result.reflex & active
        for i in np.flatnonzero(result.reflex & active):
            on_table, on_box = table_press[i].sum(), hand_press[i].sum()
            reflexes.append(
                {
                    "by": "table" if on_table >= on_box else "box",
                    "rollout_step": int(start_step[i] + t + 1),
                    "tcp_height_cm": float(height[i] * 100),
                    "tilt_deg": float(np.degrees(np.arccos(np.clip(-tilt[i], -1, 1)))),
                    "hand_force_n": np.median(hand_force[i], axis=0),
                    "hand_geoms": touching[i],
                }
            )
        active &= ~(result.terminated | result.truncated)
        table_press = np.roll(table_press, 1, axis=1)
        hand_press = np.roll(hand_press, 1, axis=1)
        hand_force = np.roll(hand_force, 1, axis=1)
        hand_force[:, 0] = env.hand_object_contact()[1]
        table_press[:, 0] = np.abs(env.robot_table_contact()).max(axis=1) > limit
        hand_press[:, 0] = np.abs(env.hand_object_contact()[1]).max(axis=1) > limit
        for i in np.flatnonzero(hand_press[:, 0] & active):
            touching[i] = _hand_geoms_on_object(env, model, data, i)
        if t + 1 in AFTER_STEPS:
            tcp_moved = np.median(env.tcp_pos()[active] - tcp0[active], axis=0)
            box_dy = np.median(env.object_pos()[active, 1] - box0[active, 1])
            displacement[t + 1] = {
                "tcp_cm": np.round(tcp_moved * 100, 1).tolist(),
                "box_dy_cm": round(float(box_dy) * 100, 1),
                "live": int(active.sum()),
            }
        if not active.any():
            break

    def spread(key: str, by: str) -> list[float] | None:
        values = [r[key] for r in reflexes if r["by"] == by]
        if not values:
            return None
        return [round(float(np.percentile(values, q)), 1) for q in (0, 50, 100)]

    first_means = np.round(np.mean(first_moves, axis=(0, 1)), 2)  # (6,) moves, turns
    return {
        "demo_steps": list(demo_steps) if demo else None,
        "stage": [state["stage"], state["delta_r"], state["alpha"]] if own_stage else 3,
        "episodes": episodes,
        "start_tcp_cm": {
            "behind_near_face": round(100 * float(np.median(behind_face)), 1),
            "above_top": round(100 * float(np.median(above_top)), 1),
        },
        "hold": {
            "steps": hold_steps,
            "dims": list(hold_dims),
            "values": held.tolist(),
            "until_overhang_m": None if np.isinf(hold_until_overhang_m) else hold_until_overhang_m,
        },
        "success": float(success.mean()),
        "by_sliding_friction": {
            "virtual_force_n": round(float(force_n.max()), 2),
            "sliding_friction_n_min_median_max": np.round(
                np.percentile(slide_n, [0, 50, 100]), 2
            ).tolist(),
            **{
                name: {
                    "episodes": int(sel.sum()),
                    "success": float(success[sel].mean()) if sel.any() else None,
                }
                for name, sel in (
                    ("below_force", slide_n < force_n),
                    ("above_force", slide_n >= force_n),
                )
            },
        },
        "box_fell": float(fell.mean()),
        "after_steps": displacement,
        "first_10_steps_mean_move_action": first_means[:3].tolist(),
        "first_10_steps_mean_turn_action": first_means[3:].tolist(),
        "reflex": {
            by: {
                "episodes": sum(r["by"] == by for r in reflexes),
                "rollout_step_min_median_max": spread("rollout_step", by),
                "tcp_height_cm": spread("tcp_height_cm", by),
                "tilt_deg": spread("tilt_deg", by),
                "hand_geoms_on_box": dict(
                    collections.Counter(
                        g for r in reflexes if r["by"] == by for g in r["hand_geoms"]
                    )
                ),
                "median_hand_force_on_box_n": np.round(
                    np.median([r["hand_force_n"] for r in reflexes if r["by"] == by], axis=0), 1
                ).tolist()
                if any(r["by"] == by for r in reflexes)
                else None,
            }
            for by in ("table", "box")
        },
    }


def _hand_geoms_on_object(env: BoxEnv, m: mujoco.MjModel, data: mujoco.MjData, i: int) -> list[str]:
    """The hand's geoms touching the object in env i: a geom's name, or its body's + " body"
    (m: a copy of the env's model, given env i's box size here)."""
    obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "object")
    m.geom_size[obj] = env.half_size[i]
    m.geom_rbound[obj] = np.linalg.norm(env.half_size[i])
    m.geom_aabb[obj, 3:] = env.half_size[i]
    data.qpos[:] = env._qpos[i]
    data.qvel[:] = env._qvel[i]
    mujoco.mj_forward(m, data)
    names = set()
    for c in data.contact[: data.ncon]:
        if obj not in (c.geom1, c.geom2):
            continue
        g = c.geom2 if c.geom1 == obj else c.geom1
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
        if body in HAND_BODIES:
            names.add(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"{body} body")
    return sorted(names)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--demo-steps", type=int, nargs=2, default=None, metavar=("LO", "HI"))
    parser.add_argument("--own-stage", action="store_true")
    parser.add_argument("--episodes", type=int, default=128)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--hold-steps", type=int, default=0, metavar="STEPS")
    parser.add_argument("--hold-dims", type=int, nargs="+", default=[], metavar="D")
    parser.add_argument("--hold-until-overhang", type=float, default=np.inf, metavar="M")
    parser.add_argument("--hold-values", type=float, nargs="+", default=None, metavar="V")
    args = parser.parse_args()
    result = trace(
        args.checkpoint,
        args.demo_steps and tuple(args.demo_steps),
        args.episodes,
        args.seed,
        args.own_stage,
        args.hold_steps,
        tuple(args.hold_dims),
        args.hold_until_overhang,
        args.hold_values and tuple(args.hold_values),
    )
    print(json.dumps(result))


if __name__ == "__main__":
    main()
