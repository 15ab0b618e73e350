"""Six frames of one deterministic episode of a checkpoint's policy, in one stage.

    MUJOCO_GL=egl python scripts/filmstrip.py CHECKPOINT OUT.png [--stage 1 --delta-r 0.2]
        [--alpha A] [--demo-steps LO HI]

Runs 8 episodes (seed 21) and draws six frames, evenly spaced, brightened. From ordinary
starts: the first success's, from its start to 0.4 s after its first success. With
`--demo-steps LO HI` every start is a state of the task's scripted rollouts from control steps
[LO, HI) (the checkpoint's demo bank) and the strip is the first failure's, from its start to
its end; beside it, OUT's name with `_script`, the scripted rollout's own frames from the same
state over as many steps, to see where the policy leaves the script. Prints the successes and,
per frame, the TCP's and the box centre's position (x, y, z; cm, world) and the box's tilt
from upright (deg).
"""

import argparse
from pathlib import Path

import mujoco
import numpy as np
from demo_start_trace import demo_start_config  # scripts/ is on a script's path

from privreal.sim.render import write_filmstrip
from privreal.tasks.env import BoxEnv
from privreal.train import checkpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("out", type=Path)
    parser.add_argument("--stage", type=int, default=1)
    parser.add_argument("--delta-r", type=float, default=0.2)
    parser.add_argument("--alpha", type=float, default=None, help="stage 2's (default: floor)")
    parser.add_argument("--demo-steps", type=int, nargs=2, default=None, metavar=("LO", "HI"))
    args = parser.parse_args()
    ckpt = checkpoint.load(args.checkpoint)
    cfg, policy = checkpoint.task_config_of(ckpt), checkpoint.policy_from_checkpoint(ckpt)
    demo = args.demo_steps is not None
    n = 8
    starts = demo_start_config(cfg, tuple(args.demo_steps) if demo else None)
    env = BoxEnv(starts, n, seed=21, help_starts=demo)
    env.set_privileges(args.stage, args.delta_r, args.alpha or cfg.privileges.alpha_min, 0)
    env.reset(np.arange(n))
    start_qpos = env._qpos.copy()
    obs, _ = env.observe()
    states, first, ended = [], np.full(n, -1), np.full(n, env.max_steps - 1)
    live = np.ones(n, dtype=bool)  # the first episode still running (env.step resets an ended one)
    for t in range(env.max_steps):
        states.append((env._qpos.copy(), env._mocap.copy()))
        result = env.step(policy(obs))
        obs = result.obs
        first[(first < 0) & result.success & live] = t
        done = live & (result.terminated | result.truncated)
        ended[done] = t
        live &= ~done
    print("successes:", int((first >= 0).sum()), "of", n, "first success steps:", first.tolist())
    pick = np.flatnonzero(first < 0) if demo else np.flatnonzero(first >= 0)
    if not len(pick):
        return
    i = int(pick[0])
    last = int(ended[i]) if demo else min(first[i] + 10, env.max_steps - 1)
    times = np.linspace(0, last, 6).astype(int)
    frames = [(states[t][0][i], states[t][1][i]) for t in times]
    write_filmstrip(env.model, frames, args.out)
    print(f"policy: env {i}, steps {times.tolist()} (0.04 s each) -> {args.out}")
    _print_frames(env, [q for q, _ in frames])
    if demo:
        bank = env._demos
        row = int(np.argmin(np.abs(bank.qpos - start_qpos[i]).sum(axis=1)))
        breaks = np.flatnonzero(np.diff(bank.step[row:]) != 1)  # where the next rollout begins
        rollout_last = row + (int(breaks[0]) if len(breaks) else len(bank.step) - 1 - row)
        rows = np.minimum(row + times, rollout_last)
        script = [(bank.qpos[r], states[0][1][i]) for r in rows]
        out = args.out.with_name(f"{args.out.stem}_script{args.out.suffix}")
        write_filmstrip(env.model, script, out)
        print(f"script from its step {int(bank.step[row])}: rows {rows.tolist()} -> {out}")
        _print_frames(env, [q for q, _ in script])


def _print_frames(env: BoxEnv, qpos: list[np.ndarray]) -> None:
    """Per state (qpos (nq,)): the TCP's and the box's position (cm) and the box's tilt from
    upright (deg), from the model's kinematics at that state."""
    data = mujoco.MjData(env.model)
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(env.model, data)
        tcp = data.site_xpos[env._tcp_site] * 100
        box = data.site_xpos[env._obj_site] * 100
        tilt = np.degrees(np.arccos(np.clip(data.site_xmat[env._obj_site][8], -1.0, 1.0)))
        print(
            f"  tcp {np.round(tcp, 1).tolist()}  box {np.round(box, 1).tolist()}  tilt {tilt:.0f}"
        )


if __name__ == "__main__":
    main()
