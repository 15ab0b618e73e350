"""Hand-eye calibration from robot poses and ChArUco board images.

eye-in-hand: the camera rides on the gripper and the board is fixed in the cell; the result
is T_gripper_cam, with the board's pose T_base_board estimated alongside.
eye-to-hand: the camera is fixed and the board rides on the gripper; the result is
T_base_cam, with T_gripper_board estimated alongside.

Both are AX = XB problems: with A_i = T_base_gripper_i (eye-in-hand) or its inverse
(eye-to-hand), every view satisfies T_cam_board_i = inv(X) @ inv(A_i) @ Y for the unknown X
and the fixed Y. cv2.calibrateHandEye (Park) gives the first estimate; a least-squares fit of
X and Y to the reprojection error of all board corners in all views refines it.
"""

import dataclasses
from collections.abc import Mapping

import cv2
import numpy as np
from scipy.optimize import least_squares

from privreal.calib.board import BoardSpec, detect_board, detector
from privreal.calib.camera import Camera
from privreal.calib.geometry import angle_deg, invert, make_T, rotvec
from privreal.errors import BadInput

MODES = ("eye-to-hand", "eye-in-hand")
MIN_VIEWS = 3  # AX = XB needs two motions about non-parallel axes


@dataclasses.dataclass
class View:
    """One usable image: T_base_gripper (4, 4) from the robot, the board corners it shows
    (obj (N, 3) m in the board frame, img (N, 2) px) and their PnP pose T_cam_board (4, 4)."""

    T_base_gripper: np.ndarray
    obj: np.ndarray
    img: np.ndarray
    T_cam_board: np.ndarray


@dataclasses.dataclass
class HandEyeResult:
    """mode: one of MODES. T: T_base_cam (eye-to-hand) or T_gripper_cam (eye-in-hand), (4, 4).
    T_fixed: T_gripper_board (eye-to-hand) or T_base_board (eye-in-hand), (4, 4).
    reprojection_rms_px: corners reprojected through the result, px. fixed_rms_mm/deg: spread
    of the per-view estimates of T_fixed around it. rotation_deg: largest rotation of the
    robot's motions about their first and second principal axes."""

    mode: str
    T: np.ndarray
    T_fixed: np.ndarray
    used: list[str]
    rejected: dict[str, str]
    reprojection_rms_px: float
    fixed_rms_mm: float
    fixed_rms_deg: float
    rotation_deg: tuple[float, float]

    def residual(self) -> dict:
        return {
            "reprojection_rms_px": self.reprojection_rms_px,
            "fixed_frame_rms_mm": self.fixed_rms_mm,
            "fixed_frame_rms_deg": self.fixed_rms_deg,
        }


def collect_views(
    images: Mapping[str, np.ndarray],
    poses: Mapping[str, np.ndarray],
    camera: Camera,
    spec: BoardSpec,
) -> tuple[dict[str, View], dict[str, str]]:
    """Pair images and robot poses by name and estimate each board pose by PnP.

    images: name -> (H, W) uint8; poses: name -> T_base_gripper (4, 4). The two must hold the
    same names (BadInput otherwise). Returns (name -> View, name -> why it was left out).
    """
    missing_pose = sorted(set(images) - set(poses))
    missing_image = sorted(set(poses) - set(images))
    if missing_pose or missing_image:
        raise BadInput(
            f"{len(images)} images but {len(poses)} poses; images without a pose: "
            f"{', '.join(missing_pose) or 'none'}; poses without an image: "
            f"{', '.join(missing_image) or 'none'}"
        )
    charuco = detector(spec)
    views, rejected = {}, {}
    for name, image in images.items():
        if image.shape[::-1] != camera.size:
            raise BadInput(
                f"image {name} is {image.shape[1]}x{image.shape[0]} but the camera "
                f"was calibrated at {camera.width}x{camera.height}"
            )
        found = detect_board(image, spec, charuco)
        if found is None:
            rejected[name] = "board not found"
            continue
        obj, img = found
        _, rvecs, tvecs, _ = cv2.solvePnPGeneric(
            obj, img, camera.K, camera.dist, flags=cv2.SOLVEPNP_IPPE
        )
        r, t = cv2.solvePnPRefineLM(obj, img, camera.K, camera.dist, rvecs[0], tvecs[0])
        views[name] = View(poses[name], obj, img, make_T(r.ravel(), t.ravel()))
    return views, rejected


