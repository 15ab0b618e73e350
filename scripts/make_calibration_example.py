"""Regenerate calibration/example/: a synthetic eye-to-hand session with known ground truth.

Renders 15 views of the ChArUco board of calibration/charuco_7x5.yaml held by the gripper in
front of a tripod camera (calibration/example/images/, with the matching robot poses in
poses.json), and one image of the box on the table (box.png). truth.json records what the
images were made from. Then runs the same calibration code as the CLI to write camera.yaml
and handeye.yaml, and prints each result's error against the truth.

    python scripts/make_calibration_example.py
"""

import argparse
import json

import cv2
import numpy as np

from privreal.calib import synthetic
from privreal.calib.board import load_board
from privreal.calib.camera import write_camera
from privreal.calib.geometry import angle_deg
from privreal.calib.handeye import calibrate_handeye, collect_views
from privreal.calib.handeye_files import Frames, pose_dict, write_handeye, write_poses
from privreal.calib.intrinsics import calibrate_intrinsics
from privreal.calib.locate import detect_marker, locate_on_plane
from privreal.io.atomic import write_bytes_atomic, write_text_atomic
from privreal.paths import CALIBRATION_DIR

OUT = CALIBRATION_DIR / "example"
BOX_POSE = (0.52, -0.06, 0.35)  # x, y, yaw of the box in the base frame, m, m, rad
BOX_SIZE_M = (0.15, 0.10, 0.06)
MARKER = {"marker_id": 7, "dictionary": "DICT_4X4_50", "marker_m": 0.07}


def write_png(path, image) -> None:
    ok, data = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    write_bytes_atomic(path, data.tobytes())


def main() -> None:
    rng = np.random.default_rng(2024)
    spec = load_board(CALIBRATION_DIR / "charuco_7x5.yaml")
    camera = synthetic.example_camera()
    renderer = synthetic.Renderer(camera)
    scene = synthetic.handeye_scene("eye-to-hand", spec, rng, views=15)
    names = [f"pose_{i:02d}.png" for i in range(len(scene.T_cam_board))]
    images = {}
    for name, T_cam_board in zip(names, scene.T_cam_board, strict=True):
        images[name] = renderer.render([synthetic.board_plane(spec, T_cam_board)], rng)
        write_png(OUT / "images" / name, images[name])
    poses = dict(zip(names, scene.T_base_gripper, strict=True))
    write_poses(OUT / "poses.json", poses, Frames())
    planes = synthetic.table_scene(scene.T_true, BOX_POSE, rng, box_size_m=BOX_SIZE_M, **MARKER)
    box_image = renderer.render(planes, rng)
    write_png(OUT / "box.png", box_image)
    truth = {
        "camera": {
            "K": camera.K.tolist(),
            "dist": camera.dist.tolist(),
            "width": camera.width,
            "height": camera.height,
        },
        "T_base_cam": pose_dict(scene.T_true),
        "T_gripper_board": pose_dict(scene.T_fixed),
        "box_pose_xyyaw": list(BOX_POSE),
        "box_size_m": list(BOX_SIZE_M),
        "table_z_m": 0.0,
        **MARKER,
    }
    write_text_atomic(OUT / "truth.json", json.dumps(truth, indent=1) + "\n")

    intr = calibrate_intrinsics(images, spec)
    write_camera(
        OUT / "camera.yaml", intr.camera, {"rms_px": intr.rms_px, "images_used": len(intr.used)}
    )
    fx_err = 100 * abs(intr.camera.K[0, 0] / camera.K[0, 0] - 1)
    print(f"intrinsics: fx error {fx_err:.3f} %, RMS {intr.rms_px:.3f} px")
    views, rejected = collect_views(images, poses, intr.camera, spec)
    he = calibrate_handeye(views, intr.camera, "eye-to-hand", rejected)
    write_handeye(OUT / "handeye.yaml", he, Frames())
    err_mm = 1e3 * np.linalg.norm(he.T[:3, 3] - scene.T_true[:3, 3])
    print(f"hand-eye: {err_mm:.2f} mm, {angle_deg(he.T, scene.T_true):.3f} deg")
    corners = detect_marker(box_image, MARKER["marker_id"], MARKER["dictionary"])
    box = locate_on_plane(corners, intr.camera, he.T, MARKER["marker_m"], BOX_SIZE_M[2])
    dyaw = np.degrees((box.yaw - BOX_POSE[2] + np.pi) % (2 * np.pi) - np.pi)
    err_mm = 1e3 * np.hypot(box.x - BOX_POSE[0], box.y - BOX_POSE[1])
    print(f"locate: {err_mm:.2f} mm, {dyaw:+.3f} deg")


if __name__ == "__main__":
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    main()
