"""The calibration commands end to end on calibration/example/, and their bad-input errors.

End-to-end cases run the installed `privreal` console script; the bad-input matrix runs
in-process through typer's CliRunner (same app and error handling, faster).
"""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from privreal_cli.app import app
from typer.testing import CliRunner

from privreal.calib.camera import read_camera
from privreal.calib.geometry import angle_deg, from_xyz_quat
from privreal.calib.handeye_files import read_handeye
from privreal.paths import CALIBRATION_DIR, REPO_ROOT

EXAMPLE = CALIBRATION_DIR / "example"
BOARD = CALIBRATION_DIR / "charuco_7x5.yaml"
IMAGES = sorted((EXAMPLE / "images").glob("*.png"))
TRUTH = json.loads((EXAMPLE / "truth.json").read_text())
CAL = ["--camera", EXAMPLE / "camera.yaml", "--handeye", EXAMPLE / "handeye.yaml"]
MARKER = ["--marker-id", 7, "--marker-m", 0.07]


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


def wrap_deg(angle_rad: float) -> float:
    return float(np.degrees((angle_rad + np.pi) % (2 * np.pi) - np.pi))


def test_intrinsics_end_to_end(tmp_path):
    out = tmp_path / "camera.yaml"
    run = privreal(
        "calibrate", "intrinsics", EXAMPLE / "images", "--board", BOARD, "--out", out, "--json"
    )
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert {"fx", "fy", "cx", "cy", "dist", "rms_px", "images_used"} <= result.keys()
    K = np.array(TRUTH["camera"]["K"])
    assert abs(result["fx"] / K[0, 0] - 1) < 0.002 and abs(result["fy"] / K[1, 1] - 1) < 0.002
    assert result["images_used"] == 15 and len(result["dist"]) == 5
    assert np.allclose(read_camera(out).K[0, 0], result["fx"])


def test_handeye_end_to_end_with_variadic_images(tmp_path):
    out = tmp_path / "handeye.yaml"
    run = privreal(
        "calibrate",
        "handeye",
        "--mode",
        "eye-to-hand",
        "--poses",
        EXAMPLE / "poses.json",
        "--images",
        *IMAGES,
        "--camera",
        EXAMPLE / "camera.yaml",
        "--board",
        BOARD,
        "--out",
        out,
        "--json",
    )
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["images_used"] == 15 and result["frame"] == "panda_link0"
    T = from_xyz_quat([result[k] for k in "xyz"], [result[k] for k in ("qx", "qy", "qz", "qw")])
    t = TRUTH["T_base_cam"]
    T_true = from_xyz_quat([t[k] for k in "xyz"], [t[k] for k in ("qx", "qy", "qz", "qw")])
    assert np.linalg.norm(T[:3, 3] - T_true[:3, 3]) < 1e-3 and angle_deg(T, T_true) < 0.1
    assert result["residual"]["reprojection_rms_px"] < 0.5
    stored = read_handeye(out)
    assert not stored.eye_on_hand and np.allclose(stored.T, T, atol=1e-9)
    import yaml  # the easy_handeye layout, key by key

    doc = yaml.safe_load(out.read_text())
    assert doc["parameters"]["eye_on_hand"] is False
    assert list(doc["transformation"]) == ["x", "y", "z", "qx", "qy", "qz", "qw"]


def test_locate_end_to_end():
    run = privreal(
        "locate",
        EXAMPLE / "box.png",
        *CAL,
        *MARKER,
        "--table-z",
        0.0,
        "--marker-height-m",
        0.06,
        "--json",
    )
    assert run.returncode == 0, run.stderr
    box = json.loads(run.stdout)
    x, y, yaw = TRUTH["box_pose_xyyaw"]
    assert np.hypot(box["x"] - x, box["y"] - y) < 2e-3
    assert abs(wrap_deg(box["yaw"] - yaw)) < 1.0
    plain = privreal("locate", EXAMPLE / "box.png", *CAL, *MARKER)
    assert np.allclose(
        [float(v) for v in plain.stdout.split(",")], [box["x"], box["y"], box["yaw"]], atol=1e-4
    )


def test_board_png(tmp_path):
    run = privreal("calibrate", "board", BOARD, "--out", tmp_path / "board.png", "--json")
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert abs(result["square_mm"] - 35.0) < 0.1 and (tmp_path / "board.png").stat().st_size


