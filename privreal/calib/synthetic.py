"""Render textured planes through a known camera, for tests with exact ground truth.

Rendering is by inverse mapping: every (supersampled) pixel is undistorted to a ray in the
camera frame, intersected with each plane, and the plane's texture is sampled there. Pixels
are then averaged back to the output size, which anti-aliases edges like a real sensor.
"""

import dataclasses

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from privreal.calib.board import BoardSpec, aruco_dictionary, render_board
from privreal.calib.camera import Camera
from privreal.calib.geometry import invert, make_T


@dataclasses.dataclass
class TexturedPlane:
    """A planar texture: T_cam_plane (4, 4) places the plane frame (texture x right, texture y
    down, z = x cross y) in the camera frame; texture (h, w) uint8 has `m_per_px` metres per
    texel and the plane origin at continuous texel coordinate `origin_px` (u, v)."""

    T_cam_plane: np.ndarray
    texture: np.ndarray
    m_per_px: float
    origin_px: tuple[float, float] = (0.0, 0.0)


class Renderer:
    """Renders images of one camera; the undistorted pixel rays are computed once."""

    def __init__(self, camera: Camera, supersample: int = 3):
        self.camera, self.supersample = camera, supersample
        s = supersample
        u, v = np.meshgrid(
            (np.arange(camera.width * s) + 0.5) / s - 0.5,
            (np.arange(camera.height * s) + 0.5) / s - 0.5,
        )
        self._shape = u.shape
        pixels = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12)
        rays = cv2.undistortPoints(pixels, camera.K, camera.dist, criteria=criteria)
        self._rays = np.hstack([rays.reshape(-1, 2), np.ones((u.size, 1))])  # (N, 3), z = 1

    def render(
        self,
        planes: list[TexturedPlane],
        rng: np.random.Generator,
        background: int = 90,
        noise_sigma: float = 2.0,
        blur_sigma: float = 0.5,
    ) -> np.ndarray:
        """Image (height, width) uint8 of `planes` (later ones occlude earlier ones), with
        Gaussian blur (px) and additive Gaussian noise (grey levels)."""
        image = np.full(len(self._rays), float(background))
        for plane in planes:
            self._paint(image, plane)
        image = cv2.resize(
            image.reshape(self._shape), self.camera.size, interpolation=cv2.INTER_AREA
        )
        if blur_sigma > 0:
            image = cv2.GaussianBlur(image, (0, 0), blur_sigma)
        image = image + rng.normal(0.0, noise_sigma, image.shape)
        return np.clip(np.round(image), 0, 255).astype(np.uint8)

    def _paint(self, image: np.ndarray, plane: TexturedPlane) -> None:
        T = plane.T_cam_plane
        H = np.column_stack([T[:3, 0], T[:3, 1], T[:3, 3]])  # plane (X, Y, 1) -> ray
        xyw = self._rays @ np.linalg.inv(H).T
        in_front = xyw[:, 2] > 0  # the ray meets the plane in front of the camera
        w_safe = np.where(in_front, xyw[:, 2], 1.0)
        map_x = plane.origin_px[0] + xyw[:, 0] / w_safe / plane.m_per_px - 0.5
        map_y = plane.origin_px[1] + xyw[:, 1] / w_safe / plane.m_per_px - 0.5
        h, w = plane.texture.shape
        inside = in_front & (map_x >= 0) & (map_x <= w - 1) & (map_y >= 0) & (map_y <= h - 1)
        sampled = cv2.remap(
            plane.texture.astype(np.float32),
            map_x.astype(np.float32).reshape(self._shape),
            map_y.astype(np.float32).reshape(self._shape),
            cv2.INTER_LINEAR,
        ).ravel()
        image[inside] = sampled[inside]


def board_plane(spec: BoardSpec, T_cam_board: np.ndarray, square_px: int = 60) -> TexturedPlane:
    """The ChArUco board of `spec` at pose T_cam_board, with a white border of one square."""
    texture = render_board(spec, square_px, margin_px=square_px)
    m_per_px = spec.square_m / square_px
    return TexturedPlane(T_cam_board, texture, m_per_px, (square_px, square_px))


def example_camera() -> Camera:
    """A 640x480 camera like a RealSense colour stream, with visible barrel distortion."""
    K = np.array([[612.0, 0.0, 323.5], [0.0, 610.5, 238.2], [0.0, 0.0, 1.0]])
    dist = np.array([-0.12, 0.06, 0.0008, -0.0005, 0.0])
    return Camera(K, dist, 640, 480)


def random_board_view(
    spec: BoardSpec,
    rng: np.random.Generator,
    distance_m: tuple[float, float] = (0.35, 0.55),
    tilt_deg: float = 35.0,
    off_axis_deg: float = 8.0,
) -> np.ndarray:
    """T_cam_board (4, 4): the board's centre ahead of the camera, facing it, randomly tilted
    about its x and y axes (up to tilt_deg), spun about z (up to 30 deg) and off-axis."""
    w, h = spec.size_m
    centre = make_T(np.eye(3), [w / 2, h / 2, 0.0])
    tilt = Rotation.from_euler(
        "xyz",
        [rng.uniform(-tilt_deg, tilt_deg), rng.uniform(-tilt_deg, tilt_deg), rng.uniform(-30, 30)],
        degrees=True,
    ).as_matrix()
    direction = Rotation.from_euler(
        "xy", rng.uniform(-off_axis_deg, off_axis_deg, 2), degrees=True
    ).apply([0.0, 0.0, 1.0])
    T_cam_centre = make_T(tilt, direction * rng.uniform(*distance_m))
    return T_cam_centre @ invert(centre)


