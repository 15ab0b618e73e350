"""`privreal validate` and `privreal export`: exit codes, stdout/stderr contract, output files.

End-to-end cases run the installed console script in a subprocess; the matrix of bad inputs
runs in-process through typer's CliRunner (same app, same error handling, much faster).
"""

import importlib.util
import json
import subprocess
from pathlib import Path

import pytest
from privreal_cli.app import app
from test_export import compressed
from test_mcap_library import BAD_KINDS, bad_files
from typer.testing import CliRunner

from privreal.io.library import write_library
from privreal.trajectory import Library

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("regen_golden", ROOT / "scripts/regen_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)


def privreal(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["privreal", *map(str, args)], capture_output=True, text=True, timeout=120
    )


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def assert_one_line_error(stderr: str) -> None:
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), stderr


@pytest.fixture(scope="module")
def libs(tmp_path_factory) -> dict[str, Path]:
    """good.mcap: the golden trajectory (replay 0.9) and a copy (replay 0.5); mixed.mcap adds
    a most robust one (replay 1.0) that moves 4x too fast (acceleration over the limit)."""
    folder = tmp_path_factory.mktemp("libs")
    base = golden.golden_library()
    good = base.trajectories[0]
    good.replay_success_rate = 0.9
    slow = golden.golden_library().trajectories[0]
    slow.id, slow.replay_success_rate = "slow_001", 0.5
    fast = golden.golden_library().trajectories[0]
    fast.id, fast.replay_success_rate = "fast_002", 1.0
    fast.steps[0] = compressed(fast.steps[0], 4)
    heavy = golden.golden_library().trajectories[0]
    heavy.id = "heavy_003"
    heavy.steps[2].payload_kg = 20.0  # torque over its (recommended) limit; kinematics fine
    paths = {
        "good": folder / "good.mcap",
        "mixed": folder / "mixed.mcap",
        "heavy": folder / "heavy.mcap",
    }
    write_library(paths["good"], Library([good, slow], base.provenance))
    write_library(paths["mixed"], Library([good, slow, fast], base.provenance))
    write_library(paths["heavy"], Library([heavy], base.provenance))
    return paths


def test_validate_passes_prints_table_and_plots(libs, tmp_path):
    png = tmp_path / "plot.png"
    result = privreal("validate", libs["good"], "--plot", png)
    assert result.returncode == 0, result.stderr
    _, header, *rows, legend = result.stdout.strip().splitlines()  # names wrap onto 2 lines
    assert header.split()[:4] == ["trajectory", "ok", "position", "velocity"]
    assert [r.split()[:2] for r in rows] == [["golden_000", "yes"], ["slow_001", "yes"]]
    assert "all trajectories pass" in legend
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_validate_json_reports_the_failing_trajectory(libs):
    result = privreal("validate", libs["mixed"], "--json")
    assert result.returncode == 1
    report = json.loads(result.stdout)  # one JSON object, nothing else on stdout
    assert report["ok"] is False and report["robot"] == "panda"
    assert [(t["id"], t["ok"]) for t in report["trajectories"]] == [
        ("golden_000", True),
        ("slow_001", True),
        ("fast_002", False),
    ]
    fast = report["trajectories"][2]["checks"]
    assert fast["acceleration"]["ok"] is False and fast["acceleration"]["worst"] > 1
    for checks in (t["checks"] for t in report["trajectories"]):
        for check in checks.values():
            assert {"ok", "worst", "limit"} <= set(check)
            assert check["ok"] == (check["worst"] <= 1)


def test_validate_checks_an_export_folder_from_its_csvs(libs, tmp_path):
    """What a runner would stream is checked as read back; an edited CSV fails (exit 1)."""
    out = tmp_path / "replay"
    assert invoke("export", libs["good"], "--format", "franka-csv", "--out", out).exit_code == 0
    result = invoke("validate", out, "--json")
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["ok"] is True and [t["id"] for t in report["trajectories"]] == ["golden_000"]
    # Joint 1 jumps 2 mrad from row 101 on: 2 rad/s in one tick, still inside its range.
    csv = out / "segment_000.csv"
    lines = csv.read_text().splitlines()
    for i in range(101, len(lines)):
        t, q1, *rest = lines[i].split(",")
        lines[i] = ",".join([t, repr(float(q1) + 0.002), *rest])
    csv.write_text("\n".join(lines) + "\n")
    result = invoke("validate", out, "--json")
    assert result.exit_code == 1
    checks = json.loads(result.stdout)["trajectories"][0]["checks"]
    assert checks["position"]["ok"] is True
    assert checks["acceleration"]["ok"] is False and checks["jerk"]["ok"] is False
    result = invoke("validate", out, "--replay")
    assert result.exit_code == 2 and "--replay needs the trajectory library" in result.stderr
    (out / "plan.json").unlink()
    result = invoke("validate", out)
    assert result.exit_code == 2 and result.stdout == ""
    assert_one_line_error(result.stderr)
    assert "holds no plan.json" in result.stderr


def test_validate_table_marks_failures(libs):
    result = invoke("validate", libs["mixed"])
    assert result.exit_code == 1
    fast_row = next(line for line in result.stdout.splitlines() if line.startswith("fast_002"))
    assert "FAIL" in fast_row and "*" in fast_row