def motion_rotation_deg(T_base_gripper: list[np.ndarray]) -> tuple[float, float]:
    """How much the gripper turns about its two main axes of rotation, deg.

    The rotation vectors of all pairwise motions are stacked; along their first and second
    principal directions, the largest component is returned.
    """
    motions = [
        rotvec(invert(Ti) @ Tj)
        for i, Ti in enumerate(T_base_gripper)
        for Tj in T_base_gripper[i + 1 :]
    ]
    V = np.array(motions)
    _, _, axes = np.linalg.svd(V, full_matrices=False)
    extent = np.degrees(np.max(np.abs(V @ axes[:2].T), axis=0))
    return float(extent[0]), float(extent[1])


def check_motion(T_base_gripper: list[np.ndarray], min_rotation_deg: float) -> tuple[float, float]:
    """Refuse (BadInput) pose sets that leave the hand-eye transform undetermined."""
    if len(T_base_gripper) < MIN_VIEWS:
        raise BadInput(
            f"{len(T_base_gripper)} usable views, need at least {MIN_VIEWS} "
            "(15 or more with varied orientations is recommended)"
        )
    first, second = motion_rotation_deg(T_base_gripper)
    if second < min_rotation_deg:
        raise BadInput(
            f"degenerate robot motion: the gripper turns {first:.1f} deg about one axis but only "
            f"{second:.1f} deg about any other (need >= {min_rotation_deg:g} deg about two axes); "
            "record more poses that tilt the gripper about a second axis"
        )
    return first, second


def calibrate_handeye(
    views: Mapping[str, View],
    camera: Camera,
    mode: str,
    rejected: Mapping[str, str] | None = None,
    min_rotation_deg: float = 20.0,
) -> HandEyeResult:
    """Solve for the camera's pose (see the module docstring) from the usable views."""
    if mode not in MODES:
        raise BadInput(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    names = list(views)
    rotation = check_motion([views[n].T_base_gripper for n in names], min_rotation_deg)
    A = [_robot_side(views[n].T_base_gripper, mode) for n in names]
    B = [views[n].T_cam_board for n in names]
    R_x, t_x = cv2.calibrateHandEye(
        [a[:3, :3] for a in A],
        [a[:3, 3] for a in A],
        [b[:3, :3] for b in B],
        [b[:3, 3] for b in B],
        method=cv2.CALIB_HAND_EYE_PARK,
    )
    X0 = make_T(R_x, t_x.ravel())
    Y0 = _mean_transform([a @ X0 @ b for a, b in zip(A, B, strict=True)])
    X, Y, rms_px = _refine(X0, Y0, A, [views[n] for n in names], camera)
    Y_views = [a @ X @ b for a, b in zip(A, B, strict=True)]
    fixed_mm = 1e3 * np.sqrt(np.mean([np.sum((Yi[:3, 3] - Y[:3, 3]) ** 2) for Yi in Y_views]))
    fixed_deg = np.sqrt(np.mean([angle_deg(Y, Yi) ** 2 for Yi in Y_views]))
    return HandEyeResult(
        mode,
        X,
        Y,
        names,
        dict(rejected or {}),
        rms_px,
        float(fixed_mm),
        float(fixed_deg),
        rotation,
    )


def _robot_side(T_base_gripper: np.ndarray, mode: str) -> np.ndarray:
    return T_base_gripper if mode == "eye-in-hand" else invert(T_base_gripper)


def _mean_transform(Ts: list[np.ndarray]) -> np.ndarray:
    """Chordal mean of rotations (projected back onto SO(3)) and mean translation."""
    U, _, Vt = np.linalg.svd(np.sum([T[:3, :3] for T in Ts], axis=0))
    R = U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt
    return make_T(R, np.mean([T[:3, 3] for T in Ts], axis=0))


def _refine(X0, Y0, A, views: list[View], camera: Camera):
    """Least-squares X, Y on the corners' reprojection error; returns (X, Y, RMS px).

    Parametrised as small corrections X = X0 @ exp(dx), Y = Y0 @ exp(dy), 6 numbers each.
    """

    def unpack(p):
        return X0 @ make_T(p[:3], p[3:6]), Y0 @ make_T(p[6:9], p[9:12])

    def residuals(p):
        X, Y = unpack(p)
        X_inv = invert(X)
        out = []
        for a, view in zip(A, views, strict=True):
            T = X_inv @ invert(a) @ Y
            proj, _ = cv2.projectPoints(view.obj, T[:3, :3], T[:3, 3], camera.K, camera.dist)
            out.append((proj.reshape(-1, 2) - view.img).ravel())
        return np.concatenate(out)

    fit = least_squares(residuals, np.zeros(12), loss="huber", f_scale=1.0, x_scale="jac")
    X, Y = unpack(fit.x)
    return X, Y, float(np.sqrt(2 * np.mean(residuals(fit.x) ** 2)))
