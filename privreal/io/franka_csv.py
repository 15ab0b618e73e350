"""Export one trajectory as franka-csv: plan.json plus one CSV per arm segment.

Layout of the output folder (see docs of the CLI `privreal export`):
- plan.json: format, robot, limits used (name and values), control_rate_hz, start_q,
  object_pose, provenance, the fresh check results and the ordered steps
  {"type": "arm", "csv": "segment_000.csv", "duration_s", "samples", "payload_kg", "gripper"}
  and {"type": "gripper", "action": "move"|"grasp", "width_m", "speed_mps", "force_n"}. A
  gripper step runs with the arm at rest, once the gripper is free; an arm step's "gripper"
  lists the actions to issue while it streams, the same fields plus "at_s" (the stream's
  time, on its 1 ms grid, at which the runner sends the action from a second thread or
  process; libfranka's Gripper is its own connection and its move/grasp block only that, and
  the gripper check guarantees the previous action has finished by then at its speed, from
  the hand's widest at the start). Format version 2 added "gripper" to
  the arm steps: a runner that ignores it would move the arm without its grasp.
- segment_NNN.csv: header t,q1..q7,dq1..dq7,ddq1..ddq7; t = i * 1 ms written "%.3f"; rad,
  rad/s, rad/s^2 written "%.17g" (round-trips every float64); first and last rows at rest.

read_franka_csv reads a folder back bit-exactly, for `privreal validate replay/`.

The folder appears whole or not at all: files go into a hidden temporary folder beside it,
which is then renamed. An existing --out must be empty or hold a previous privreal export
(plan.json and segment_NNN.csv only), which is replaced; anything else is refused, so an
export never deletes files it did not write. Trajectories failing a hard check are refused.
"""

import json
import os
import re
import secrets
import shutil
from pathlib import Path

import numpy as np

from privreal.errors import BadInput, CheckFailed
from privreal.io.atomic import check_writable_dir
from privreal.report import failing_summary, run_checks
from privreal.robot.limits import RobotLimits
from privreal.trajectory import (
    ARM_DOF,
    CONTROL_RATE_HZ,
    ArmSegment,
    GripperAction,
    Library,
    Step,
    Trajectory,
)

FORMAT = "privreal-franka-csv"
FORMAT_VERSION = 2
CSV_HEADER = ",".join(
    ["t"] + [f"{name}{j}" for name in ("q", "dq", "ddq") for j in range(1, ARM_DOF + 1)]
)
_SEGMENT_NAME = re.compile(r"segment_\d{3}\.csv")
_EXPORT_ENTRY = re.compile(rf"plan\.json|{_SEGMENT_NAME.pattern}")