def tripod_camera_pose() -> np.ndarray:
    """T_base_cam of a camera on a tripod 1.1 m in front of the robot, 0.65 m up, looking back
    and 40 deg down at the table in front of the robot."""
    R = Rotation.from_euler("xyz", [-130.0, 0.0, 90.0], degrees=True).as_matrix()
    return make_T(R, [1.1, 0.05, 0.65])


def face_up(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """T_base_plane of a texture lying face up at (x, y, z), its x axis at `yaw` about base z
    (texture y then points along -yaw's y axis and the plane z down, into the table)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return make_T(np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]]), [x, y, z])


def table_scene(
    T_base_cam: np.ndarray,
    box_pose: tuple[float, float, float],
    rng: np.random.Generator,
    table_z: float = 0.0,
    box_size_m: tuple[float, float, float] = (0.15, 0.10, 0.06),
    marker_id: int = 7,
    dictionary: str = "DICT_4X4_50",
    marker_m: float = 0.07,
) -> list[TexturedPlane]:
    """A mottled table top (1.2 x 1.2 m from x = 0) and the box's white top face with the
    marker centred on it, marker x axis along the box's x axis; box_pose (x, y, yaw) m, rad."""
    T_cam_base = invert(T_base_cam)
    mottle = cv2.GaussianBlur(rng.normal(0.0, 1.0, (240, 240)), (0, 0), 3.0)
    table = np.clip(120 + 25 * mottle / mottle.std(), 0, 255).astype(np.uint8)
    table_plane = TexturedPlane(T_cam_base @ face_up(0.0, 0.6, table_z, 0.0), table, 0.005)
    px_per_m = 4000
    w, h = int(box_size_m[0] * px_per_m), int(box_size_m[1] * px_per_m)
    top = np.full((h, w), 225, np.uint8)
    side = int(round(marker_m * px_per_m))
    marker = cv2.aruco.generateImageMarker(aruco_dictionary(dictionary), marker_id, side)
    top[(h - side) // 2 : (h + side) // 2, (w - side) // 2 : (w + side) // 2] = marker
    x, y, yaw = box_pose
    T_base_top = face_up(x, y, table_z + box_size_m[2], yaw)
    top_plane = TexturedPlane(T_cam_base @ T_base_top, top, 1 / px_per_m, (w / 2, h / 2))
    return [table_plane, top_plane]


@dataclasses.dataclass
class HandEyeScene:
    """Ground truth of a simulated hand-eye session. T_true: T_base_cam (eye-to-hand) or
    T_gripper_cam (eye-in-hand); T_fixed: T_gripper_board or T_base_board. Per view:
    T_cam_board (true) and T_base_gripper as the robot reports it (with noise)."""

    mode: str
    T_true: np.ndarray
    T_fixed: np.ndarray
    T_cam_board: list[np.ndarray]
    T_base_gripper: list[np.ndarray]


def handeye_scene(
    mode: str,
    spec: BoardSpec,
    rng: np.random.Generator,
    views: int = 15,
    robot_noise_m: float = 5e-5,
    robot_noise_deg: float = 0.005,
) -> HandEyeScene:
    """Board views like a careful operator records (0.4-0.6 m, tilted up to 40 deg), and the
    gripper poses that produce them. The reported robot poses get Gaussian noise (sigma per
    axis, in the gripper frame): 0.05 mm is about twice what a Franka's ISO 9283 pose
    repeatability of 0.1 mm (mean + 3 sigma of the distance) implies."""
    w, h = spec.size_m
    if mode == "eye-to-hand":
        T_true = tripod_camera_pose()
        T_fixed = make_T(
            Rotation.from_euler("z", 90, degrees=True).as_matrix(), [h / 2, -w / 2, 0.012]
        )  # board centred on the flange, 12 mm out
    else:  # camera beside the hand, looking along the hand's z axis
        R = Rotation.from_euler("z", 90.0, degrees=True).as_matrix()
        T_true = make_T(R, [0.06, 0.0, 0.03])
        face_up = Rotation.from_euler("x", 180.0, degrees=True).as_matrix()
        T_fixed = make_T(face_up, [0.45, -0.10, 0.0])
    T_cam_board, T_base_gripper = [], []
    for _ in range(views):
        T_cb = random_board_view(spec, rng, distance_m=(0.4, 0.6), tilt_deg=40.0)
        if mode == "eye-to-hand":
            T_bg = T_true @ T_cb @ invert(T_fixed)
        else:
            T_bg = T_fixed @ invert(T_cb) @ invert(T_true)
        noise = make_T(
            np.radians(rng.normal(0.0, robot_noise_deg, 3)), rng.normal(0.0, robot_noise_m, 3)
        )
        T_cam_board.append(T_cb)
        T_base_gripper.append(T_bg @ noise)
    return HandEyeScene(mode, T_true, T_fixed, T_cam_board, T_base_gripper)
