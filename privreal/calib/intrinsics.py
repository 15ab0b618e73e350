"""Camera intrinsics from ChArUco board images (cv2.calibrateCamera on matched corners)."""

import dataclasses
from collections.abc import Mapping

import cv2
import numpy as np

from privreal.calib.board import BoardSpec, detect_board, detector
from privreal.calib.camera import Camera
from privreal.errors import BadInput

MIN_VIEWS = 4  # fewer usable views leave focal length and distortion poorly constrained


@dataclasses.dataclass
class IntrinsicsResult:
    """camera: the calibrated model. rms_px: RMS reprojection error over all corners, px.
    used: names of the images that contributed; rejected: name -> why it was left out.
    per_view_rms_px: name -> that view's RMS reprojection error, px."""

    camera: Camera
    rms_px: float
    used: list[str]
    rejected: dict[str, str]
    per_view_rms_px: dict[str, float]

    def summary(self) -> dict:
        K, d = self.camera.K, self.camera.dist
        return {
            "fx": K[0, 0],
            "fy": K[1, 1],
            "cx": K[0, 2],
            "cy": K[1, 2],
            "dist": d.tolist(),
            "width": self.camera.width,
            "height": self.camera.height,
            "rms_px": self.rms_px,
            "images_used": len(self.used),
            "images_rejected": self.rejected,
        }


def calibrate_intrinsics(images: Mapping[str, np.ndarray], spec: BoardSpec) -> IntrinsicsResult:
    """Calibrate from `images` (name -> (H, W) uint8, all the same size) of the board `spec`.

    Views where the board is not found are left out (listed in `rejected`); fewer than
    MIN_VIEWS usable views raise BadInput.
    """
    sizes = {img.shape[::-1] for img in images.values()}
    if len(sizes) != 1:
        raise BadInput(f"all calibration images must have one size, got {sorted(sizes)}")
    (size,) = sizes
    charuco = detector(spec)
    obj_points, img_points, used, rejected = [], [], [], {}
    for name, image in images.items():
        found = detect_board(image, spec, charuco)
        if found is None:
            rejected[name] = "board not found"
            continue
        obj_points.append(found[0].astype(np.float32))
        img_points.append(found[1].astype(np.float32))
        used.append(name)
    if len(used) < MIN_VIEWS:
        raise BadInput(
            f"board found in {len(used)} of {len(images)} images, need {MIN_VIEWS}; check the "
            "board file (squares, dictionary, legacy_pattern) against the printed board"
        )
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(obj_points, img_points, size, None, None)
    per_view = {}
    for name, obj, img, r, t in zip(used, obj_points, img_points, rvecs, tvecs, strict=True):
        proj, _ = cv2.projectPoints(obj, r, t, K, dist)
        per_view[name] = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img) ** 2, 1))))
    camera = Camera(K, dist.reshape(-1), size[0], size[1])
    return IntrinsicsResult(camera, float(rms), used, rejected, per_view)
