"""The example libraries in `trajectories/`: made from the shipped policies, they pass every
check of today's code, export, and hand off to the calibration example's box pose."""

import hashlib
import json
import math
import shlex
import subprocess
import sys

import pytest

from privreal.io.library import read_library
from privreal.paths import CALIBRATION_DIR, REPO_ROOT

EXAMPLE = CALIBRATION_DIR / "example"
LOCATE = [
    *("--image", EXAMPLE / "box.png", "--camera", EXAMPLE / "camera.yaml"),
    *("--handeye", EXAMPLE / "handeye.yaml", "--marker-id", 7, "--marker-m", 0.07),
]


def privreal(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "privreal_cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO_ROOT,  # the libraries name their policies relative to the repository
    )


@pytest.mark.parametrize("name", ["push_grasp", "pivot_grasp"])
def test_a_shipped_library_comes_from_the_shipped_policy_validates_and_exports(name, tmp_path):
    library = REPO_ROOT / "trajectories" / f"{name}.mcap"
    policy = f"policies/{name}.pt"
    provenance = read_library(library).provenance
    remake = f"privreal distill {policy} --episodes 4 --seed 0 --out trajectories/{name}.mcap"
    assert provenance["checkpoint"] == policy, remake
    sha = hashlib.sha256((REPO_ROOT / policy).read_bytes()).hexdigest()
    assert provenance["checkpoint_sha256"] == sha, f"the policy changed; run {remake}"
    validated = privreal("validate", library, "--json")
    assert validated.returncode == 0, f"{validated.stderr}; after a change to the checks, {remake}"
    report = json.loads(validated.stdout)
    assert report["ok"] and len(report["trajectories"]) >= 3
    out = tmp_path / "replay"
    exported = privreal("export", library, "--format", "franka-csv", "--out", out, "--json")
    assert exported.returncode == 0, exported.stderr
    plan = json.loads((out / "plan.json").read_text())
    assert plan["provenance"]["checkpoint_sha256"] == sha


def test_the_distill_that_select_suggests_makes_trajectories_it_then_selects(tmp_path):
    """The calibration example's box (0.52 m, -0.06 m, 0.35 rad) has no close trajectory in
    the shipped push library; the command select prints, run as printed but for 4 episodes
    and with the box's yaw given a half turn (the same box), writes trajectories that all
    start close enough, and select picks one of them."""
    shipped = REPO_ROOT / "trajectories" / "push_grasp.mcap"
    far = privreal("select", shipped, *LOCATE, "--json")
    assert far.returncode == 1, far.stderr
    words = shlex.split(json.loads(far.stdout)["distill_command"])
    assert words[:3] == ["privreal", "distill", "policies/push_grasp.pt"]
    near = tmp_path / "near.mcap"
    words[words.index("--out") + 1] = str(near)
    words[words.index("--episodes") + 1] = "4"
    x, y, yaw = map(float, words[words.index("--object-pose") + 1].split(","))
    words[words.index("--object-pose") + 1] = f"{x},{y},{yaw + math.pi}"
    made = privreal(*words[1:], "--json")
    assert made.returncode == 0, made.stderr
    centre = read_library(near).provenance["randomization"]["object_pose_center"]
    assert math.isclose(centre[2], yaw, abs_tol=1e-9)  # folded back by distill
    written = json.loads(made.stdout)["trajectories"]
    assert written >= 1
    chosen = privreal("select", near, *LOCATE, "--json")
    assert chosen.returncode == 0, chosen.stderr
    assert json.loads(chosen.stdout)["candidates"] == written
