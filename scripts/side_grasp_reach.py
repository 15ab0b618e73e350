"""Where can the arm hold the side grasp? IK over a grid of TCP positions beyond a table edge.

    python scripts/side_grasp_reach.py [--y 0.22 0.27] [--z 0.03] [--restarts 20]

For each TCP position (x, y, z) in the grid, with the side grasp's orientation
(`SIDE_GRASP_ROT`: fingers closing vertically, approaching along -y), damped least squares on
the env's MuJoCo model from the side-grasp home pose and from `--restarts` - 1 random
perturbations of it (U(-0.6, 0.6) rad per joint), joints clipped to their limits. Of the
solutions within 2 mm and 0.01 rad, it keeps the best conditioned and prints its smallest
singular value of the 6x7 TCP Jacobian (m or rad per rad: near 0, near a singularity) and its
smallest distance to a joint limit (rad); "none" where no start converged. The TCP at y
= edge + 0.015-0.02 and z = the box's mid-height (3 cm) is where the scripted solution grasps.
Prints one JSON object.
"""

import argparse
import json

import mujoco
import numpy as np

from privreal.tasks.config import SIDE_GRASP_HOME_Q, task_config
from privreal.tasks.env import SIDE_GRASP_ROT, BoxEnv, rotation_error

XS = (0.35, 0.4, 0.45, 0.5, 0.55, 0.6)


def solve(env: BoxEnv, data: mujoco.MjData, target: np.ndarray, q0: np.ndarray, iters: int = 300):
    """DLS IK for the TCP at `target` (3,) m in SIDE_GRASP_ROT from arm joints `q0` (7,) rad.
    Returns the joints (7,), the position (m) and orientation (rad) errors and the
    Jacobian's singular values (6,)."""
    m, site, rng = env.model, env._tcp_site, env._arm_range
    q = np.array(q0, dtype=float)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for _ in range(iters):
        data.qpos[env._arm_qadr] = q
        mujoco.mj_kinematics(m, data)
        mujoco.mj_comPos(m, data)
        rot = data.site_xmat[site].reshape(1, 3, 3)
        err = np.r_[target - data.site_xpos[site], rotation_error(rot, SIDE_GRASP_ROT)[0]]
        mujoco.mj_jacSite(m, data, jp, jr, site)
        jac = np.r_[jp, jr][:, env._arm_dadr]
        dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
        q = np.clip(q + 0.5 * dq, rng[:, 0], rng[:, 1])
    sigma = np.linalg.svd(jac, compute_uv=False)
    return q, float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:])), sigma


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--y", type=float, nargs="+", default=[0.215, 0.235, 0.27])
    parser.add_argument("--z", type=float, default=0.03)
    parser.add_argument("--restarts", type=int, default=20)
    args = parser.parse_args()
    env = BoxEnv(task_config("push-grasp", randomization="none"), 1, seed=0, nthread=1)
    data = mujoco.MjData(env.model)
    rng = np.random.default_rng(0)
    home = np.array(SIDE_GRASP_HOME_Q)
    grid = {}
    for y in args.y:
        row = {}
        for x in XS:
            best = None
            for k in range(args.restarts):
                q0 = home if k == 0 else home + rng.uniform(-0.6, 0.6, 7)
                q, pos_err, rot_err, sigma = solve(env, data, np.array([x, y, args.z]), q0)
                if pos_err < 0.002 and rot_err < 0.01:
                    margin = np.minimum(q - env._arm_range[:, 0], env._arm_range[:, 1] - q)
                    found = {
                        "sigma_min": round(float(sigma.min()), 3),
                        "joint_margin_rad": round(float(margin.min()), 2),
                    }
                    if best is None or found["sigma_min"] > best["sigma_min"]:
                        best = found
            row[str(x)] = best or "none"
        grid[str(y)] = row
    print(json.dumps({"z_m": args.z, "restarts": args.restarts, "by_y_then_x": grid}))


if __name__ == "__main__":
    main()
