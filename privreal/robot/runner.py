"""Stream an exported plan to a real Franka Research 3 through pylibfranka.

The plan is a folder from `privreal export`, read back from its files (read_franka_csv) and
checked afresh against the robot's limits before the robot is touched. Then, step by step:
- an arm step is streamed row by row at 1 kHz through libfranka's external joint-position
  loop (`start_joint_position_control`, `readOnce`/`writeOnce`); the first cycle sends the
  first row, each later one the row at the loop's elapsed time since, so a late cycle skips
  rows as libfranka's own examples do, and the last row carries `motion_finished`;
- every stream starts at the robot's commanded pose `q_d`, as libfranka requires: where
  `q_d` is not the step's first row (the robot is elsewhere before the plan, or settled
  a hair off between steps), an approach segment from `q_d` is retimed and checked like the
  plan and streamed first. One that moves a joint more than APPROACH_FREE_RAD needs
  `allow_approach` (the user has seen where the arm will go);
- the gripper runs in a process of its own. pylibfranka's `Gripper.move`/`grasp` block and
  hold Python's GIL (no `gil_scoped_release` in its bindings), so a second thread would
  stall the 1 kHz loop for the whole finger motion; a timed action is queued to that process
  at its tick instead, and the next step waits until every action has finished. A grasp
  that reports no object within GRASP_EPSILON_M ends the plan after its segment.

FR3 only: pylibfranka is libfranka 0.21, and a Panda (FER) needs libfranka < 0.10.
"""

import dataclasses
import multiprocessing
import queue
from collections.abc import Callable

import numpy as np

from privreal.check import check_segment
from privreal.errors import BadInput, CheckFailed, RobotStopped
from privreal.report import failing_summary, run_checks, table_of
from privreal.retime import retime_path
from privreal.robot.limits import RobotLimits
from privreal.trajectory import CONTROL_RATE_HZ, ArmSegment, GripperAction, Library, Trajectory

APPROACH_SAFETY = 0.3  # fraction of the limits an approach segment is retimed to
APPROACH_FREE_RAD = 0.01  # largest joint move an approach makes without allow_approach
SAME_POSE_RAD = 1e-9  # q_d this close to a stream's first row needs no approach
GRASP_EPSILON_M = 0.005  # libfranka's default grasp tolerance, inner and outer
GRIPPER_TIMEOUT_S = 30.0  # longest wait for one gripper action's result
# libfranka's examples' setDefaultBehavior: the 20 N reflex the simulation models.
COLLISION_TORQUE_NM = [20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0]
COLLISION_FORCE_N = [20.0, 20.0, 20.0, 25.0, 25.0, 25.0]
TCP_IN_FLANGE_M = [0.0, 0.0, 0.1034]  # the Franka Hand's TCP: where a held box's mass sits
LOAD_INERTIA_KGM2 = [1e-3, 0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0, 1e-3]  # libfranka's examples


def _pylibfranka():
    try:
        import pylibfranka
    except ImportError:
        raise BadInput("running a plan needs pylibfranka: pip install 'privreal[robot]'") from None
    return pylibfranka


def connect_robot(ip: str, realtime: bool = True):
    """A pylibfranka.Robot at `ip` (realtime False: libfranka's kIgnore, for a machine
    without a real-time kernel). Raises RobotStopped (one line) if it cannot connect."""
    franka = _pylibfranka()
    config = franka.RealtimeConfig.kEnforce if realtime else franka.RealtimeConfig.kIgnore
    try:
        return franka.Robot(ip, config)
    except _robot_errors(franka) as exc:
        raise RobotStopped(f"cannot connect to the robot at {ip}: {_first_line(exc)}") from None


def connect_gripper(ip: str):
    """A pylibfranka.Gripper at `ip` (GripperProcess's default connect)."""
    return _pylibfranka().Gripper(ip)


@dataclasses.dataclass
class Stream:
    """One arm stream as it will be sent: q (T, 7) rad, 1 ms apart; payload_kg; the timed
    gripper actions as (tick, action); kind "plan" or "approach"; step: its index in the
    plan (approaches: the step they lead into)."""

    q: np.ndarray
    payload_kg: float
    timed: list[tuple[int, GripperAction]]
    kind: str
    step: int


