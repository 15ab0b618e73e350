"""`privreal execute`: run an export folder's plan on a real FR3 (privreal.robot.runner)."""

import sys
from pathlib import Path
from typing import Annotated

import typer

from privreal.errors import BadInput
from privreal_cli.common import command, emit_json, log


def register(app: typer.Typer) -> None:
    """Add this area's commands to the app."""
    app.command("execute")(execute)


@command
def execute(
    folder: Annotated[Path, typer.Argument(help="Folder made by `privreal export`.")],
    robot_ip: Annotated[
        str | None, typer.Option("--robot-ip", help="The FR3's FCI address.")
    ] = None,
    allow_approach: Annotated[
        bool,
        typer.Option(
            "--allow-approach",
            help="Move the arm to the plan's start first, however far it is (checked).",
        ),
    ] = False,
    yes: Annotated[bool, typer.Option("--yes", help="Run without asking.")] = False,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Check and list the steps; send nothing.")
    ] = False,
    realtime: Annotated[
        bool,
        typer.Option(
            "--realtime/--no-realtime", help="Require a real-time kernel (libfranka's default)."
        ),
    ] = True,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Check an exported plan again from its files, then run it on a real FR3 (pylibfranka).

    Exit 0: the plan ran to its end; 1: a check failed or the robot stopped it; 2: bad input.

    Keep the stop button at hand.
    """
    from privreal.io.franka_csv import read_franka_csv
    from privreal.robot import runner
    from privreal.robot.limits import load_limits

    if not folder.is_dir():
        raise BadInput(f"{folder} is not a folder; give one made by `privreal export`")
    library = read_franka_csv(folder)
    limits = load_limits(library.provenance["robot"])
    traj = runner.checked_plan(library, limits)
    steps = runner.schedule(traj)
    summary = {"trajectory": traj.id, "robot": limits.name, "steps": steps}
    if dry_run:
        for line in _describe(steps):
            log(line)
        log(f"dry run: {traj.id} passes its checks for the {limits.name}; nothing was sent")
        if json_out:
            emit_json({"ok": True, "dry_run": True, **summary})
        return
    if robot_ip is None:
        raise BadInput("give the robot's address with --robot-ip (or check with --dry-run)")
    if not yes:
        if not sys.stdin.isatty():
            raise BadInput("not asking without a terminal: pass --yes to run the plan")
        typer.confirm(f"move the FR3 at {robot_ip} through {traj.id}?", abort=True)
    robot = runner.connect_robot(robot_ip, realtime)
    with runner.GripperProcess(robot_ip) as gripper:
        report = runner.run_plan(
            traj, limits, library.provenance, robot, gripper, allow_approach, progress=log
        )
    log(f"{traj.id} ran to its end on the FR3 at {robot_ip}")
    if json_out:
        emit_json({"ok": True, "dry_run": False, **summary, **report})


def _describe(steps: list[dict]) -> list[str]:
    """One line per step of runner.schedule."""
    lines = []
    for s in steps:
        if s["type"] == "arm":
            timed = "".join(
                f"; {a['action']} to {a['width_m'] * 1000:.1f} mm at {a['at_s']:.3f} s"
                for a in s["gripper"]
            )
            lines.append(
                f"step {s['step']}: arm {s['duration_s']:.3f} s ({s['rows']} rows), "
                f"payload {s['payload_kg']:.2f} kg{timed}"
            )
        else:
            lines.append(f"step {s['step']}: gripper {s['action']} to {s['width_m'] * 1000:.1f} mm")
    return lines
