"""The hand-eye files: robot poses in (poses.json) and the result out (easy_handeye YAML).

poses.json holds the robot's base -> gripper pose for each image, keyed by the image's file
name, so a failed board detection can never shift the pairing:
    {"base_frame": "panda_link0", "gripper_frame": "panda_hand",
     "poses": {"pose_00.png": {"x": 0.41, "y": -0.02, "z": 0.33,
                               "qx": 0.0, "qy": 1.0, "qz": 0.0, "qw": 0.0}, ...}}
Translations in m; quaternions in (qx, qy, qz, qw) order, as in ROS and easy_handeye.

handeye.yaml is easy_handeye's format: `parameters` (eye_on_hand, frames) and
`transformation` {x, y, z, qx, qy, qz, qw}: for eye-on-base the camera's pose in the robot
base frame (T_base_cam), for eye-on-hand its pose in the gripper frame (T_gripper_cam).
privreal adds a `privreal` block (mode, residual, views) that easy_handeye ignores.
"""

import dataclasses
import json
from pathlib import Path

import numpy as np

from privreal.calib.files import read_json_mapping, read_yaml_mapping, require, write_yaml
from privreal.calib.geometry import from_xyz_quat, to_xyz_quat
from privreal.calib.handeye import HandEyeResult
from privreal.errors import BadInput
from privreal.io.atomic import write_text_atomic

POSE_KEYS = ("x", "y", "z", "qx", "qy", "qz", "qw")
MAX_REACH_M = 3.0  # a Franka reaches 0.855 m: larger translations are millimetres by mistake


@dataclasses.dataclass
class Frames:
    """TF frame names written into handeye.yaml."""

    base: str = "panda_link0"
    gripper: str = "panda_hand"
    camera: str = "camera_color_optical_frame"
    board: str = "charuco_board"


@dataclasses.dataclass
class HandEye:
    """A stored hand-eye result. eye_on_hand: True for eye-in-hand. T: T_gripper_cam when
    eye_on_hand, else T_base_cam, (4, 4)."""

    eye_on_hand: bool
    T: np.ndarray
    frames: Frames


def read_pose(entry, what: str) -> np.ndarray:
    """T (4, 4) from a mapping {x, y, z, qx, qy, qz, qw} (m, unit quaternion)."""
    if not isinstance(entry, dict):
        raise BadInput(f"{what} must be a mapping with keys {', '.join(POSE_KEYS)}")
    values = [require(entry, k, (int, float), what) for k in POSE_KEYS]
    xyz, quat = np.array(values[:3], float), np.array(values[3:], float)
    if not np.all(np.isfinite(values)):
        raise BadInput(f"{what} holds non-finite numbers")
    if np.linalg.norm(xyz) > MAX_REACH_M:
        raise BadInput(f"{what}: translation {xyz.tolist()} is beyond reach; metres expected")
    if abs(np.linalg.norm(quat) - 1.0) > 1e-3:
        raise BadInput(f"{what}: quaternion (qx, qy, qz, qw) must have unit norm")
    return from_xyz_quat(xyz, quat)


def read_poses(path: Path) -> tuple[dict[str, np.ndarray], Frames]:
    """poses.json -> (image name -> T_base_gripper (4, 4), frames with base/gripper names)."""
    what = f"poses file {path}"
    data = read_json_mapping(path, "poses file")
    poses = require(data, "poses", dict, what)
    if not poses:
        raise BadInput(f"{what} holds no poses")
    frames = Frames(
        base=str(data.get("base_frame", Frames.base)),
        gripper=str(data.get("gripper_frame", Frames.gripper)),
    )
    return {name: read_pose(p, f"{what}: pose {name!r}") for name, p in poses.items()}, frames


def write_poses(path: Path, poses: dict[str, np.ndarray], frames: Frames) -> None:
    """Inverse of read_poses (used to write example data)."""
    entries = {name: pose_dict(T) for name, T in poses.items()}
    data = {"base_frame": frames.base, "gripper_frame": frames.gripper, "poses": entries}
    write_text_atomic(Path(path), json.dumps(data, indent=1) + "\n")


def pose_dict(T: np.ndarray) -> dict[str, float]:
    xyz, quat = to_xyz_quat(T)
    return dict(zip(POSE_KEYS, (float(v) for v in (*xyz, *quat)), strict=True))


def write_handeye(path: Path, result: HandEyeResult, frames: Frames) -> None:
    """Write `result` as easy_handeye YAML (see the module docstring)."""
    eye_on_hand = result.mode == "eye-in-hand"
    data = {
        "parameters": {
            "namespace": f"privreal_eye_on_{'hand' if eye_on_hand else 'base'}",
            "move_group_namespace": "/",
            "move_group": "panda_arm",
            "eye_on_hand": eye_on_hand,
            "robot_base_frame": frames.base,
            "robot_effector_frame": frames.gripper,
            "tracking_base_frame": frames.camera,
            "tracking_marker_frame": frames.board,
        },
        "transformation": pose_dict(result.T),
        "privreal": {
            "mode": result.mode,
            "residual": result.residual(),
            "rotation_spread_deg": list(result.rotation_deg),
            "images_used": result.used,
            "images_rejected": result.rejected,
            "T_fixed": pose_dict(result.T_fixed),
        },
    }
    write_yaml(path, data)


def read_handeye(path: Path) -> HandEye:
    """Read an easy_handeye YAML (written by privreal or by easy_handeye itself)."""
    what = f"hand-eye file {path}"
    data = read_yaml_mapping(path, "hand-eye file")
    params = require(data, "parameters", dict, what)
    eye_on_hand = require(params, "eye_on_hand", bool, what)
    T = read_pose(require(data, "transformation", dict, what), f"{what}: transformation")
    frames = Frames(
        base=str(params.get("robot_base_frame", Frames.base)),
        gripper=str(params.get("robot_effector_frame", Frames.gripper)),
        camera=str(params.get("tracking_base_frame", Frames.camera)),
        board=str(params.get("tracking_marker_frame", Frames.board)),
    )
    return HandEye(eye_on_hand, T, frames)
