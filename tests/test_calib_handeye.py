"""Hand-eye calibration on rendered board views with noisy robot poses, both mountings."""

import functools

import numpy as np
import pytest

from privreal.calib import synthetic
from privreal.calib.board import BoardSpec
from privreal.calib.geometry import angle_deg, make_T
from privreal.calib.handeye import calibrate_handeye, check_motion, collect_views
from privreal.errors import BadInput

SPEC = BoardSpec((7, 5), 0.035, 0.026, "DICT_5X5_100")
CAMERA = synthetic.example_camera()


def session(mode: str, seed: int):
    """(scene, image name -> image, image name -> T_base_gripper), fresh dicts per call."""
    scene, images, poses = _rendered_session(mode, seed)
    return scene, dict(images), dict(poses)


@functools.cache
def _rendered_session(mode: str, seed: int):
    rng = np.random.default_rng(seed)
    scene = synthetic.handeye_scene(mode, SPEC, rng, views=15)
    renderer = synthetic.Renderer(CAMERA)
    names = [f"pose_{i:02d}.png" for i in range(15)]
    images = {
        n: renderer.render([synthetic.board_plane(SPEC, T)], rng)
        for n, T in zip(names, scene.T_cam_board, strict=True)
    }
    return scene, images, dict(zip(names, scene.T_base_gripper, strict=True))


@pytest.mark.parametrize("mode", ["eye-to-hand", "eye-in-hand"])
@pytest.mark.parametrize("seed", [0, 1])
def test_within_1mm_and_0p1deg_from_15_noisy_poses(mode, seed):
    scene, images, poses = session(mode, seed)
    views, rejected = collect_views(images, poses, CAMERA, SPEC)
    result = calibrate_handeye(views, CAMERA, mode, rejected)
    assert len(result.used) == 15
    assert np.linalg.norm(result.T[:3, 3] - scene.T_true[:3, 3]) < 1e-3
    assert angle_deg(result.T, scene.T_true) < 0.1
    assert np.linalg.norm(result.T_fixed[:3, 3] - scene.T_fixed[:3, 3]) < 2e-3
    assert result.reprojection_rms_px < 0.5
    assert result.fixed_rms_mm < 1.0 and result.fixed_rms_deg < 0.2


def test_failed_detection_drops_that_pair_only():
    """Pairing by name: a blank image loses its own pose, the others stay matched."""
    scene, images, poses = session("eye-to-hand", 0)
    images["pose_03.png"] = np.full((480, 640), 90, np.uint8)
    views, rejected = collect_views(images, poses, CAMERA, SPEC)
    assert rejected == {"pose_03.png": "board not found"}
    result = calibrate_handeye(views, CAMERA, "eye-to-hand", rejected)
    assert np.linalg.norm(result.T[:3, 3] - scene.T_true[:3, 3]) < 1e-3


def test_unpaired_names_are_bad_input():
    _, images, poses = session("eye-to-hand", 0)
    del poses["pose_05.png"]
    with pytest.raises(BadInput, match="images without a pose: pose_05.png"):
        collect_views(images, poses, CAMERA, SPEC)


def poses_turning_about(axes: list[np.ndarray], angles_deg: np.ndarray) -> list[np.ndarray]:
    rng = np.random.default_rng(3)
    out = []
    for axis, angle in zip(axes, angles_deg, strict=True):
        out.append(make_T(np.radians(angle) * axis, rng.uniform(-0.2, 0.2, 3) + [0.5, 0, 0.4]))
    return out


def test_rotation_about_one_axis_is_refused():
    z = np.array([0.0, 0.0, 1.0])
    poses = poses_turning_about([z] * 10, np.linspace(-40, 40, 10))
    with pytest.raises(BadInput, match="degenerate robot motion.*about two axes"):
        check_motion(poses, 20.0)


def test_small_rotations_are_refused():
    rng = np.random.default_rng(4)
    axes = [v / np.linalg.norm(v) for v in rng.normal(size=(10, 3))]
    poses = poses_turning_about(axes, rng.uniform(-4, 4, 10))
    with pytest.raises(BadInput, match="degenerate"):
        check_motion(poses, 20.0)


def test_rotation_about_two_axes_is_accepted():
    x, y = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    poses = poses_turning_about([x, y] * 4, np.array([-30, -30, -10, -10, 10, 10, 30, 30]))
    first, second = check_motion(poses, 20.0)
    assert first > 40 and second > 40


def test_too_few_views_are_refused():
    with pytest.raises(BadInput, match="need at least 3"):
        check_motion([np.eye(4), np.eye(4)], 20.0)
