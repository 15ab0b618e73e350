"""franka-csv export: the committed golden export, the layout, refusals, the output folder."""

import dataclasses
import importlib.util
import json
import re
from pathlib import Path

import numpy as np
import pytest
from libfranka_ref import limit_with

from privreal.check import check_trajectory
from privreal.errors import BadInput, CheckFailed
from privreal.io.franka_csv import CSV_HEADER, export_franka_csv, read_franka_csv
from privreal.io.library import read_library
from privreal.robot.limits import load_limits
from privreal.trajectory import ArmSegment, GripperAction

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
_spec = importlib.util.spec_from_file_location("regen_golden", ROOT / "scripts/regen_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

PANDA = load_limits("panda")


@pytest.fixture
def traj():
    return golden.golden_library().trajectories[0]


def export(traj, out: Path, limits=PANDA) -> list[Path]:
    return export_franka_csv(traj, limits, out, golden.golden_provenance())


_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def assert_same_text_and_numbers(got: str, want: str, name: str) -> None:
    """The same text with the numbers taken out, and the same numbers to 1e-9 relative:
    the last digit of a float differs between CPUs (measured: 1 ulp in dq, on two machines)."""
    assert _NUMBER.sub("#", got) == _NUMBER.sub("#", want), f"{name} differs from tests/golden"
    got_n = np.array([float(x) for x in _NUMBER.findall(got)])
    want_n = np.array([float(x) for x in _NUMBER.findall(want)])
    np.testing.assert_allclose(got_n, want_n, rtol=1e-9, atol=1e-15, err_msg=name)


def test_export_matches_committed_golden_files(tmp_path):
    """After an intended change run scripts/regen_golden.py and review."""
    golden.regenerate(tmp_path)
    committed = sorted(p.name for p in (GOLDEN / "franka_csv").iterdir())
    assert sorted(p.name for p in (tmp_path / "franka_csv").iterdir()) == committed
    for name in committed:
        assert_same_text_and_numbers(
            (tmp_path / "franka_csv" / name).read_text(),
            (GOLDEN / "franka_csv" / name).read_text(),
            name,
        )


def test_export_of_the_committed_library_matches_too(tmp_path):
    lib = read_library(GOLDEN / "traj.mcap")
    export_franka_csv(lib.trajectories[0], PANDA, tmp_path / "out", lib.provenance)
    for name in ("plan.json", "segment_000.csv", "segment_001.csv"):
        assert_same_text_and_numbers(
            (tmp_path / "out" / name).read_text(), (GOLDEN / "franka_csv" / name).read_text(), name
        )


def test_layout(traj, tmp_path):
    paths = export(traj, tmp_path / "out")
    assert [p.name for p in paths] == ["plan.json", "segment_000.csv", "segment_001.csv"]
    plan = json.loads(paths[0].read_text())
    assert plan["robot"] == "panda" and plan["limits"]["name"] == "panda"
    assert plan["limits"]["dq_max"] == PANDA.dq_max.tolist()
    assert plan["control_rate_hz"] == 1000
    assert plan["start_q"] == traj.start_q.tolist()
    assert plan["provenance"] == golden.golden_provenance()
    assert all(c["ok"] for c in plan["checks"].values())
    assert plan["steps"] == [
        {
            "type": "arm",
            "csv": "segment_000.csv",
            "duration_s": 0.202,
            "samples": 203,
            "payload_kg": 0.0,
            "gripper": [
                {
                    "type": "gripper",
                    "action": "move",
                    "width_m": 0.06,
                    "speed_mps": 0.1,
                    "force_n": 0.0,
                    "at_s": 0.1,
                }
            ],
        },
        {"type": "gripper", "action": "grasp", "width_m": 0.05, "speed_mps": 0.05, "force_n": 20.0},
        {
            "type": "arm",
            "csv": "segment_001.csv",
            "duration_s": 0.152,
            "samples": 153,
            "payload_kg": 0.3,
            "gripper": [],
        },
        {"type": "gripper", "action": "move", "width_m": 0.08, "speed_mps": 0.1, "force_n": 0.0},
    ]
    previous_end = np.asarray(traj.start_q)
    for path, seg in zip(paths[1:], traj.arm_segments, strict=True):
        lines = path.read_text().splitlines()
        assert (
            lines[0]
            == CSV_HEADER
            == (
                "t,q1,q2,q3,q4,q5,q6,q7,dq1,dq2,dq3,dq4,dq5,dq6,dq7,ddq1,ddq2,ddq3,ddq4,ddq5,ddq6,ddq7"
            )
        )
        rows = [line.split(",") for line in lines[1:]]
        assert [r[0] for r in rows] == [f"{i / 1000:.3f}" for i in range(len(seg.q))]
        assert rows[1][0] == "0.001" and rows[-1][0] == f"{(len(seg.q) - 1) / 1000:.3f}"
        values = np.array([[float(v) for v in r[1:]] for r in rows])
        expected = np.hstack([seg.q, seg.dq, seg.ddq]) + 0.0  # -0.0 is written as 0
        assert values.tobytes() == expected.tobytes()  # full precision
        assert np.array_equal(values[0, :7], previous_end)  # starts where the last one ended
        assert not values[[0, -1], 7:].any()  # first and last rows at rest
        previous_end = values[-1, :7]


def compressed(seg: ArmSegment, factor: int) -> ArmSegment:
    """The same path `factor` times faster: velocity x factor, acceleration x factor^2."""
    idx = np.r_[np.arange(0, len(seg.q) - 1, factor), len(seg.q) - 1]
    return ArmSegment(
        q=seg.q[idx],
        dq=seg.dq[idx] * factor,
        ddq=seg.ddq[idx] * factor**2,
        payload_kg=seg.payload_kg,
    )


def test_refuses_a_limit_violation_and_writes_nothing(traj, tmp_path):
    traj.steps[0] = compressed(traj.steps[0], 4)
    with pytest.raises(CheckFailed, match="fails its checks for the panda") as info:
        export(traj, tmp_path / "out")
    assert "acceleration" in str(info.value) and "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "defect, check",
    [
        ("start", "start"),
        ("chain", "start"),
        ("moving_start", "at_rest"),
        ("moving_end", "at_rest"),
    ],
)
def test_refuses_steps_that_do_not_chain_at_rest(traj, tmp_path, defect, check):
    first, second = traj.steps[0], traj.steps[2]
    if defect == "start":
        traj.start_q = traj.start_q + 1e-6
    elif defect == "chain":
        traj.steps[2] = dataclasses.replace(second, q=second.q + 1e-6)
    elif defect == "moving_start":
        first.dq = first.dq.copy()
        first.dq[0, 3] = 1e-3
    else:
        second.ddq = second.ddq.copy()
        second.ddq[-1, 0] = -1e-3
    with pytest.raises(CheckFailed, match="nothing exported") as info:
        export(traj, tmp_path / "out")
    assert f"{check} " in str(info.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "defect, worst",
    [
        ("wider_than_the_hand", 0.09 / 0.08),
        ("faster_than_the_hand", 0.2 / 0.1),
        ("harder_than_the_hand", 80.0 / 70.0),
        ("after_its_segment", 0.25 / 0.202),
        ("before_the_one_before", float("inf")),
        ("timed_outside_a_segment", float("inf")),
        ("while_the_one_before_runs", 0.2 / 0.05),
    ],
)
def test_refuses_gripper_commands_the_hand_would_reject(traj, tmp_path, defect, worst):
    """The Franka Hand takes widths 0-8 cm, speeds up to 0.1 m/s and grasp forces up to 70 N
    (robots/panda.toml); a timed action must fall within its 0.202 s arm segment, in order,
    once the one before it has finished. The golden approach narrows the fingers from 8 to
    6 cm at 0.1 m/s from 0.1 s on, until 0.3 s: its grasp (step 1), a step of its own, waits
    for it with the arm at rest and passes, while a timed action at 0.15 s would be late."""
    narrow = traj.steps[0].gripper_actions[0]
    grasp = traj.steps[1]
    if defect == "wider_than_the_hand":
        traj.steps[0].gripper_actions[0] = dataclasses.replace(narrow, width_m=0.09)
    elif defect == "faster_than_the_hand":
        traj.steps[0].gripper_actions[0] = dataclasses.replace(narrow, speed_mps=0.2)
    elif defect == "harder_than_the_hand":
        traj.steps[1] = dataclasses.replace(grasp, force_n=80.0)
    elif defect == "after_its_segment":
        traj.steps[0].gripper_actions[0] = dataclasses.replace(narrow, at_s=0.25)
    elif defect == "before_the_one_before":
        traj.steps[0].gripper_actions.append(dataclasses.replace(narrow, at_s=0.05))
    elif defect == "while_the_one_before_runs":
        later = dataclasses.replace(narrow, width_m=0.07, at_s=0.15)
        traj.steps[0].gripper_actions.append(later)
    else:
        traj.steps[1] = dataclasses.replace(grasp, at_s=0.0)
    with pytest.raises(CheckFailed, match="nothing exported") as info:
        export(traj, tmp_path / "out")
    assert "gripper " in str(info.value)
    assert list(tmp_path.iterdir()) == []
    assert check_trajectory(traj, PANDA, None)["gripper"]["worst"] == pytest.approx(worst)


