"""`privreal demo` (README's main job) end to end on the shipped policy, and its bad input."""

import hashlib
import json
import subprocess
import sys
from pathlib import Path

SHIPPED = Path(__file__).resolve().parents[1] / "policies" / "push_grasp.pt"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "privreal_cli", "demo", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_the_demo_plays_distills_validates_and_exports_the_shipped_policy(tmp_path):
    """The shipped policy's rollouts become a library whose most robust trajectory replays
    open-loop to a success (before the distillation kept the policy's pace and path, none
    of them did: docs/RESULTS.md, section 27) and is exported with its provenance."""
    out = tmp_path / "demo"
    result = run("--play-episodes", "4", "--distill-episodes", "32", "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    sha = hashlib.sha256(SHIPPED.read_bytes()).hexdigest()
    assert summary["checkpoint_sha256"] == sha and summary["task"] == "push-grasp"
    assert summary["play"]["episodes"] == 4
    assert summary["distill"]["trajectories"] >= 1 and summary["validate"]["ok"]
    assert summary["export"]["replay_success_rate"] > 0, summary
    plan = json.loads((out / "replay" / "plan.json").read_text())
    assert plan["trajectory_id"] == summary["export"]["trajectory"]
    assert plan["provenance"]["checkpoint_sha256"] == sha
    segments = sorted((out / "replay").glob("segment_*.csv"))
    assert [str(p) for p in [out / "replay" / "plan.json", *segments]] == summary["export"]["files"]
    assert (out / "push_grasp.mcap").is_file()


def test_the_demo_refuses_a_missing_policy_in_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "demo"
    result = run("--policy", str(tmp_path / "nope.pt"), "--out", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in result.stderr
    assert not out.exists()
