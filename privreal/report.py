"""Validation of a trajectory library from the file alone: the report, its table, its plot.

A report is the JSON of `privreal validate --json`: {"ok", "robot", "trajectories": [{"id",
"ok", "checks": name -> {"ok", "worst", "limit", "necessary", ...}, "replay_success_rate"?}]},
where "worst" is the fraction of the limit used (0.93 = 93 %; ok iff <= 1). A trajectory is ok
iff every hard ("necessary": violating it stops the robot or hits something) check is ok;
recommended checks (necessary False: torque, Cartesian speeds) over their limit are reported,
not judged. A check result without "necessary" counts as hard.
"""

from collections.abc import Callable
from pathlib import Path

import numpy as np

from privreal import check
from privreal.check import Table
from privreal.check.kinematic import differences
from privreal.errors import BadInput
from privreal.io.atomic import atomic_path
from privreal.robot.limits import RobotLimits
from privreal.trajectory import CONTROL_DT, Library, Trajectory

FAIL_MARK = "*"  # over a hard limit: the trajectory fails
WARN_MARK = "!"  # over a recommended limit: reported only


def run_checks(traj: Trajectory, limits: RobotLimits, provenance: dict) -> dict[str, dict]:
    """Every check of privreal.check on `traj`, against the provenance's table (table_of)."""
    return check.check_trajectory(traj, limits, table_of(provenance))


def table_of(provenance: dict) -> Table | None:
    """The table of a library's provenance, robot base frame, m, as distill writes it:
    "table_z_m" (top height) and "table_xy_bounds_m" ([xmin, xmax, ymin, ymax]) -> that
    footprint, with "table_walls_m" ([[x, y, z, half_x, half_y, half_z], ...]; absent in
    libraries written before the walls: none); "table_z_m" alone (libraries written before
    the footprint) -> an infinite plane; neither -> None (no table check). Raises BadInput
    on malformed values."""
    z, bounds = provenance.get("table_z_m"), provenance.get("table_xy_bounds_m")
    if z is None and bounds is None:
        return None
    try:
        if z is None:
            raise ValueError("table_xy_bounds_m without table_z_m")
        walls = tuple(tuple(w) for w in provenance.get("table_walls_m", ()))
        return Table(z, None if bounds is None else tuple(bounds), walls)
    except (TypeError, ValueError) as exc:
        raise BadInput(
            f"the library's provenance has a malformed table ({exc}); regenerate it with "
            "`privreal distill`"
        ) from None


def is_hard(result: dict) -> bool:
    return result.get("necessary", True)


def failing_summary(checks: dict[str, dict], hard: bool = True) -> str:
    """'velocity 1.07 of limit, jerk 1.20 of limit' for the hard (or, with hard=False, the
    recommended) checks over their limit; '' if none."""
    return ", ".join(
        f"{name} {_fraction(result['worst'])} of limit"
        for name, result in checks.items()
        if not result["ok"] and is_hard(result) == hard
    )


def validate_library(
    library: Library,
    limits: RobotLimits,
    replay: Callable[[Trajectory], float] | None = None,
) -> dict:
    """Re-run every check on every trajectory; `replay`, if given, measures each one's
    open-loop replay success rate (reported, not judged)."""
    rows = []
    for traj in library.trajectories:
        checks = run_checks(traj, limits, library.provenance)
        # A trajectory without an arm segment gives the robot nothing to execute: not ok.
        ok = bool(traj.arm_segments) and all(c["ok"] for c in checks.values() if is_hard(c))
        row = {"id": traj.id, "ok": ok, "checks": checks}
        if replay is not None:
            row["replay_success_rate"] = replay(traj)
        rows.append(row)
    # An empty library holds nothing a robot could run: it does not pass.
    return {
        "ok": bool(rows) and all(r["ok"] for r in rows),
        "robot": limits.name,
        "trajectories": rows,
    }


