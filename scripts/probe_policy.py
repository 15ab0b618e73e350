"""Probe a checkpoint's deterministic policy by start kind, in the physics of a chosen stage.

    python scripts/probe_policy.py CHECKPOINT [--stage 1 --delta-r 0.3 --alpha A] [--episodes 96]
        [--demo-only] [--demo-steps LO HI] [--demo-bin STEPS] [--force-only-on-resting-box]
        [--delta-v MPS]

Start kinds: ordinary (what `play` and the curriculum count), and the training-only
pre-grasp starts: closed on the box, open around it (TCP within 3 cm of the grasp point),
open further off, in stage 2 "setback" (the hand at the edge, the box set back), and in
stages 2 and 3 "push" (the hand pointing down behind the box's -y face; "short" where the
box's +y face starts within 10 cm of the table edge, else "long") and "demo" (a state along
a scripted push-turn-grasp, by its control step in that rollout in bins of `--demo-bin`
steps, from the window the checkpoint trained at last or `--demo-steps`, none from the keep
share's steps past it: in the 17 rollouts the box starts moving at steps 68-72 and is
0.62-1.00 of its way pushed by step 100, 0.98-1.00 by 125; the hand then backs off, rises,
turns back beyond the edge, goes down, in, closes and lifts, succeeding at steps 282-323).
Per kind: success, box lifted (lowest corner 4 cm up), fingers closed at some point, the
median closest TCP-to-box distance, the hand low behind the box at some point (the TCP
behind the -y face, within the box's x extent, at most 2 cm above its top, the box level on
the table: where a hand push starts), the box moved more than 10 cm in x-y, the box fell off
the table (the episode ended early), the reflex ended the episode, the fraction of steps
with the gate open and the share of those with the TCP over the box's highest corner, and
the steps with the box held (both pads within 3 mm) with the gate's share of them and the
virtual force's mean component toward the TCP then (N), and the hand
riding on the box (a pad within 1 mm of it, the TCP 4 cm or more above its centre, the box
resting on the table) for 1 s or more, and the share of steps riding; the share of steps with
the TCP over the level resting box's top face (within its x-y extent, above its top: hovering
or standing on it, the reach term's optimum) and the share of episodes spending more than
half their steps there; the resting box's mean
x-y travel (m) and its shares by who moved it (`MOVERS`), and the hand's mean downward force
on the resting box while touching it (N). `--force-only-on-resting-box` probes an older
checkpoint under that rule, `--delta-v` under another velocity gate. One JSON object on
stdout.
"""

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from privreal.sim.scene import TABLE_TOP_Z
from privreal.tasks.config import PrivilegeConfig
from privreal.tasks.env import START_PLACES, BoxEnv
from privreal.train import checkpoint

# Who moves a box resting on the table, per control step: the virtual force alone, the force
# with the hand touching the box, the hand alone (any of its geoms), neither (sliding on).
MOVERS = ("force", "force_and_hand", "hand", "neither")