def checked_plan(library: Library, limits: RobotLimits) -> Trajectory:
    """The export's one trajectory, after every hard check against `limits` passed.

    Raises BadInput for a plan that is not for the FR3, CheckFailed if a check fails."""
    (traj,) = library.trajectories
    if limits.name != "fr3":
        raise BadInput(
            f"this plan is for the {limits.name}; pylibfranka (libfranka 0.21) drives the FR3 "
            "only: export for it with --robot fr3 (a Panda needs libfranka < 0.10)"
        )
    problem = failing_summary(run_checks(traj, limits, library.provenance))
    if problem:
        raise CheckFailed(
            f"the plan fails its checks for the {limits.name} ({problem}); export again"
        )
    return traj


def schedule(traj: Trajectory) -> list[dict]:
    """What the plan sends, step by step: arm steps (duration, rows, payload, timed gripper
    actions with their ticks) and gripper steps, as JSON values."""
    out = []
    for i, step in enumerate(traj.steps):
        if isinstance(step, ArmSegment):
            out.append(
                {
                    "step": i,
                    "type": "arm",
                    "duration_s": step.duration_s,
                    "rows": len(step.q),
                    "payload_kg": step.payload_kg,
                    "gripper": [
                        {**a.to_dict(), "tick": _tick(a.at_s)} for a in step.gripper_actions
                    ],
                }
            )
        else:
            out.append({"step": i, **step.to_dict()})
    return out


def approach(
    q_from: np.ndarray, into: Stream, limits: RobotLimits, provenance: dict
) -> Stream | None:
    """A checked rest-to-rest segment from q_from (7,) rad to the first row of `into`, with
    its payload, or None if they are the same pose. Raises CheckFailed if it fails a hard
    check (a table in the way, say)."""
    q_to = into.q[0]
    if np.max(np.abs(q_to - q_from)) <= SAME_POSE_RAD:
        return None
    seg = retime_path(np.stack([q_from, q_to]), limits, safety=APPROACH_SAFETY)
    seg.q[-1] = q_to  # bit-exact hand-over to the step's first row
    problem = failing_summary(check_segment(seg, limits, table_of(provenance)))
    if problem:
        raise CheckFailed(
            f"the approach to step {into.step} fails its checks ({problem}); move the arm"
        )
    return Stream(seg.q, into.payload_kg, [], "approach", into.step)


class GripperProcess:
    """The Franka Hand, driven from a process of its own (see the module's docstring).

    connect(ip) -> an object with pylibfranka.Gripper's move(width, speed) and
    grasp(width, speed, force, epsilon_inner, epsilon_outer); it must be importable by name
    (the process is spawned). Use as a context manager."""

    def __init__(self, ip: str, connect: Callable = connect_gripper):
        ctx = multiprocessing.get_context("spawn")
        self._requests, self._results = ctx.Queue(), ctx.Queue()
        self._process = ctx.Process(
            target=_gripper_loop, args=(connect, ip, self._requests, self._results), daemon=True
        )
        self._outstanding: list[str] = []

    def __enter__(self) -> "GripperProcess":
        self._process.start()
        kind, detail = self._results.get(timeout=GRIPPER_TIMEOUT_S)
        if kind != "ready":
            raise RobotStopped(f"the gripper did not connect: {detail}")
        return self

    def __exit__(self, *exc) -> None:
        self._requests.put(None)
        self._process.join(timeout=GRIPPER_TIMEOUT_S)
        if self._process.is_alive():
            self._process.kill()

    def send(self, action: GripperAction, where: str) -> None:
        """Queue `action` (returns at once); `where` names it in errors."""
        self._requests.put(action.to_dict())
        self._outstanding.append(where)

    def wait(self) -> list[dict]:
        """Block until every queued action has finished; raise RobotStopped if one failed."""
        done = []
        while self._outstanding:
            where = self._outstanding.pop(0)
            try:
                ok, detail = self._results.get(timeout=GRIPPER_TIMEOUT_S)
            except queue.Empty:
                raise RobotStopped(f"the gripper gave no result for {where}") from None
            done.append({"where": where, "ok": ok})
            if not ok:
                raise RobotStopped(f"{where} failed: {detail}; the plan stopped there")
        return done


def _gripper_loop(connect: Callable, ip: str, requests, results) -> None:
    try:
        gripper = connect(ip)
    except Exception as exc:  # noqa: BLE001 - reported to the parent, one line
        results.put(("error", _first_line(exc)))
        return
    results.put(("ready", ""))
    while (request := requests.get()) is not None:
        action = GripperAction.from_dict(request)
        try:
            if action.action == "grasp":
                ok = gripper.grasp(
                    action.width_m,
                    action.speed_mps,
                    action.force_n,
                    GRASP_EPSILON_M,
                    GRASP_EPSILON_M,
                )
                mm = (GRASP_EPSILON_M * 1000, action.width_m * 1000)
                detail = "" if ok else "no object within {:.0f} mm of {:.1f} mm".format(*mm)
            else:
                ok = gripper.move(action.width_m, action.speed_mps)
                detail = "" if ok else "the fingers did not reach the width"
        except Exception as exc:  # noqa: BLE001 - libfranka's exceptions, reported as a result
            ok, detail = False, _first_line(exc)
        results.put((ok, detail))