def example_library(path: Path) -> None:
    from privreal.trajectory import ArmSegment, GripperAction, Library, Trajectory

    io = pytest.importorskip("privreal.io.library", reason="privreal/io/library.py not there")
    x, y, yaw = TRUTH["box_pose_xyyaw"]
    rest = np.zeros((3, 7))

    def traj(tid, pose, rate):
        steps = [ArmSegment(rest, rest, rest), GripperAction("grasp", 0.0, 0.05, 40.0)]
        return Trajectory(tid, pose, np.zeros(7), steps, replay_success_rate=rate)

    library = Library(
        [
            traj("close_fragile", (x + 0.004, y, yaw), 0.5),
            traj("close_robust", (x - 0.008, y + 0.005, yaw + 0.05), 0.9),
            traj("far", (x + 0.2, y, yaw), 1.0),
        ],
        {"checkpoint": "runs/push/checkpoint.pt", "robot": "panda", "table_z_m": 0.0},
    )
    io.write_library(path, library)


def test_select_end_to_end(tmp_path):
    lib = tmp_path / "traj.mcap"
    example_library(lib)
    run = privreal("select", lib, "--image", EXAMPLE / "box.png", *CAL, *MARKER, "--json")
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["trajectory"] == "close_robust" and result["candidates"] == 2
    assert result["match"]["position_m"] < 0.02
    plain = privreal("select", lib, "--object-pose", "0.1,0.3,0")
    assert plain.returncode == 1 and plain.stdout == ""
    assert_one_line_error(plain.stderr)
    command = "privreal distill runs/push/checkpoint.pt --episodes 32 --object-pose 0.1000,0.3000,0"
    assert command in plain.stderr
    far = privreal("select", lib, "--object-pose", "0.1,0.3,0", "--json")
    assert far.returncode == 1
    report = json.loads(far.stdout)
    assert report["trajectory"] is None and report["nearest"]["trajectory"] == "close_robust"
    assert report["distill_command"].startswith("privreal distill runs/push/checkpoint.pt")


# --- bad inputs: one line on stderr, exit 2, no output file -------------------------------


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def handeye_args(
    tmp_path,
    poses=EXAMPLE / "poses.json",
    images=IMAGES,
    camera=EXAMPLE / "camera.yaml",
    board=BOARD,
):
    return [
        "calibrate",
        "handeye",
        "--mode",
        "eye-to-hand",
        "--poses",
        poses,
        "--images",
        *images,
        "--camera",
        camera,
        "--board",
        board,
        "--out",
        tmp_path / "out.yaml",
    ]


def degenerate_poses(tmp_path: Path) -> Path:
    poses = {}
    for i, image in enumerate(IMAGES):  # all about the z axis only
        a = np.radians(3 * i) / 2
        poses[image.name] = {
            "x": 0.4,
            "y": 0.01 * i,
            "z": 0.3,
            "qx": 0.0,
            "qy": 0.0,
            "qz": float(np.sin(a)),
            "qw": float(np.cos(a)),
        }
    return write(tmp_path, "poses.json", json.dumps({"poses": poses}))


def mm_poses(tmp_path: Path) -> Path:
    doc = json.loads((EXAMPLE / "poses.json").read_text())
    for pose in doc["poses"].values():
        pose["x"] *= 1000
    return write(tmp_path, "poses.json", json.dumps(doc))


