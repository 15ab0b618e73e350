"""The pinhole camera model with plumb-bob distortion, stored as a ROS camera_info YAML."""

import dataclasses
from pathlib import Path

import numpy as np

from privreal.calib.files import read_yaml_mapping, require, write_yaml
from privreal.errors import BadInput


@dataclasses.dataclass
class Camera:
    """K: (3, 3) camera matrix, px. dist: (5,) k1, k2, p1, p2, k3. width, height: image size, px."""

    K: np.ndarray
    dist: np.ndarray
    width: int
    height: int

    @property
    def size(self) -> tuple[int, int]:
        return self.width, self.height


def write_camera(path: Path, camera: Camera, extra: dict | None = None) -> None:
    """Write `camera` in the camera_calibration_parsers format ROS drivers load.

    `extra` (e.g. rms_px, images_used) is stored under the key 'privreal'.
    """
    P = np.hstack([camera.K, np.zeros((3, 1))])
    data = {
        "image_width": camera.width,
        "image_height": camera.height,
        "camera_name": "camera",
        "camera_matrix": _matrix(camera.K),
        "distortion_model": "plumb_bob",
        "distortion_coefficients": _matrix(camera.dist.reshape(1, -1)),
        "rectification_matrix": _matrix(np.eye(3)),
        "projection_matrix": _matrix(P),
    }
    if extra:
        data["privreal"] = extra
    write_yaml(path, data)


def read_camera(path: Path) -> Camera:
    """Read a camera_info YAML written by write_camera or by ROS camera_calibration."""
    what = f"camera file {path}"
    data = read_yaml_mapping(path, "camera file")
    width = require(data, "image_width", int, what)
    height = require(data, "image_height", int, what)
    K = _read_matrix(data, "camera_matrix", (3, 3), what)
    dist = _read_matrix(data, "distortion_coefficients", None, what).reshape(-1)
    model = data.get("distortion_model", "plumb_bob")
    if model != "plumb_bob" or dist.size not in (4, 5, 8):
        raise BadInput(f"{what}: only plumb_bob distortion with 4, 5 or 8 coefficients is read")
    if K[0, 0] <= 0 or K[1, 1] <= 0 or width <= 0 or height <= 0:
        raise BadInput(f"{what}: focal lengths and image size must be positive")
    return Camera(K, dist, width, height)


def _matrix(a: np.ndarray) -> dict:
    return {"rows": a.shape[0], "cols": a.shape[1], "data": [float(v) for v in a.ravel()]}


def _read_matrix(data: dict, key: str, shape: tuple[int, int] | None, what: str) -> np.ndarray:
    entry = require(data, key, dict, what)
    values = entry.get("data")
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    rows, cols = entry.get("rows"), entry.get("cols")
    sized = isinstance(rows, int) and isinstance(cols, int) and a.ndim == 1
    if not sized or a.size != rows * cols:
        raise BadInput(f"{what}: {key!r} needs rows, cols and rows*cols numbers in data")
    if shape is not None and (rows, cols) != shape:
        raise BadInput(f"{what}: {key!r} must be {shape[0]}x{shape[1]}")
    if not np.all(np.isfinite(a)):
        raise BadInput(f"{what}: {key!r} holds non-finite numbers")
    return a.reshape(rows, cols)