def probe(
    path: Path,
    stage: int,
    delta_r: float,
    alpha: float | None,
    episodes: int,
    seed: int,
    demo_only: bool = False,
    force_only_on_resting_box: bool = False,
    delta_v_mps: float | None = None,
    demo_steps: list[int] | None = None,
    demo_bin: int = 50,
) -> dict:
    """alpha: the virtual force's scale in stage 2 (None: its floor). demo_only: every
    pre-grasp start a demo start (from 64 scripted episodes if the checkpoint has none).
    force_only_on_resting_box: turn that rule on whatever the checkpoint trained with.
    delta_v_mps: the velocity gate's scale (m/s), None: the checkpoint's. demo_steps: the
    demo starts' control-step window [lo, hi), None: the checkpoint's curriculum state's;
    demo_bin: steps per demo bin."""
    ckpt = checkpoint.load(path)
    cfg = checkpoint.task_config_of(ckpt)
    if delta_v_mps is not None:
        cfg = cfg.replace(privileges=dataclasses.replace(cfg.privileges, delta_v_mps=delta_v_mps))
    if force_only_on_resting_box:
        pc = dataclasses.replace(cfg.privileges, force_only_on_resting_box=True)
        cfg = cfg.replace(privileges=pc)
    if demo_only:
        demos = cfg.privileges.pregrasp_demo_episodes or PrivilegeConfig().pregrasp_demo_episodes
        pc = dataclasses.replace(
            cfg.privileges, pregrasp_demo_episodes=demos, pregrasp_demo_share=1.0
        )
        cfg = cfg.replace(privileges=pc)
    steps = demo_steps or ckpt["infos"]["curriculum"]["state"]["demo_steps"]
    pc = dataclasses.replace(
        cfg.privileges, pregrasp_demo_steps=steps and tuple(steps), pregrasp_demo_keep_share=0.0
    )
    cfg = cfg.replace(privileges=pc)
    policy = checkpoint.policy_from_checkpoint(ckpt)
    out = {}
    for helped in (False, True):
        pc = dataclasses.replace(cfg.privileges, pregrasp_start_fraction=float(helped))
        env = BoxEnv(cfg.replace(privileges=pc), episodes, seed=seed, help_starts=helped)
        env.set_privileges(stage, delta_r, alpha or cfg.privileges.alpha_min, 0)
        env.reset(np.arange(episodes))
        box_y_axis = env._site_xmat[:, env._obj_site].reshape(-1, 3, 3)[:, :, 1]
        grasp = env.object_pos() + (env.half_size[:, 1:2] - 0.025) * box_y_axis
        grasp_offset = np.linalg.norm(env.tcp_pos() - grasp, axis=1)
        if helped:
            place = {p: env.start_place == START_PLACES.index(p) for p in START_PLACES}
            push, setback, demo = place["push"], place["setback"], place["demo"]
            closed = (env.finger_target == 0.0) & ~demo
            edge = cfg.scene.table_center_xy[1] + cfg.scene.table_half_xy[1]
            near = ~closed & ~setback & ~push & ~demo & (grasp_offset < 0.03)
            face_y = env.object_pos()[:, 1] + env.half_size[:, 1] * box_y_axis[:, 1]
            short = edge - face_y < 0.1  # a push start's box within 10 cm of the edge
            demo_step = env.demo_step
            kinds = {
                "closed": closed,
                "open_near": near,
                "open_far": ~closed & ~near & ~setback & ~push & ~demo,
                "setback": setback,
                "push_short": push & short,
                "push_long": push & ~short,
                **{
                    f"demo_steps_{lo}-{lo + demo_bin - 1}": demo
                    & (demo_step >= lo)
                    & (demo_step < lo + demo_bin)
                    for lo in range(0, 350, demo_bin)
                },
            }
        else:
            kinds = {"ordinary": np.ones(episodes, dtype=bool)}
        obs, _ = env.observe()
        active = np.ones(episodes, dtype=bool)
        success, lifted, closing, behind_low, moved, fell, reflex = (
            np.zeros(episodes, dtype=bool) for _ in range(7)
        )
        closest = np.full(episodes, np.inf)
        gate_steps, gate_over_top, steps = (np.zeros(episodes) for _ in range(3))
        held_steps, held_gate, held_pull, riding = (np.zeros(episodes) for _ in range(4))
        travel = {mover: np.zeros(episodes) for mover in MOVERS}  # resting box's x-y path, m
        press, touch_steps, over_top = np.zeros(episodes), np.zeros(episodes), np.zeros(episodes)
        box0 = env.object_pos().copy()
        for _ in range(env.max_steps):
            held = active & env.pads_hold()
            to_tcp = env.tcp_pos()[:, :2] - env.object_pos()[:, :2]
            to_tcp /= np.linalg.norm(to_tcp, axis=1, keepdims=True) + 1e-9
            box_xy, resting = env.object_pos()[:, :2].copy(), env.box_resting()
            result = env.step(policy(obs))
            on_table = active & resting & ~(result.terminated | result.truncated)
            step_travel = np.where(
                on_table, np.linalg.norm(env.object_pos()[:, :2] - box_xy, axis=1), 0
            )
            touching, hand_force = env.hand_object_contact()
            touching = touching > 0
            movers = (
                env.gate & ~touching,
                env.gate & touching,
                ~env.gate & touching,
                ~env.gate & ~touching,
            )
            for mover, moving in zip(MOVERS, movers, strict=True):
                travel[mover] += np.where(moving, step_travel, 0.0)
            touch_steps += on_table & touching
            press -= np.where(on_table & touching, hand_force[:, 2], 0.0)
            held_steps += held
            held_gate += held & env.gate
            force = env._xfrc[:, env._obj_body, :2]
            held_pull += held * np.sum(force * to_tcp, axis=1)
            obs = result.obs
            # A finished episode's state is already its successor's (env.step resets it).
            live = active & ~(result.terminated | result.truncated)
            success |= result.success & active
            lifted |= (env.lowest_corner_z() > TABLE_TOP_Z + cfg.reward.lift_height_m) & live
            closing |= (env.finger_target < 0.02) & live
            gap = np.linalg.norm(env.object_pos() - env.tcp_pos(), axis=1)
            closest = np.where(live, np.minimum(closest, gap), closest)
            rot = env._site_xmat[:, env._obj_site].reshape(-1, 3, 3)
            local = np.einsum("nji,nj->ni", rot, env.tcp_pos() - env.object_pos())
            half = env.half_size
            level_resting = live & env.box_resting() & (rot[:, 2, 2] > 0.9)
            behind_low |= level_resting & (
                (local[:, 1] < -half[:, 1])
                & (np.abs(local[:, 0]) < half[:, 0])
                & (local[:, 2] < half[:, 2] + 0.02)
            )
            over_top += level_resting & (
                np.all(np.abs(local[:, :2]) < half[:, :2], axis=1) & (local[:, 2] > half[:, 2])
            )
            moved |= live & (np.linalg.norm((env.object_pos() - box0)[:, :2], axis=1) > 0.1)
            riding += live & (
                np.any(env.pad_object_distance() <= 0.001, axis=1)
                & (env.tcp_pos()[:, 2] - env.object_pos()[:, 2] >= 0.04)
                & env.box_resting()
            )
            gate_steps += active & env.gate
            top_z = 2 * env.object_pos()[:, 2] - env.lowest_corner_z()  # the highest corner
            gate_over_top += live & env.gate & (env.tcp_pos()[:, 2] > top_z)
            steps += active
            fell |= active & result.terminated & ~result.reflex
            reflex |= active & result.reflex
            active &= ~(result.terminated | result.truncated)
        for name, sel in kinds.items():
            out[name] = {
                "episodes": int(sel.sum()),
                "success": float(success[sel].mean()) if sel.any() else None,
                "lifted": float(lifted[sel].mean()) if sel.any() else None,
                "closed_fingers": float(closing[sel].mean()) if sel.any() else None,
                "median_closest_tcp_box_m": float(np.median(closest[sel])) if sel.any() else None,
                "hand_behind_low": float(behind_low[sel].mean()) if sel.any() else None,
                "box_moved_10cm": float(moved[sel].mean()) if sel.any() else None,
                "box_fell": float(fell[sel].mean()) if sel.any() else None,
                "reflex": float(reflex[sel].mean()) if sel.any() else None,
                "gate_open": float(gate_steps[sel].sum() / steps[sel].sum()) if sel.any() else None,
                "gate_open_over_top": (
                    float(gate_over_top[sel].sum() / gate_steps[sel].sum())
                    if gate_steps[sel].sum()
                    else None
                ),
                "riding_1s": float(np.mean(riding[sel] >= 1.0 / env.dt)) if sel.any() else None,
                "riding_steps": float(riding[sel].sum() / steps[sel].sum()) if sel.any() else None,
                "over_top_steps": float(over_top[sel].sum() / steps[sel].sum())
                if sel.any()
                else None,
                "over_top_half": float(np.mean(over_top[sel] > steps[sel] / 2))
                if sel.any()
                else None,
                "held_steps": int(held_steps[sel].sum()),
                "gate_open_while_held": (
                    float(held_gate[sel].sum() / held_steps[sel].sum())
                    if held_steps[sel].sum()
                    else None
                ),
                "force_toward_tcp_while_held_n": (
                    float(held_pull[sel].sum() / held_steps[sel].sum())
                    if held_steps[sel].sum()
                    else None
                ),
                "box_push_m": float(sum(t[sel].sum() for t in travel.values()) / sel.sum())
                if sel.any()
                else None,
                **{
                    f"push_share_{mover}": (
                        float(t[sel].sum() / total)
                        if (total := sum(t[sel].sum() for t in travel.values()))
                        else None
                    )
                    for mover, t in travel.items()
                },
                "hand_press_down_n": (
                    float(press[sel].sum() / touch_steps[sel].sum())
                    if touch_steps[sel].sum()
                    else None
                ),
            }
    return {
        "checkpoint": str(path),
        "stage": stage,
        "delta_r_m": delta_r,
        "alpha": alpha,
        "kinds": out,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--stage", type=int, default=1)
    parser.add_argument("--delta-r", type=float, default=0.3)
    parser.add_argument("--alpha", type=float, default=None)
    parser.add_argument("--episodes", type=int, default=96)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--demo-only", action="store_true", help="pre-grasp starts: demo only")
    parser.add_argument("--demo-steps", type=int, nargs=2, default=None, metavar=("LO", "HI"))
    parser.add_argument("--demo-bin", type=int, default=50, help="control steps per demo bin")
    parser.add_argument(
        "--force-only-on-resting-box", action="store_true", help="that rule on, whatever trained"
    )
    parser.add_argument(
        "--delta-v", type=float, default=None, help="velocity gate scale, m/s (the checkpoint's)"
    )
    args = parser.parse_args()
    print(
        json.dumps(
            probe(
                args.checkpoint,
                args.stage,
                args.delta_r,
                args.alpha,
                args.episodes,
                args.seed,
                args.demo_only,
                args.force_only_on_resting_box,
                args.delta_v,
                args.demo_steps,
                args.demo_bin,
            )
        )
    )


if __name__ == "__main__":
    main()
