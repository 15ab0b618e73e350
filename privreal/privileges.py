"""The privileges: the gate B(x) of the virtual force, and the force itself.

All arrays are batched over environments: positions (N, 3) m, velocities (N, 3) m/s.
"""

import numpy as np


def force_active(stage, force_in_stage1: bool):
    """Whether the virtual force may act in `stage` (int, or (N,) int array; same shape back):
    in stage 2, and in stage 1 with `PrivilegeConfig.force_in_stage1`."""
    return (stage == 2) | ((stage == 1) & force_in_stage1)


def gate_open(
    distance_m: np.ndarray,
    v_obj: np.ndarray,
    v_tcp: np.ndarray,
    alpha: np.ndarray,
    delta_p_m: float,
    delta_v_mps: float,
) -> np.ndarray:
    """B(x): distance < delta_p * alpha and ||v_obj - v_tcp|| < delta_v * alpha, (N,).

    distance_m (N,) m: the paper's ||p_obj - p_tcp|| from the object's centre or from
    `nearest_box_point`'s point, or the hand's signed distance to the box
    (`PrivilegeConfig.gate_from_hand`); inf shuts the gate.
    """
    near = np.asarray(distance_m) < delta_p_m * alpha
    together = np.linalg.norm(v_obj - v_tcp, axis=-1) < delta_v_mps * alpha
    return near & together


def nearest_box_point(
    p: np.ndarray,
    centre: np.ndarray,
    rot: np.ndarray,
    half: np.ndarray,
    max_over_top_m: np.ndarray | float,
) -> np.ndarray:
    """Where the gate measures from with `PrivilegeConfig.gate_over_top_m`: the point of each
    box nearest to `p` (p itself inside it), or a point at infinity where p is more than
    `max_over_top_m` (N,) or scalar m above the box's highest corner, (N, 3) m.

    p, centre: (N, 3) m, world; rot: (N, 3, 3) box to world; half: (N, 3) m, half extents.
    """
    local = np.einsum("nji,nj->ni", rot, p - centre)  # R^T (p - centre)
    nearest = centre + np.einsum("nij,nj->ni", rot, np.clip(local, -half, half))
    top_z = centre[:, 2] + np.sum(np.abs(rot[:, 2, :]) * half, axis=1)
    nearest[p[:, 2] - top_z > max_over_top_m] = np.inf
    return nearest


def force_schedule(
    alpha: np.ndarray,
    force_max_n: float,
    scales_with_alpha: bool,
    fade_alpha: float | None,
    fade_shrinks_gate: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """The alpha the gate's thresholds use and the force's strength at curriculum alpha (N,).

    Returns (gate_alpha (N,), force_n (N,) N). Without `fade_alpha` the gate uses alpha and the
    force is force_max_n, times alpha if `scales_with_alpha`. With it (PrivilegeConfig.
    force_fade_alpha), the gate uses max(alpha, fade_alpha), or alpha if `fade_shrinks_gate`,
    and the force is force_max_n x min(1, alpha / fade_alpha). PrivilegeConfig refuses the
    combinations this ignores (scales_with_alpha or fade_shrinks_gate with fade_alpha None).
    """
    alpha = np.asarray(alpha, dtype=float)
    if fade_alpha is None:
        return alpha, force_max_n * (alpha if scales_with_alpha else np.ones_like(alpha))
    gate_alpha = alpha if fade_shrinks_gate else np.maximum(alpha, fade_alpha)
    return gate_alpha, force_max_n * np.minimum(1.0, alpha / fade_alpha)


def footprint_normal(
    p: np.ndarray, centre: np.ndarray, rot: np.ndarray, half: np.ndarray
) -> np.ndarray:
    """The x-y direction a contact at `p` would push the box along: unit, from p to the
    nearest point of the box's footprint (its x-y extent in its own frame), world frame; zero
    where p is over the footprint. (N, 2).

    p, centre: (N, 3) m, world; rot: (N, 3, 3) box to world; half: (N, 3) m, half extents.
    """
    local = np.einsum("nji,nj->ni", rot, p - centre)  # R^T (p - centre)
    inward = np.zeros_like(local)
    inward[:, :2] = np.clip(local[:, :2], -half[:, :2], half[:, :2]) - local[:, :2]
    world = np.einsum("nij,nj->ni", rot, inward)[:, :2]
    norm = np.linalg.norm(world, axis=1, keepdims=True)
    return np.divide(world, norm, out=np.zeros_like(world), where=norm > 1e-9)


def virtual_force(
    action_xy: np.ndarray,
    on: np.ndarray,
    scale_n: np.ndarray,
    push_dir: np.ndarray | None = None,
    cone_deg: float = 90.0,
) -> np.ndarray:
    """World-frame force on the object's centre, (N, 3) N; zero where `on` is False.

    action_xy: (N, 2) in [-1, 1]; on: (N,) bool, the gate is open and the stage allows the
    force; scale_n: (N,) N, the force's largest magnitude: an action outside the unit circle
    is scaled onto it, so a diagonal gets scale_n, not sqrt(2) x scale_n. push_dir: (N, 2)
    unit x-y directions (`footprint_normal`), or None: any direction. Given it, the force
    pushes like a contact through a cone of half-angle `cone_deg` (0-90 deg) around push_dir:
    a force outside the cone is projected onto its nearer edge (nothing where that projection
    is negative), and a zero push_dir gets no force. At 90 deg that removes only the
    component against push_dir; at atan(mu) it is Coulomb's friction cone.
    """
    force = np.zeros((len(action_xy), 3))
    xy = action_xy[on]
    xy = xy / np.maximum(1.0, np.linalg.norm(xy, axis=1, keepdims=True))
    force[on, :2] = xy * scale_n[on, None]
    if push_dir is None:
        return force
    f = force[:, :2]
    along = np.sum(f * push_dir, axis=1)
    across = push_dir[:, 0] * f[:, 1] - push_dir[:, 1] * f[:, 0]  # + counter-clockwise
    half_angle = np.radians(cone_deg)
    outside = np.arctan2(np.abs(across), along) > half_angle + 1e-12
    side = np.where(across >= 0.0, 1.0, -1.0)[outside]
    c, s = np.cos(half_angle), np.sin(half_angle) * side
    u = push_dir[outside]
    edge = np.stack([c * u[:, 0] - s * u[:, 1], s * u[:, 0] + c * u[:, 1]], axis=1)
    on_edge = np.maximum(np.sum(f[outside] * edge, axis=1), 0.0)
    force[outside, :2] = on_edge[:, None] * edge
    force[np.linalg.norm(push_dir, axis=1) == 0.0, :2] = 0.0
    return force
