"""Commands of the distillation pipeline: distill, validate, export.

Each command parses its options and calls privreal; heavy imports happen inside the command
so that `privreal --help` stays fast. Option values are checked here to give one-line errors.
"""

import json
from pathlib import Path
from typing import Annotated

import typer

from privreal.errors import BadInput
from privreal_cli.common import command, emit_json, log

EXPORT_FORMATS = ("franka-csv",)

FileArg = Annotated[Path, typer.Argument(help="Trajectory library (.mcap) made by distill.")]
RobotOpt = Annotated[
    str | None,
    typer.Option("--robot", help="Target robot, panda or fr3 (default: the library's robot)."),
]


def register(app: typer.Typer) -> None:
    """Add this area's commands to the app."""
    # distill: added here by the distill issue.
    app.command("validate")(validate)
    app.command("export")(export)


# --- distill ----------------------------------------------------------------------------


# --- validate ---------------------------------------------------------------------------


@command
def validate(
    file: FileArg,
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
    """Re-run every check on a trajectory library from the file alone.

    Exit 0 if every trajectory passes, 1 if one fails, 2 on bad input.
    """
    from privreal.io.library import read_library
    from privreal.report import format_table, plot_trajectory, validate_library

    library = read_library(file)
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
    try:
        from privreal.distill.replay import replay_trajectory
    except ImportError as exc:
        if getattr(exc, "name", None) not in (None, "privreal.distill", "privreal.distill.replay"):
            raise  # the replayer exists but one of its own imports is broken
        raise BadInput("replay is not available in this privreal; run without --replay") from None
    return lambda traj: replay_trajectory(traj, provenance)


def _worst_id(report: dict) -> str:
    """The trajectory using the largest fraction of any limit."""
    def worst(row: dict) -> float:
        return max((c["worst"] for c in row["checks"].values() if c["worst"] is not None),
                   default=0.0)

    return max(report["trajectories"], key=worst)["id"]


# --- export -----------------------------------------------------------------------------


@command
def export(
    file: FileArg,
    out: Annotated[Path, typer.Option("--out", help="Output folder (new, empty, or a previous "
                                                    "export, which is replaced).")],
    fmt: Annotated[str, typer.Option("--format", help="Export format: franka-csv.")],
    trajectory: Annotated[
        str | None,
        typer.Option("--trajectory", help="Trajectory id (default: the most robust one)."),
    ] = None,
    robot: RobotOpt = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Export one trajectory for a real Franka: plan.json and one CSV per arm segment.

    Refuses (exit 1, nothing written) a trajectory that fails any check for the robot.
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
        emit_json({"ok": True, "trajectory": traj.id, "robot": limits.name, "out": str(out),
                   "files": [str(p) for p in paths]})


def _limits(robot: str | None, provenance: dict):
    """Limits of --robot, else of the robot the library was made for, else the Panda."""
    from privreal.robot.limits import load_limits

    return load_limits(robot or provenance.get("robot", "panda"))
