"""Commands of the distillation pipeline: distill, validate, export.

Each command parses its options and calls privreal; heavy imports happen inside the command
so that `privreal --help` stays fast. Option values are checked here to give one-line errors.
"""

import json
from pathlib import Path
from typing import Annotated

import typer

from privreal.errors import BadInput
from privreal_cli.common import command, emit_json, log, parse_floats

EXPORT_FORMATS = ("franka-csv",)

FileArg = Annotated[Path, typer.Argument(help="Trajectory library (.mcap) made by distill.")]
CheckedArg = Annotated[
    Path,
    typer.Argument(help="Trajectory library (.mcap) made by distill, or a folder made by export."),
]
RobotOpt = Annotated[
    str | None,
    typer.Option("--robot", help="Target robot, panda or fr3 (default: the library's robot)."),
]


def register(app: typer.Typer) -> None:
    """Add this area's commands to the app."""
    app.command("distill")(distill)
    app.command("validate")(validate)
    app.command("export")(export)


# --- distill ----------------------------------------------------------------------------


@command
def distill(
    checkpoint: Annotated[Path, typer.Argument(help="checkpoint.pt made by privreal train.")],
    episodes: Annotated[int, typer.Option(help="Rollouts to run.")] = 256,
    seed: Annotated[int, typer.Option(help="Seeds the rollouts' randomization.")] = 0,
    out: Annotated[Path, typer.Option(help="Trajectory library to write.")] = Path("traj.mcap"),
    object_pose: Annotated[
        str | None,
        typer.Option(
            help="x,y,yaw (m, m, rad): centre the object-pose randomization here (the yaw "
            "folded into [-pi/2, pi/2): the box is the same after a half turn)."
        ),
    ] = None,
    pose_spread: Annotated[
        str | None,
        typer.Option(
            help="xy,yaw (m, rad): half-widths of the object-pose randomization around its "
            "centre (default: the checkpoint's, 0.08,0.5236 for the shipped policies; strong "
            "doubles them, none turns them off)."
        ),
    ] = None,
    robot: Annotated[str, typer.Option(help="Target robot: panda or fr3.")] = "panda",
    randomize: Annotated[str, typer.Option(help="Randomization: none, default, strong.")] = (
        "default"
    ),
    start_q: Annotated[
        str | None, typer.Option(help="q1,...,q7 (rad) the first segment starts from.")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Roll out a policy without privileges and write the successes as a trajectory library.

    Each kept segment is retimed and checked against the robot's limits.
    Exit 1 when nothing succeeds."""
    import dataclasses

    from privreal.distill.pipeline import DistillConfig
    from privreal.distill.pipeline import distill as run_distill
    from privreal.robot.limits import load_limits
    from privreal.tasks.config import RANDOMIZATION_LEVELS
    from privreal.train import checkpoint as ckpt_io
    from privreal.trajectory import fold_box_yaw

    if episodes <= 0:
        raise BadInput(f"--episodes must be positive, got {episodes}")
    if randomize not in RANDOMIZATION_LEVELS:
        raise BadInput(f"--randomize must be one of {', '.join(RANDOMIZATION_LEVELS)}")
    load_limits(robot)
    q0 = None if start_q is None else parse_floats(start_q, 7, "--start-q")
    ckpt = ckpt_io.load(checkpoint)
    cfg = ckpt_io.task_config_of(ckpt)
    rnd = dataclasses.replace(cfg.randomization, level=randomize)
    if object_pose is not None:
        x, y, yaw = parse_floats(object_pose, 3, "--object-pose")
        rnd = dataclasses.replace(rnd, object_pose_center=(x, y, fold_box_yaw(yaw)))
    if pose_spread is not None:
        xy_m, yaw_rad = parse_floats(pose_spread, 2, "--pose-spread")
        if xy_m < 0 or yaw_rad < 0:
            raise BadInput(f"--pose-spread must be non-negative half-widths, got {pose_spread}")
        rnd = dataclasses.replace(rnd, object_xy_m=xy_m, object_yaw_rad=yaw_rad)
    cfg = cfg.replace(randomization=rnd)
    summary = run_distill(
        ckpt_io.policy_from_checkpoint(ckpt),
        cfg,
        DistillConfig(episodes=episodes, seed=seed, robot=robot),
        out,
        start_q=q0,
        provenance=ckpt_io.provenance(checkpoint, ckpt),
    )
    if json_out:
        emit_json(summary)
    else:
        log(
            f"{summary['successes']} of {summary['rollouts']} rollouts succeeded; "
            f"{_dropped_text(summary)}wrote {summary['trajectories']} trajectories to {out}"
        )


def _dropped_text(summary: dict) -> str:
    """'dropped: 9 table_contact (robot-table peaks 30.5-91.4 N), 2 check_table; ' or ''."""
    parts = []
    for reason, count in summary["dropped"].items():
        peaks = summary["table_contact_peaks_n"] if reason == "table_contact" else []
        span = f" (robot-table peaks {peaks[0]}-{peaks[-1]} N)" if peaks else ""
        parts.append(f"{count} {reason}{span}")
    return f"dropped: {', '.join(parts)}; " if parts else ""


# --- validate ---------------------------------------------------------------------------


@command
def validate(
    file: CheckedArg,
    robot: RobotOpt = None,
    replay: Annotated[
        bool, typer.Option("--replay", help="Also measure each trajectory's replay success.")
    ] = False,
    plot: Annotated[
        Path | None,
        typer.Option("--plot", help="Save a PNG of the worst trajectory against its limits."),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Re-run every check on a trajectory library, or on an export folder (what a runner
    would stream, read back from its CSVs), from the files alone.

    Exit 0 if every trajectory passes its hard checks, 1 if one fails, 2 on bad input.
    """
    from privreal.io.franka_csv import read_franka_csv
    from privreal.io.library import read_library
    from privreal.report import format_table, plot_trajectory, validate_library

    if file.is_dir() and replay:
        raise BadInput(
            f"--replay needs the trajectory library: {file} is an export folder, which holds "
            "no simulation record; validate the .mcap it came from"
        )
    library = read_franka_csv(file) if file.is_dir() else read_library(file)
    limits = _limits(robot, library.provenance)
    replay_fn = _replay_fn(library.provenance) if replay else None
    report = validate_library(library, limits, replay_fn)
    report["file"] = str(file)
    if plot is not None and library.trajectories:
        traj = library.get(_worst_id(report))
        plot_trajectory(traj, limits, plot)
        log(f"plotted {traj.id} to {plot}")
    if json_out:
        emit_json(report)
    else:
        typer.echo(format_table(report))
    if not report["ok"]:
        raise typer.Exit(1)


def _replay_fn(provenance: dict):
    from privreal.distill import replay

    return lambda traj: replay.replay_trajectory(traj, provenance)


def _worst_id(report: dict) -> str:
    """The trajectory using the largest fraction of any limit."""

    def worst(row: dict) -> float:
        return max(
            (c["worst"] for c in row["checks"].values() if c["worst"] is not None), default=0.0
        )

    return max(report["trajectories"], key=worst)["id"]


# --- export -----------------------------------------------------------------------------


@command
def export(
    file: FileArg,
    out: Annotated[
        Path,
        typer.Option(
            "--out", help="Output folder (new, empty, or a previous export, which is replaced)."
        ),
    ],
    fmt: Annotated[str, typer.Option("--format", help="Export format: franka-csv.")],
    trajectory: Annotated[
        str | None,
        typer.Option("--trajectory", help="Trajectory id (default: the most robust one)."),
    ] = None,
    robot: RobotOpt = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Export one trajectory for a real Franka: plan.json and one CSV per arm segment.

    Refuses (exit 1, nothing written) a trajectory that fails a hard check for the robot;
    recommended limits (torque, Cartesian speeds) over their limit give a warning.
    """
    if fmt not in EXPORT_FORMATS:
        raise BadInput(f"unknown --format {fmt!r}; choose one of {', '.join(EXPORT_FORMATS)}")
    from privreal.io.franka_csv import export_franka_csv
    from privreal.io.library import read_library
    from privreal.report import failing_summary

    library = read_library(file)
    if not library.trajectories:
        raise BadInput(f"{file} holds no trajectory; distill again")
    limits = _limits(robot, library.provenance)
    traj = library.get(trajectory) if trajectory is not None else library.most_robust()
    paths = export_franka_csv(traj, limits, out, library.provenance)
    log(f"exported {traj.id} for the {limits.name} to {out} ({len(paths)} files)")
    over = failing_summary(json.loads(paths[0].read_text())["checks"], hard=False)
    if over:
        log(f"warning: over recommended limits (reported, not refused): {over}")
    if json_out:
        emit_json(
            {
                "ok": True,
                "trajectory": traj.id,
                "robot": limits.name,
                "out": str(out),
                "files": [str(p) for p in paths],
            }
        )


def _limits(robot: str | None, provenance: dict):
    """Limits of --robot, else of the robot the library was made for, else the Panda."""
    from privreal.robot.limits import load_limits

    return load_limits(robot or provenance.get("robot", "panda"))
