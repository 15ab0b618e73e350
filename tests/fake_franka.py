"""A stand-in for the robot side of pylibfranka's Robot and Gripper, for the runner's tests.

FakeRobot holds the commanded pose q_d and records what reaches it: every command of every
stream, in order, with its motion_finished flag and the time it arrived; its control loop
keeps real time (a cycle every 1 ms), as the robot's does. FakeGripper runs in
the runner's gripper process and appends each call to the JSON-lines file named by
$FAKE_GRIPPER_LOG; a grasp succeeds unless $FAKE_GRASP_FAILS is set.
"""

import json
import os
import time

import numpy as np


class _State:
    def __init__(self, q_d: np.ndarray):
        self.q = self.q_d = [float(v) for v in q_d]


class _Period:
    def __init__(self, seconds: float):
        self._seconds = seconds

    def to_sec(self) -> float:
        return self._seconds


class FakeRobot:
    """q_d (7,) rad: the pose the robot rests at. late: indices of control cycles (counted over
    all streams) that come 2 ms after the one before instead of 1 ms. settle (7,) rad: added
    to q_d when a stream finishes (a robot that rests a hair off its last command).
    first_period_s: the time the first readOnce of a stream reports."""

    def __init__(self, q_d, late=(), settle=None, first_period_s=0.0):
        self.q_d = np.asarray(q_d, dtype=float)
        self.late = set(late)
        self.settle = np.zeros(7) if settle is None else np.asarray(settle, dtype=float)
        self.first_period_s = first_period_s
        self.streams: list[dict] = []
        self.loads: list[float] = []
        self.collision_behavior = None
        self.cycles = 0

    def read_once(self) -> _State:
        return _State(self.q_d)

    def set_collision_behavior(self, *thresholds) -> None:
        self.collision_behavior = thresholds

    def set_load(self, mass_kg, com_m, inertia) -> None:
        self.loads.append(mass_kg)

    def start_joint_position_control(self, mode) -> "_Control":
        if self.streams and not self.streams[-1]["finished"]:
            raise RuntimeError("a stream is still running")
        stream = {"mode": mode, "start_q_d": self.q_d.copy(), "q": [], "t": [], "finished": False}
        self.streams.append(stream)
        return _Control(self, stream)


class _Control:
    def __init__(self, robot: FakeRobot, stream: dict):
        self._robot, self._stream, self._first = robot, stream, True

    def readOnce(self):  # noqa: N802 - pylibfranka's name
        """The next cycle's state and the time since the last one: real time, 1 ms apart
        (late ones 2 ms); the first reports the robot's first_period_s."""
        if self._first:
            period, self._due = self._robot.first_period_s, time.monotonic()
        else:
            period = 0.002 if self._robot.cycles in self._robot.late else 0.001
            self._due += period
        self._first = False
        self._robot.cycles += 1
        while time.monotonic() < self._due:
            pass
        return _State(self._robot.q_d), _Period(period)

    def writeOnce(self, command) -> None:  # noqa: N802 - pylibfranka's name
        if self._stream["finished"]:
            raise RuntimeError("command after motion_finished")
        self._stream["q"].append(list(command.q))
        self._stream["t"].append(time.monotonic())
        self._stream["finished"] = bool(command.motion_finished)
        self._robot.q_d = np.asarray(command.q, dtype=float)
        if self._stream["finished"]:
            self._robot.q_d = self._robot.q_d + self._robot.settle


class FakeGripper:
    def __init__(self, ip: str):
        self._log = os.environ["FAKE_GRIPPER_LOG"]
        self._write({"call": "connect", "ip": ip})

    def move(self, width, speed) -> bool:
        self._write({"call": "move", "args": [width, speed]})
        return True

    def grasp(self, width, speed, force, epsilon_inner, epsilon_outer) -> bool:
        self._write({"call": "grasp", "args": [width, speed, force, epsilon_inner, epsilon_outer]})
        return not os.environ.get("FAKE_GRASP_FAILS")

    def _write(self, record: dict) -> None:
        with open(self._log, "a") as f:
            f.write(json.dumps({**record, "t": time.monotonic()}) + "\n")


def gripper_calls(log_path) -> list[dict]:
    with open(log_path) as f:
        return [json.loads(line) for line in f]
