"""The runner's cost per 1 kHz control cycle, against the bare pylibfranka command loop.

`privreal execute` streams rows from Python; libfranka gives each cycle 1 ms, and the
robot stops the motion if commands come late. This times privreal.robot.runner's stream
loop (elapsed time -> row, timed gripper actions, JointPositions, motion_finished) over the
longest shipped arm segment, against a stand-in control loop whose readOnce returns at once,
and the bare loop (JointPositions from a row list, writeOnce) in the same run as the
baseline. Prints one JSON object; us_per_cycle is the best of --repeats.
Run: python benchmarks/runner_loop.py [--repeats 5]
"""

import argparse
import json
import time

import pylibfranka

from privreal.io.library import read_library
from privreal.paths import REPO_ROOT
from privreal.robot import runner
from privreal.trajectory import CONTROL_RATE_HZ


class _Period:
    def __init__(self, seconds: float):
        self._seconds = seconds

    def to_sec(self) -> float:
        return self._seconds


class _InstantControl:
    """readOnce returns at once (periods 0, then 1 ms); writeOnce keeps nothing."""

    def __init__(self):
        self._period = _Period(0.0)

    def readOnce(self):  # noqa: N802 - pylibfranka's name
        period, self._period = self._period, _Period(1.0 / CONTROL_RATE_HZ)
        return None, period

    def writeOnce(self, command) -> None:  # noqa: N802 - pylibfranka's name
        pass


class _Robot:
    def set_load(self, *args) -> None:
        pass

    def start_joint_position_control(self, mode) -> _InstantControl:
        return _InstantControl()


class _Gripper:
    def send(self, action, where) -> None:
        pass


def bare_loop(rows: list[list[float]]) -> None:
    control, last = _InstantControl(), len(rows) - 1
    for k, row in enumerate(rows):
        control.readOnce()
        command = pylibfranka.JointPositions(row)
        command.motion_finished = k == last
        control.writeOnce(command)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    library = read_library(REPO_ROOT / "trajectories" / "pivot_grasp.mcap")
    seg = max((s for t in library.trajectories for s in t.arm_segments), key=lambda s: len(s.q))
    timed = [(round(a.at_s * CONTROL_RATE_HZ), a) for a in seg.gripper_actions]
    stream = runner.Stream(seg.q, seg.payload_kg, timed, "plan", 0)
    rows = seg.q.tolist()
    best = {"runner": float("inf"), "bare": float("inf")}
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        runner._stream(pylibfranka, _Robot(), stream, _Gripper(), lambda message: None)
        best["runner"] = min(best["runner"], time.perf_counter() - t0)
        t0 = time.perf_counter()
        bare_loop(rows)
        best["bare"] = min(best["bare"], time.perf_counter() - t0)
    us = {k: v / len(rows) * 1e6 for k, v in best.items()}
    print(
        json.dumps(
            {
                "rows": len(rows),
                "timed_gripper_actions": len(timed),
                "runner_us_per_cycle": round(us["runner"], 2),
                "bare_us_per_cycle": round(us["bare"], 2),
                "ratio": round(us["runner"] / us["bare"], 3),
                "cycle_budget_us": 1e6 / CONTROL_RATE_HZ,
            }
        )
    )


if __name__ == "__main__":
    main()
