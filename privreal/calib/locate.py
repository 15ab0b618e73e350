"""The box's pose on the table from one ArUco marker on its top face.

Single-marker PnP is poor in depth (millimetres at 1 m, with occasional flips), but the box
stands on a table of known height: the marker lies in the plane z = plane_z of the robot
base frame, where plane_z = table_z + the marker's height above the table (the box height).
The rays through the marker's four corners are intersected with that plane; the box's (x, y)
is the mean of those points and its yaw the direction of the marker's x axis (its top-left
to top-right edge as printed), which must be aligned with the box's x axis.
PnP (IPPE_SQUARE) is still run, as a check that the plane and sizes are consistent.
"""

import dataclasses

import cv2
import numpy as np

from privreal.calib.board import aruco_dictionary
from privreal.calib.camera import Camera
from privreal.errors import BadInput, CheckFailed

SIDE_TOLERANCE = 0.05  # relative; a larger mismatch means a wrong plane height or marker size
PNP_GAP_WARN_M = 0.02
TILT_WARN_DEG = 10.0


@dataclasses.dataclass
class BoxPose:
    """x, y: marker centre in the base frame, m; yaw: marker x axis about base z, rad, in
    (-pi, pi]. corners_base: (4, 3) marker corners on the plane, m. marker_side_m: their mean
    side length. pnp_gap_m: distance between the PnP and the plane estimates of the centre.
    tilt_deg: angle between the PnP marker normal and base z. warnings: inconsistencies."""

    x: float
    y: float
    yaw: float
    corners_base: np.ndarray
    marker_side_m: float
    pnp_gap_m: float
    tilt_deg: float
    warnings: list[str]

    def summary(self) -> dict:
        return {
            "x": self.x,
            "y": self.y,
            "yaw": self.yaw,
            "yaw_deg": float(np.degrees(self.yaw)),
            "marker_side_m": self.marker_side_m,
            "pnp_gap_m": self.pnp_gap_m,
            "tilt_deg": self.tilt_deg,
            "warnings": self.warnings,
        }


def detect_marker(image: np.ndarray, marker_id: int, dictionary: str) -> np.ndarray:
    """Corners (4, 2) px of marker `marker_id` in `image` (H, W) uint8, in ArUco order
    (top-left, top-right, bottom-right, bottom-left as printed), sub-pixel refined."""
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(aruco_dictionary(dictionary), params)
    corners, ids, _ = detector.detectMarkers(image)
    found = (
        []
        if ids is None
        else [c for c, i in zip(corners, ids.ravel(), strict=True) if i == marker_id]
    )
    if not found:
        seen = sorted(set(ids.ravel().tolist())) if ids is not None else []
        raise BadInput(
            f"marker {marker_id} ({dictionary}) not found in the image; markers seen: "
            f"{seen or 'none'}"
        )
    if len(found) > 1:
        raise BadInput(f"marker {marker_id} appears {len(found)} times; it must be unique")
    return found[0].reshape(4, 2).astype(np.float64)


def locate_on_plane(
    corners_px: np.ndarray,
    camera: Camera,
    T_base_cam: np.ndarray,
    marker_m: float,
    plane_z: float,
) -> BoxPose:
    """Box pose from the marker's corners (4, 2) px, the camera pose T_base_cam (4, 4), the
    printed marker side marker_m (m) and the marker plane's height plane_z (m, base frame)."""
    rays_cam = cv2.undistortPoints(corners_px.reshape(-1, 1, 2), camera.K, camera.dist)
    rays_cam = np.hstack([rays_cam.reshape(-1, 2), np.ones((4, 1))])
    rays = rays_cam @ T_base_cam[:3, :3].T
    origin = T_base_cam[:3, 3]
    depth = (plane_z - origin[2]) / rays[:, 2]
    if np.any(~np.isfinite(depth)) or np.any(depth <= 0):
        raise CheckFailed(
            f"the plane z = {plane_z:.3f} m is not in front of the camera; check "
            "--table-z, --marker-height-m and the hand-eye file"
        )
    corners = origin + depth[:, None] * rays
    centre = corners.mean(axis=0)
    x_axis = (corners[1] - corners[0]) + (corners[2] - corners[3])
    yaw = float(np.arctan2(x_axis[1], x_axis[0]))
    side = float(np.mean(np.linalg.norm(corners - np.roll(corners, -1, axis=0), axis=1)))
    gap, tilt = _pnp_check(corners_px, camera, T_base_cam, marker_m, centre)
    warnings = []
    if abs(side / marker_m - 1) > SIDE_TOLERANCE:
        warnings.append(
            f"the marker measures {1e3 * side:.1f} mm on the plane but "
            f"{1e3 * marker_m:.1f} mm was given: check --marker-m and the plane height"
        )
    if gap > PNP_GAP_WARN_M or tilt > TILT_WARN_DEG:
        warnings.append(
            f"PnP disagrees with the table plane ({1e3 * gap:.0f} mm, tilt "
            f"{tilt:.1f} deg): is the box flat on the table, the hand-eye current?"
        )
    return BoxPose(float(centre[0]), float(centre[1]), yaw, corners, side, gap, tilt, warnings)


def _pnp_check(corners_px, camera, T_base_cam, marker_m, centre) -> tuple[float, float]:
    """(distance PnP centre to plane centre, m; tilt of the PnP normal from base z, deg)."""
    h = marker_m / 2
    obj = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)
    ok, r, t = cv2.solvePnP(obj, corners_px, camera.K, camera.dist, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        return float("inf"), 180.0
    R_base_marker = T_base_cam[:3, :3] @ cv2.Rodrigues(r)[0]
    pnp_centre = T_base_cam[:3, :3] @ t.ravel() + T_base_cam[:3, 3]
    tilt = np.degrees(np.arccos(np.clip(R_base_marker[2, 2], -1.0, 1.0)))
    return float(np.linalg.norm(pnp_centre - centre)), float(tilt)