CASES = {
    "unreadable image": (
        lambda p: [
            "calibrate",
            "intrinsics",
            p / "missing.png",
            "--board",
            BOARD,
            "--out",
            p / "out.yaml",
        ],
        "cannot read image",
    ),
    "not an image": (
        lambda p: [
            "calibrate",
            "intrinsics",
            write(p, "a.png", "text"),
            "--board",
            BOARD,
            "--out",
            p / "out.yaml",
        ],
        "not an image file",
    ),
    "no board found": (
        lambda p: [
            "calibrate",
            "intrinsics",
            EXAMPLE / "box.png",
            "--board",
            BOARD,
            "--out",
            p / "out.yaml",
        ],
        "board found in 0 of 1 images",
    ),
    "malformed board yaml": (
        lambda p: [
            "calibrate",
            "intrinsics",
            *IMAGES,
            "--board",
            write(p, "b.yaml", "squares: [7, 5\n"),
            "--out",
            p / "out.yaml",
        ],
        "not valid YAML",
    ),
    "fewer images than poses": (
        lambda p: handeye_args(p, images=IMAGES[:-1]),
        "poses without an image: pose_14.png",
    ),
    "malformed camera yaml": (
        lambda p: handeye_args(p, camera=write(p, "c.yaml", "image_width: 640\n")),
        "lacks the key 'image_height'",
    ),
    "malformed poses json": (
        lambda p: handeye_args(p, poses=write(p, "p.json", '{"poses": ')),
        "not valid JSON",
    ),
    "poses in millimetres": (lambda p: handeye_args(p, poses=mm_poses(p)), "metres expected"),
    "degenerate motion": (
        lambda p: handeye_args(p, poses=degenerate_poses(p)),
        "degenerate robot motion",
    ),
    "bad mode": (
        lambda p: [a if a != "eye-to-hand" else "eye-on-base" for a in handeye_args(p)],
        "--mode must be one of",
    ),
    "malformed hand-eye yaml": (
        lambda p: [
            "locate",
            EXAMPLE / "box.png",
            "--camera",
            EXAMPLE / "camera.yaml",
            "--handeye",
            write(p, "h.yaml", "transformation: [1, 2]\n"),
            *MARKER,
        ],
        "lacks the key 'parameters'",
    ),
    "marker not found": (
        lambda p: ["locate", EXAMPLE / "box.png", *CAL, "--marker-id", 3, "--marker-m", 0.07],
        "marker 3 (DICT_4X4_50) not found",
    ),
    "marker size in mm": (
        lambda p: ["locate", EXAMPLE / "box.png", *CAL, "--marker-id", 7, "--marker-m", 70],
        "in metres",
    ),
    "select without a pose": (lambda p: ["select", p / "traj.mcap"], "give either --object-pose"),
    "select bad pose": (
        lambda p: ["select", p / "traj.mcap", "--object-pose", "1,2"],
        "3 comma-separated",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_one_line_exit_2(tmp_path, case):
    make_args, message = CASES[case]
    result = invoke(*make_args(tmp_path))
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert_one_line_error(result.stderr)
    assert message in result.stderr
    assert result.stdout == ""
    assert not (tmp_path / "out.yaml").exists()


def test_eye_in_hand_locate_needs_the_gripper_pose(tmp_path):
    doc = (EXAMPLE / "handeye.yaml").read_text().replace("eye_on_hand: false", "eye_on_hand: true")
    result = invoke(
        "locate",
        EXAMPLE / "box.png",
        "--camera",
        EXAMPLE / "camera.yaml",
        "--handeye",
        write(tmp_path, "h.yaml", doc),
        *MARKER,
    )
    assert result.exit_code == 2 and "--gripper-pose" in result.stderr


def test_eye_in_hand_locate_composes_the_gripper_pose(tmp_path):
    """Same camera pose given as T_gripper_cam plus --gripper-pose: same box pose."""
    import yaml

    from privreal.calib.geometry import invert, make_T
    from privreal.calib.handeye_files import pose_dict

    T_base_cam = read_handeye(EXAMPLE / "handeye.yaml").T
    T_base_gripper = make_T([0.3, -2.9, 0.2], [0.45, 0.1, 0.5])
    doc = yaml.safe_load((EXAMPLE / "handeye.yaml").read_text())
    doc["parameters"]["eye_on_hand"] = True
    doc["transformation"] = pose_dict(invert(T_base_gripper) @ T_base_cam)
    handeye = write(tmp_path, "h.yaml", yaml.safe_dump(doc))
    gripper = ",".join(f"{v:.12f}" for v in pose_dict(T_base_gripper).values())
    moving = invoke(
        "locate",
        EXAMPLE / "box.png",
        "--camera",
        EXAMPLE / "camera.yaml",
        "--handeye",
        handeye,
        *MARKER,
        "--gripper-pose",
        gripper,
        "--json",
    )
    fixed = invoke("locate", EXAMPLE / "box.png", *CAL, *MARKER, "--json")
    assert moving.exit_code == 0, moving.stderr
    a, b = json.loads(moving.stdout), json.loads(fixed.stdout)
    assert np.allclose([a["x"], a["y"], a["yaw"]], [b["x"], b["y"], b["yaw"]], atol=1e-6)


def test_handeye_residual_check_fails_without_writing(tmp_path):
    result = invoke(*handeye_args(tmp_path), "--max-residual-px", 0.01)
    assert result.exit_code == 1
    assert_one_line_error(result.stderr)
    assert "reprojection RMS" in result.stderr and not (tmp_path / "out.yaml").exists()


def test_example_is_what_the_script_makes():
    """calibration/example/ is generated; its README names the script."""
    readme = (EXAMPLE.parent / "README.md").read_text()
    assert "scripts/make_calibration_example.py" in readme
    assert (REPO_ROOT / "scripts/make_calibration_example.py").exists()