def export_franka_csv(
    traj: Trajectory, limits: RobotLimits, out_dir: Path | str, provenance: dict
) -> list[Path]:
    """Check `traj` against `limits`, then write the export folder `out_dir` atomically.

    Every hard check of privreal.check must pass (among them: segments start at start_q,
    chain, and start and end at rest); all results, recommended ones too, go into plan.json.
    Returns the written paths (plan.json first, then the CSVs in step order). Raises
    CheckFailed (nothing written) if a hard check fails; BadInput if out_dir is unusable.
    """
    out_dir = Path(out_dir)
    if not traj.arm_segments:
        raise CheckFailed(f"trajectory {traj.id} has no arm segment; nothing exported")
    checks = run_checks(traj, limits, provenance)
    problem = failing_summary(checks)  # hard checks only: recommended ones are in plan.json
    if problem:
        raise CheckFailed(
            f"trajectory {traj.id} fails its checks for the {limits.name} ({problem}); "
            "nothing exported: pick another with --trajectory or distill again"
        )
    replace = _check_out_dir(out_dir)
    files = _render(traj, limits, provenance, checks)
    tmp = out_dir.parent / f".{out_dir.name}.{secrets.token_hex(4)}.tmp"
    try:
        os.mkdir(tmp)
        for name, text in files.items():
            (tmp / name).write_text(text)
        if replace:
            old = tmp.with_suffix(".old")
            os.rename(out_dir, old)
            try:
                os.rename(tmp, out_dir)
            except OSError:
                os.rename(old, out_dir)
                raise
            shutil.rmtree(old)
        else:
            os.replace(tmp, out_dir)
    except OSError as exc:
        raise BadInput(f"cannot write {out_dir}: {exc.strerror}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [out_dir / name for name in files]


def _check_out_dir(out_dir: Path) -> bool:
    """Raise BadInput unless out_dir can take the export; True if it holds one to replace."""
    if out_dir.exists() and not out_dir.is_dir():
        raise BadInput(f"--out {out_dir} is a file; give a folder")
    check_writable_dir(out_dir.parent)
    if not out_dir.exists():
        return False
    entries = [p.name for p in out_dir.iterdir()]
    if not entries:
        return False  # an empty folder is replaced by a plain rename
    if all(_EXPORT_ENTRY.fullmatch(name) for name in entries) and _is_plan(out_dir / "plan.json"):
        return True
    raise BadInput(
        f"--out {out_dir} is not empty and holds no previous privreal export; "
        "choose a new or empty folder"
    )


def _is_plan(path: Path) -> bool:
    try:
        return json.loads(path.read_text()).get("format") == FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def _render(traj: Trajectory, limits: RobotLimits, provenance: dict, checks: dict) -> dict:
    """File name -> text: plan.json then segment_NNN.csv in step order."""
    csvs, steps = {}, []
    for step in traj.steps:
        if isinstance(step, ArmSegment):
            name = f"segment_{len(csvs):03d}.csv"
            csvs[name] = segment_csv(step)
            steps.append(
                {
                    "type": "arm",
                    "csv": name,
                    "duration_s": step.duration_s,
                    "samples": len(step.q),
                    "payload_kg": step.payload_kg,
                    "gripper": [a.to_dict() for a in step.gripper_actions],
                }
            )
        else:
            steps.append(step.to_dict())
    plan = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "trajectory_id": traj.id,
        "robot": limits.name,
        "limits": limits.to_dict(),
        "control_rate_hz": limits.control_rate_hz,
        "start_q": np.asarray(traj.start_q, dtype=float).tolist(),
        "object_pose": list(traj.object_pose),
        "steps": steps,
        "checks": checks,
        "provenance": provenance,
    }
    text = json.dumps(plan, indent=2, default=_json_default) + "\n"
    return {"plan.json": text, **csvs}


def _json_default(value):
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def segment_csv(seg: ArmSegment) -> str:
    """CSV text of one segment: header, then one row per 1 ms tick (t exact to the ms)."""
    # + 0.0 writes a signed zero (a rest row of a negative move) as 0, not -0.
    values = (np.hstack([seg.q, seg.dq, seg.ddq]).astype(np.float64) + 0.0).tolist()
    lines = [CSV_HEADER]
    for i, row in enumerate(values):
        lines.append(f"{i / CONTROL_RATE_HZ:.3f}," + ",".join([f"{v:.17g}" for v in row]))
    return "\n".join(lines) + "\n"


