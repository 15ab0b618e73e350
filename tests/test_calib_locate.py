"""Box localisation from a rendered marker on the box's top face, seen by the tripod camera."""

import numpy as np
import pytest

from privreal.calib import synthetic
from privreal.calib.locate import detect_marker, locate_on_plane
from privreal.errors import BadInput, CheckFailed

CAMERA = synthetic.example_camera()
T_BASE_CAM = synthetic.tripod_camera_pose()
MARKER_M = 0.07
TOP_Z = 0.06  # table at z = 0, box 6 cm high


@pytest.fixture(scope="module")
def renderer():
    return synthetic.Renderer(CAMERA)


def wrap(angle: float) -> float:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def test_within_2mm_and_1deg_across_the_table(renderer):
    rng = np.random.default_rng(11)
    for _ in range(8):
        pose = (rng.uniform(0.35, 0.7), rng.uniform(-0.25, 0.25), rng.uniform(-np.pi, np.pi))
        image = renderer.render(synthetic.table_scene(T_BASE_CAM, pose, rng), rng)
        corners = detect_marker(image, 7, "DICT_4X4_50")
        box = locate_on_plane(corners, CAMERA, T_BASE_CAM, MARKER_M, TOP_Z)
        assert np.hypot(box.x - pose[0], box.y - pose[1]) < 2e-3
        assert abs(np.degrees(wrap(box.yaw - pose[2]))) < 1.0
        assert box.warnings == []
        assert box.pnp_gap_m < 0.02 and box.tilt_deg < 5


def test_wrong_plane_height_is_flagged(renderer):
    rng = np.random.default_rng(2)
    image = renderer.render(synthetic.table_scene(T_BASE_CAM, (0.5, 0.0, 0.4), rng), rng)
    corners = detect_marker(image, 7, "DICT_4X4_50")
    box = locate_on_plane(corners, CAMERA, T_BASE_CAM, MARKER_M, plane_z=-0.1)
    assert any("check --marker-m and the plane height" in w for w in box.warnings)


def test_plane_behind_camera_fails(renderer):
    rng = np.random.default_rng(3)
    image = renderer.render(synthetic.table_scene(T_BASE_CAM, (0.5, 0.0, 0.4), rng), rng)
    corners = detect_marker(image, 7, "DICT_4X4_50")
    with pytest.raises(CheckFailed, match="not in front of the camera"):
        locate_on_plane(corners, CAMERA, T_BASE_CAM, MARKER_M, plane_z=2.0)


def test_missing_marker_names_what_was_seen(renderer):
    rng = np.random.default_rng(4)
    image = renderer.render(synthetic.table_scene(T_BASE_CAM, (0.5, 0.0, 0.4), rng), rng)
    with pytest.raises(BadInput, match=r"marker 3 \(DICT_4X4_50\) not found.*seen: \[7\]"):
        detect_marker(image, 3, "DICT_4X4_50")