def test_refuses_a_trajectory_without_arm_motion(traj, tmp_path):
    traj.steps = [GripperAction("move", 0.08, 0.1)]
    with pytest.raises(CheckFailed, match="no arm segment"):
        export(traj, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_out_dir_rules(traj, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    export(traj, out)  # an empty folder is fine
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    traj.steps = traj.steps[:2]
    export(traj, out)  # a previous export is replaced whole: no stale segment_001.csv
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "segment_000.csv"]
    assert (out / "segment_000.csv").read_bytes() == first["segment_000.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary leftovers

    (out / "notes.txt").write_text("mine")
    with pytest.raises(BadInput, match="not empty"):
        export(traj, out)
    assert (out / "notes.txt").read_text() == "mine"

    other = tmp_path / "other"
    other.mkdir()
    (other / "plan.json").write_text('{"format": "something-else"}')
    with pytest.raises(BadInput, match="not empty"):
        export(traj, other)

    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(BadInput, match="is a file"):
        export(traj, a_file)
    with pytest.raises(BadInput, match="cannot create output folder"):
        export(traj, a_file / "sub" / "out")


def test_fr3_export_names_its_limits(traj, tmp_path):
    """The golden moves are inside the FR3 limits too; the plan names the limits used."""
    fr3 = load_limits("fr3")
    paths = export(traj, tmp_path / "out", limits=fr3)
    plan = json.loads(paths[0].read_text())
    assert plan["robot"] == "fr3" and plan["limits"]["ddq_max"] == fr3.ddq_max.tolist()


def test_an_fr3_export_reads_back_for_the_fr3(traj, tmp_path):
    fr3 = load_limits("fr3")
    export(traj, tmp_path / "out", limits=fr3)
    provenance = read_franka_csv(tmp_path / "out").provenance
    assert golden.golden_provenance()["robot"] == "panda"
    assert provenance["robot"] == "fr3" and provenance["limits"] == fr3.to_dict()


@pytest.mark.parametrize("robot", ["panda", "fr3"])
def test_exported_csvs_pass_libfranka_limitrate_unchanged(traj, tmp_path, robot):
    """The acceptance test of the format: libfranka's own rate limiter leaves every exported
    stream (read back from the CSV text) as it is."""
    limits = load_limits(robot)
    for path in export(traj, tmp_path / "out", limits=limits)[1:]:
        q = np.loadtxt(path, delimiter=",", skiprows=1)[:, 1:8]
        assert np.max(np.abs(limit_with(q, limits) - q)) <= 1e-9


def test_an_export_reads_back_as_the_trajectory_it_came_from(traj, tmp_path):
    export(traj, tmp_path / "out")
    library = read_franka_csv(tmp_path / "out")
    assert library.provenance == {**golden.golden_provenance(), "limits": PANDA.to_dict()}
    (back,) = library.trajectories
    assert back.id == traj.id and back.object_pose == traj.object_pose
    assert back.start_q.tobytes() == traj.start_q.tobytes()
    assert [type(s) for s in back.steps] == [type(s) for s in traj.steps]
    for got, want in zip(back.steps, traj.steps, strict=True):
        if isinstance(want, ArmSegment):
            for name in ("q", "dq", "ddq"):  # bit-exact; -0.0 is written as 0
                assert (getattr(got, name) + 0.0).tobytes() == (getattr(want, name) + 0.0).tobytes()
            assert got.payload_kg == want.payload_kg
            assert got.gripper_actions == want.gripper_actions
        else:
            assert got == want
    assert check_trajectory(back, PANDA, None) == check_trajectory(traj, PANDA, None)


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda d: (d / "plan.json").unlink(), "holds no plan.json"),
        (lambda d: (d / "plan.json").write_text("{"), "cannot read"),
        (lambda d: _edit_plan(d, format="other"), "not a privreal franka-csv plan"),
        (lambda d: _edit_plan(d, format_version=1), "format version 1"),
        (lambda d: (d / "segment_001.csv").unlink(), "segment_001.csv"),
        (lambda d: _edit_plan_step(d, csv="../plan.json"), "not a segment_NNN.csv"),
        (
            lambda d: _edit_csv(d, lambda lines: [*lines[:7], _nan_q1(lines[7]), *lines[8:]]),
            "row 7 holds nan",
        ),
        (lambda d: _edit_csv(d, lambda lines: lines[:-1]), "rows, plan.json says"),
        (lambda d: _edit_csv(d, lambda lines: ["t,q1"] + lines[1:]), "header"),
        (lambda d: _edit_csv(d, lambda lines: [lines[0], lines[2], *lines[2:]]), "1 ms grid"),
        (
            lambda d: _edit_csv(d, lambda lines: [*lines[:5], "0.004,x", *lines[6:]]),
            "row 5 does not hold",
        ),
        (
            lambda d: _edit_csv(
                d, lambda lines: [*lines[:5], lines[5].replace(",", ",x", 1), *lines[6:]]
            ),
            "could not convert",
        ),
    ],
)
def test_a_damaged_export_is_refused_in_one_line(traj, tmp_path, damage, message):
    export(traj, tmp_path / "out")
    damage(tmp_path / "out")
    with pytest.raises(BadInput, match=message) as info:
        read_franka_csv(tmp_path / "out")
    assert "\n" not in str(info.value)


def _edit_plan(folder: Path, **fields) -> None:
    plan = json.loads((folder / "plan.json").read_text())
    (folder / "plan.json").write_text(json.dumps({**plan, **fields}))


def _edit_plan_step(folder: Path, **fields) -> None:
    plan = json.loads((folder / "plan.json").read_text())
    plan["steps"][0].update(fields)
    (folder / "plan.json").write_text(json.dumps(plan))


def _nan_q1(line: str) -> str:
    t, _, *rest = line.split(",")
    return ",".join([t, "nan", *rest])


def _edit_csv(folder: Path, edit) -> None:
    path = folder / "segment_000.csv"
    path.write_text("\n".join(edit(path.read_text().splitlines())) + "\n")