def read_franka_csv(out_dir: Path | str) -> Library:
    """Read an export folder back as a one-trajectory Library, so that what a runner would
    stream can be checked from the files alone. Its provenance is plan.json's, with the
    robot and limits the plan was exported for.

    Floats round-trip bit-exactly (written "%.17g"). Raises BadInput (one line) if the folder,
    plan.json or a CSV is missing, of another format, or malformed (header, row count, times
    off the 1 ms grid, a nan or inf). The checks stored in plan.json are not trusted: the
    Trajectory's `checks` is empty, for the caller to run afresh.
    """
    out_dir = Path(out_dir)
    plan_path = out_dir / "plan.json"
    try:
        plan = json.loads(plan_path.read_text())
    except FileNotFoundError:
        raise BadInput(
            f"{out_dir} holds no plan.json; give a folder made by `privreal export`"
        ) from None
    except (OSError, ValueError) as exc:
        raise BadInput(f"cannot read {plan_path}: {_reason(exc)}") from None
    if not isinstance(plan, dict) or plan.get("format") != FORMAT:
        raise BadInput(f"{plan_path} is not a privreal franka-csv plan (written by another tool?)")
    if plan.get("format_version") != FORMAT_VERSION:
        raise BadInput(
            f"{plan_path} is franka-csv format version {plan.get('format_version')}; this "
            f"privreal reads version {FORMAT_VERSION}: export it again"
        )
    try:
        steps: list[Step] = []
        for step in plan["steps"]:
            if step["type"] == "arm":
                if not _SEGMENT_NAME.fullmatch(step["csv"]):
                    raise ValueError(f"arm step names {step['csv']!r}, not a segment_NNN.csv")
                seg = _read_segment(out_dir / step["csv"], step["samples"])
                seg.payload_kg = float(step["payload_kg"])
                seg.gripper_actions = [GripperAction.from_dict(a) for a in step["gripper"]]
                steps.append(seg)
            elif step["type"] == "gripper":
                steps.append(GripperAction.from_dict(step))
            else:
                raise ValueError(f"unknown step type {step['type']!r}")
        start_q = np.asarray(plan["start_q"], dtype=np.float64)
        if start_q.shape != (ARM_DOF,) or len(plan["object_pose"]) != 3:
            raise ValueError("start_q must hold 7 joints and object_pose x, y, yaw")
        traj = Trajectory(
            id=plan["trajectory_id"],
            object_pose=tuple(plan["object_pose"]),
            start_q=start_q,
            steps=steps,
        )
        # The export's robot and limits, which may differ from the library's (--robot).
        provenance = {**plan["provenance"], "robot": plan["robot"], "limits": plan["limits"]}
    except (KeyError, TypeError, ValueError) as exc:
        raise BadInput(
            f"{out_dir} is a damaged franka-csv export ({_reason(exc)}); export it again"
        ) from None
    return Library(trajectories=[traj], provenance=provenance)


def _read_segment(path: Path, samples: int) -> ArmSegment:
    """One segment_NNN.csv as an ArmSegment; ValueError on any defect."""
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise ValueError(f"{path.name}: {exc.strerror}") from None
    if not lines or lines[0] != CSV_HEADER:
        raise ValueError(f"{path.name}: header is not {CSV_HEADER[:20]}...")
    rows = lines[1:]
    if len(rows) != samples:
        raise ValueError(f"{path.name}: {len(rows)} rows, plan.json says {samples}")
    fields = [row.split(",") for row in rows]
    bad = next((i for i, f in enumerate(fields) if len(f) != 1 + 3 * ARM_DOF), None)
    if bad is not None:
        raise ValueError(f"{path.name}: row {bad + 1} does not hold t and 21 joint values")
    try:
        values = np.array(fields, dtype=np.float64)
    except ValueError as exc:
        raise ValueError(f"{path.name}: {exc}") from None
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        raise ValueError(f"{path.name}: row {np.argmin(finite) + 1} holds nan or inf")
    ticks = np.arange(len(rows))
    if not np.array_equal(np.round(values[:, 0] * CONTROL_RATE_HZ), ticks):
        raise ValueError(f"{path.name}: times are not on the 1 ms grid from 0")
    q, dq, ddq = np.split(values[:, 1:], 3, axis=1)
    return ArmSegment(q=q, dq=dq, ddq=ddq)


def _reason(exc: Exception) -> str:
    """One line on why a plan or CSV could not be read."""
    if isinstance(exc, KeyError):
        return f"missing key {exc}"
    return (str(exc).splitlines() or [type(exc).__name__])[0]