def format_table(report: dict) -> str:
    """One row per trajectory, one column per check (names wrapped at '_' onto two header
    lines), cells the worst fraction of the limit; over a hard limit marked '*', over a
    recommended one '!'."""
    names = list(dict.fromkeys(n for r in report["trajectories"] for n in r["checks"]))
    replay = any("replay_success_rate" in r for r in report["trajectories"])
    titles = ["trajectory", "ok", *names] + (["replay"] if replay else [])
    top, bottom = zip(*(t.split("_", 1) if "_" in t else ("", t) for t in titles), strict=True)
    rows = [list(top), list(bottom)]
    for r in report["trajectories"]:
        cells = [r["id"], "yes" if r["ok"] else "FAIL"]
        for name in names:
            c = r["checks"].get(name)
            mark = "" if c is None or c["ok"] else FAIL_MARK if is_hard(c) else WARN_MARK
            cells.append("-" if c is None else _fraction(c["worst"]) + mark)
        if replay:
            rate = r.get("replay_success_rate")
            cells.append("-" if rate is None else f"{rate:.2f}")
        rows.append(cells)
    widths = [max(len(row[i]) for row in rows) for i in range(len(titles))]
    lines = [
        "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
        for row in rows
    ]
    verdict = "all trajectories pass" if report["ok"] else "FAIL: over a hard limit"
    lines.append(
        f"({report['robot']} limits; cells: worst fraction of the limit; "
        f"{FAIL_MARK} hard limit, {WARN_MARK} recommended limit; {verdict})"
    )
    return "\n".join(line for line in lines if line)


def _fraction(worst) -> str:
    return "-" if worst is None else f"{worst:.2f}"


def plot_trajectory(traj: Trajectory, limits: RobotLimits, png: Path | str) -> None:
    """Save a PNG: a row per quantity (position, velocity, acceleration, jerk, torque), a
    column per joint, dashed lines at the limits.
    Arm segments are drawn back to back; dotted lines mark their boundaries, green dash-dotted
    ones the gripper actions timed within them."""
    from matplotlib.figure import Figure

    rows = _plot_rows(traj, limits)
    fig = Figure(figsize=(3.0 * len(limits.joint_names), 2.2 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), len(limits.joint_names), sharex=True, squeeze=False)
    t = np.arange(len(rows[0][1])) * CONTROL_DT
    starts = np.r_[0, np.cumsum([len(s.q) for s in traj.arm_segments])] * CONTROL_DT
    bounds = starts[1:-1]
    timed = [
        t0 + a.at_s
        for t0, seg in zip(starts[:-1], traj.arm_segments, strict=True)
        for a in seg.gripper_actions
    ]
    for r, (label, value, lower, upper) in enumerate(rows):
        for j, ax in enumerate(axes[r]):
            ax.plot(t, value[:, j], lw=0.8)
            ax.plot(t, np.broadcast_to(lower, value.shape)[:, j], "r--", lw=0.6)
            ax.plot(t, np.broadcast_to(upper, value.shape)[:, j], "r--", lw=0.6)
            for b in bounds:
                ax.axvline(b, color="0.6", ls=":", lw=0.6)
            for g in timed:
                ax.axvline(g, color="tab:green", ls="-.", lw=0.6)
            if r == 0:
                ax.set_title(limits.joint_names[j], fontsize=9)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if r == len(rows) - 1:
                ax.set_xlabel("t [s]", fontsize=8)
            ax.tick_params(labelsize=7)
    fig.suptitle(f"{traj.id} against the {limits.name} limits (as the controller sees it)")
    with atomic_path(Path(png)) as tmp:
        fig.savefig(tmp, format="png", dpi=80)


def _plot_rows(traj: Trajectory, limits: RobotLimits) -> list:
    """(label, value (T, 7), lower, upper) per quantity, segments concatenated."""
    segs = traj.arm_segments
    q = np.vstack([s.q for s in segs])
    v, a, j = (np.vstack(x) for x in zip(*(differences(s.q) for s in segs), strict=True))
    v_lo, v_hi = limits.velocity_bounds(q)
    rows = [
        ("position [rad]", q, limits.q_min, limits.q_max),
        ("velocity [rad/s]", v, v_lo, v_hi),
        ("acceleration [rad/s²]", a, -limits.ddq_max_effective, limits.ddq_max_effective),
        ("jerk [rad/s³]", j, -limits.dddq_max_effective, limits.dddq_max_effective),
    ]
    tau = np.vstack([check.joint_torques(s) for s in segs])
    rows.append(("torque [Nm]", tau, -limits.tau_max, limits.tau_max))
    return rows