def test_recommended_limits_are_reported_not_judged(libs, tmp_path):
    """Torque is a recommended limit (Franka's own controller shapes the torque): over it,
    validate still passes with the cell marked '!', and export warns but writes."""
    result = invoke("validate", libs["heavy"], "--json")
    assert result.exit_code == 0
    checks = json.loads(result.stdout)["trajectories"][0]["checks"]
    assert checks["torque"]["ok"] is False and checks["torque"]["necessary"] is False
    table = invoke("validate", libs["heavy"]).stdout
    assert "!" in next(line for line in table.splitlines() if line.startswith("heavy_003"))
    result = invoke("export", libs["heavy"], "--format", "franka-csv", "--out", tmp_path / "o")
    assert result.exit_code == 0 and "warning: over recommended limits" in result.stderr
    assert (tmp_path / "o" / "segment_001.csv").exists()


def test_export_default_is_the_most_robust_and_refuses_failures(libs, tmp_path):
    out = tmp_path / "export"
    result = privreal("export", libs["good"], "--format", "franka-csv", "--out", out)
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "plan.json").read_text())["trajectory_id"] == "golden_000"
    assert sorted(p.name for p in out.iterdir()) == [
        "plan.json",
        "segment_000.csv",
        "segment_001.csv",
    ]

    refused = tmp_path / "refused"
    result = privreal("export", libs["mixed"], "--format", "franka-csv", "--out", refused)
    assert result.returncode == 1  # most robust is fast_002 (replay 1.0): over the limit
    assert_one_line_error(result.stderr)
    assert "fast_002" in result.stderr and not refused.exists()


def test_export_json_and_trajectory_choice(libs, tmp_path):
    out = tmp_path / "slow"
    result = invoke(
        "export",
        libs["mixed"],
        "--format",
        "franka-csv",
        "--trajectory",
        "slow_001",
        "--robot",
        "fr3",
        "--out",
        out,
        "--json",
    )
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["trajectory"] == "slow_001" and summary["robot"] == "fr3"
    assert [Path(p).name for p in summary["files"]] == [
        "plan.json",
        "segment_000.csv",
        "segment_001.csv",
    ]
    assert json.loads((out / "plan.json").read_text())["limits"]["name"] == "fr3"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--format", "csv"], "unknown --format 'csv'"),
        (["--format", "franka-csv", "--robot", "ur5"], "unknown robot 'ur5'"),
        (["--format", "franka-csv", "--trajectory", "nope"], "no trajectory 'nope'"),
    ],
)
def test_export_bad_options_exit_2(libs, tmp_path, args, message):
    out = tmp_path / "out"
    result = invoke("export", libs["good"], *args, "--out", out)
    assert result.exit_code == 2
    assert_one_line_error(result.stderr)
    assert message in result.stderr and not out.exists()


def test_unwritable_outputs_exit_2(libs, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    result = privreal("export", libs["good"], "--format", "franka-csv", "--out", blocker / "out")
    assert result.returncode == 2
    assert_one_line_error(result.stderr)
    result = invoke("validate", libs["good"], "--plot", blocker / "plot.png")
    assert result.exit_code == 2
    assert_one_line_error(result.stderr)


def test_replay_is_reported_per_trajectory(libs, monkeypatch):
    from privreal.distill import replay

    calls = []

    def fake_replay(traj, provenance):
        calls.append((traj.id, provenance["robot"]))
        return 0.75

    monkeypatch.setattr(replay, "replay_trajectory", fake_replay)
    result = invoke("validate", libs["good"], "--replay", "--json")
    assert result.exit_code == 0, result.stderr
    rows = json.loads(result.stdout)["trajectories"]
    assert [r["replay_success_rate"] for r in rows] == [0.75, 0.75]
    assert calls == [("golden_000", "panda"), ("slow_001", "panda")]
    table = invoke("validate", libs["good"], "--replay").stdout
    assert "replay" in table.splitlines()[1] and "0.75" in table


@pytest.fixture(scope="module")
def bad(tmp_path_factory, libs) -> dict[str, Path]:
    return bad_files(libs["good"], tmp_path_factory.mktemp("bad"))


@pytest.mark.parametrize("kind", BAD_KINDS)
@pytest.mark.parametrize("cmd", ["validate", "export"])
def test_bad_files_exit_2_with_one_line(bad, tmp_path, kind, cmd):
    out = tmp_path / "out"
    extra = ["--format", "franka-csv", "--out", out] if cmd == "export" else ["--plot", out]
    result = invoke(cmd, bad[kind], *extra)
    assert result.exit_code == 2, result.output
    assert_one_line_error(result.stderr)
    assert result.stdout == "" and not out.exists()


@pytest.mark.parametrize(
    "kind", ["missing", "truncated_half", "bitflip_chunk_middle", "other_tool"]
)
def test_bad_files_in_a_real_process(bad, tmp_path, kind):
    result = privreal("validate", bad[kind], "--json")
    assert result.returncode == 2 and result.stdout == ""
    assert_one_line_error(result.stderr)
