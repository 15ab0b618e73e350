"""Rigid transforms as 4x4 matrices (T_a_b maps points in frame b to frame a)."""

import numpy as np
from scipy.spatial.transform import Rotation


def make_T(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """4x4 transform from a rotation R (3, 3) or rotation vector (3,) and translation t (3,), m."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        R = Rotation.from_rotvec(R.reshape(3)).as_matrix()
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(t, dtype=float).reshape(3)
    return T


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    R, t = T[:3, :3], T[:3, 3]
    return make_T(R.T, -R.T @ t)


def from_xyz_quat(xyz, quat_xyzw) -> np.ndarray:
    """4x4 transform from a translation (3,) m and a quaternion in (qx, qy, qz, qw) order."""
    return make_T(Rotation.from_quat(np.asarray(quat_xyzw, dtype=float)).as_matrix(), xyz)


def to_xyz_quat(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(translation (3,) m, quaternion (qx, qy, qz, qw) with qw >= 0) of a 4x4 transform."""
    q = Rotation.from_matrix(T[:3, :3]).as_quat()
    return T[:3, 3].copy(), (q if q[3] >= 0 else -q)


def rotvec(T: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, rad) of a 4x4 transform's rotation, shape (3,)."""
    return Rotation.from_matrix(T[:3, :3]).as_rotvec()


def angle_deg(T_a: np.ndarray, T_b: np.ndarray) -> float:
    """Angle of the rotation between two transforms' orientations, deg."""
    return float(np.degrees(np.linalg.norm(rotvec(invert(T_a) @ T_b))))