def run_plan(
    traj: Trajectory,
    limits: RobotLimits,
    provenance: dict,
    robot,
    gripper: GripperProcess,
    allow_approach: bool = False,
    progress: Callable[[str], None] = lambda message: None,
) -> dict:
    """Execute a checked plan (checked_plan) on `robot` (a pylibfranka.Robot, connected).

    Returns {"streams": [_stream's reports, in order], "gripper": [{"where", "ok"}]}.
    Raises CheckFailed before any motion of an approach that is too long or fails a check,
    RobotStopped if libfranka or the gripper stops the plan (the arm is then at rest)."""
    franka = _pylibfranka()
    report = {"streams": [], "gripper": []}
    try:
        robot.set_collision_behavior(
            COLLISION_TORQUE_NM, COLLISION_TORQUE_NM, COLLISION_FORCE_N, COLLISION_FORCE_N
        )
        for i, step in enumerate(traj.steps):
            if isinstance(step, GripperAction):
                progress(f"step {i}: gripper {step.action} to {step.width_m * 1000:.1f} mm")
                gripper.send(step, f"step {i} ({step.action})")
                report["gripper"] += gripper.wait()
                continue
            stream = Stream(
                step.q,
                step.payload_kg,
                [(_tick(a.at_s), a) for a in step.gripper_actions],
                "plan",
                i,
            )
            q_d = np.asarray(robot.read_once().q_d, dtype=float)
            move = float(np.max(np.abs(step.q[0] - q_d)))
            if move > APPROACH_FREE_RAD and not allow_approach:
                raise CheckFailed(
                    f"the arm is {move:.3f} rad from step {i}'s start (more than "
                    f"{APPROACH_FREE_RAD} rad); pass --allow-approach to move it there first"
                )
            lead = approach(q_d, stream, limits, provenance)
            for s in [lead, stream] if lead is not None else [stream]:
                report["streams"].append(_stream(franka, robot, s, gripper, progress))
            report["gripper"] += gripper.wait()
    except _robot_errors(franka) as exc:
        raise RobotStopped(
            f"libfranka stopped the plan: {_first_line(exc)}; "
            "clear the error in Desk before the next run"
        ) from None
    return report


def _stream(franka, robot, s: Stream, gripper: GripperProcess, progress) -> dict:
    """Send one stream; returns {"kind", "step", "rows", "commands", "gripper_sent": [{"action",
    "tick" (its at_s), "row" (the row being sent when it was queued)}]}."""
    progress(f"step {s.step}: {s.kind} stream, {(len(s.q) - 1) / CONTROL_RATE_HZ:.3f} s")
    robot.set_load(s.payload_kg, TCP_IN_FLANGE_M, LOAD_INERTIA_KGM2)
    rows = s.q.tolist()
    last = len(rows) - 1
    timed = list(s.timed)
    control = robot.start_joint_position_control(franka.ControllerMode.JointImpedance)
    elapsed_s, commands, sent = 0.0, 0, []
    while True:
        _, period = control.readOnce()
        if commands:  # the first cycle sends row 0 (= q_d), whatever time it reports
            elapsed_s += period.to_sec()
        k = min(round(elapsed_s * CONTROL_RATE_HZ), last)
        while timed and timed[0][0] <= k:
            tick, action = timed.pop(0)
            sent.append({"action": action.action, "tick": tick, "row": k})
            gripper.send(
                action, f"step {s.step}'s {action.action} at {tick / CONTROL_RATE_HZ:.3f} s"
            )
        command = franka.JointPositions(rows[k])
        command.motion_finished = k == last
        control.writeOnce(command)
        commands += 1
        if k == last:
            return {
                "kind": s.kind,
                "step": s.step,
                "rows": len(rows),
                "commands": commands,
                "gripper_sent": sent,
            }


def _tick(at_s: float) -> int:
    return round(at_s * CONTROL_RATE_HZ)


def _robot_errors(franka) -> tuple[type[Exception], ...]:
    names = (
        "ControlException",
        "CommandException",
        "NetworkException",
        "RealtimeException",
        "InvalidOperationException",
        "FrankaException",
    )
    return tuple(getattr(franka, n) for n in names)


def _first_line(exc: Exception) -> str:
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
