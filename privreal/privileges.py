"""The privileges: the gate B(x) of the virtual force, and the force itself.

All arrays are batched over environments: positions (N, 3) m, velocities (N, 3) m/s.
"""

import numpy as np


def gate_open(
    p_obj: np.ndarray,
    p_tcp: np.ndarray,
    v_obj: np.ndarray,
    v_tcp: np.ndarray,
    alpha: np.ndarray,
    delta_p_m: float,
    delta_v_mps: float,
) -> np.ndarray:
    """B(x): ||p_obj - p_tcp|| < delta_p * alpha and ||v_obj - v_tcp|| < delta_v * alpha, (N,)."""
    near = np.linalg.norm(p_obj - p_tcp, axis=-1) < delta_p_m * alpha
    together = np.linalg.norm(v_obj - v_tcp, axis=-1) < delta_v_mps * alpha
    return near & together


def virtual_force(action_xy: np.ndarray, on: np.ndarray, scale_n: np.ndarray) -> np.ndarray:
    """World-frame force on the object's centre, (N, 3) N; zero where `on` is False.

    action_xy: (N, 2) in [-1, 1]; on: (N,) bool, the gate is open and the stage allows the
    force; scale_n: (N,) N.
    """
    force = np.zeros((len(action_xy), 3))
    force[on, :2] = action_xy[on] * scale_n[on, None]
    return force
