"""Checks that need the Pinocchio model: torques, collisions, table, Cartesian speeds.

The model is the Panda's (example-robot-data); FR3 streams are judged with it too (same
kinematic structure and joint torque limits, close link geometry).
"""

import numpy as np
import pinocchio as pin

from privreal.check.kinematic import differences
from privreal.check.result import result, worst_of
from privreal.robot.limits import RobotLimits
from privreal.robot.pinocchio_model import PandaModel, load_panda
from privreal.trajectory import CONTROL_DT, ArmSegment

# Collisions and the table are checked every COLLISION_STRIDE rows (10 ms) and at the last
# row: at the joint velocity limits no point of the arm moves more than about 2.5 cm in 10 ms.
COLLISION_STRIDE = 10
BASE_GEOMETRY_PREFIX = "panda_link0"  # the base is bolted to the table: not judged by it
CONTACT_WORST = 2.0  # "worst" of a self-collision (ok iff worst <= 1, so contact fails)
PENETRATION_SCALE_M = 0.01  # table: 1 cm below the table top reads worst = 2


def _tcp_motion(pm: PandaModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """TCP positions (T, 3) m and rotations (T, 3, 3) at every row of q."""
    model, data = pm.model, pm.model.createData()
    pos, rot = np.empty((len(q), 3)), np.empty((len(q), 3, 3))
    for k, qk in enumerate(q):
        pin.forwardKinematics(model, data, qk)
        placement = pin.updateFramePlacement(model, data, pm.tcp_frame)
        pos[k], rot[k] = placement.translation, placement.rotation
    return pos, rot


def cartesian_checks(seg: ArmSegment, limits: RobotLimits, index: int) -> dict[str, dict]:
    """translation_velocity (m/s) and rotation_velocity (rad/s) of panda_hand_tcp, backward
    differences at 1 ms."""
    pos, rot = _tcp_motion(load_panda(), seg.q)
    lin = np.linalg.norm(np.diff(pos, axis=0), axis=1) / CONTROL_DT
    rel = np.einsum("kji,kjl->kil", rot[:-1], rot[1:])  # R_{k-1}^T R_k
    cos = np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    ang = np.arccos(cos) / CONTROL_DT
    v_lin, v_ang = limits.cartesian["translation_velocity"], limits.cartesian["rotation_velocity"]
    out = {
        "translation_velocity": worst_of(np.r_[0.0, lin] / v_lin, v_lin, index),
        "rotation_velocity": worst_of(np.r_[0.0, ang] / v_ang, v_ang, index),
    }
    return out


def joint_torques(
    seg: ArmSegment, dq: np.ndarray | None = None, ddq: np.ndarray | None = None
) -> np.ndarray:
    """Joint torques (T, 7) Nm by inverse dynamics (RNEA, the segment's payload at the TCP)
    of q and its backward differences at 1 ms (computed here when dq, ddq are not given)."""
    if dq is None or ddq is None:
        dq, ddq, _ = differences(seg.q)
    pm = load_panda(seg.payload_kg)
    data = pm.model.createData()
    return np.array(
        [pin.rnea(pm.model, data, q, v, a) for q, v, a in zip(seg.q, dq, ddq, strict=True)]
    )


def torque_checks(
    seg: ArmSegment, dq: np.ndarray, ddq: np.ndarray, limits: RobotLimits, index: int
) -> dict[str, dict]:
    """torque (|tau| <= tau_max) and torque_rate (|dtau/dt| <= dtau_max) of joint_torques."""
    tau = joint_torques(seg, dq, ddq)
    rate = np.diff(tau, axis=0, prepend=tau[:1]) / CONTROL_DT
    return {
        "torque": worst_of(np.abs(tau) / limits.tau_max, limits.tau_max, index),
        "torque_rate": worst_of(np.abs(rate) / limits.dtau_max, limits.dtau_max, index),
    }


def _vertices(pm: PandaModel) -> list[np.ndarray]:
    """Points (V, 3) per geometry object, in its own frame, m, whose lowest is the object's
    lowest point or below it: mesh vertices, or the corners of a primitive's bounding box."""
    out = []
    for obj in pm.geom.geometryObjects:
        shape = obj.geometry
        if hasattr(shape, "vertices"):
            out.append(np.asarray(shape.vertices()))
            continue
        shape.computeLocalAABB()
        box = np.stack([shape.aabb_local.min_, shape.aabb_local.max_])
        out.append(
            np.array(
                [[box[i, 0], box[j, 1], box[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)]
            )
        )
    return out


def collision_checks(seg: ArmSegment, table_z: float | None, index: int) -> dict[str, dict]:
    """self_collision and table on the collision meshes, every COLLISION_STRIDE rows.

    self_collision: worst CONTACT_WORST if any SRDF-enabled pair touches at a checked row, else
    0.0 (limit 0: no contact); `pair` names the first colliding pair. table: the lowest mesh
    vertex of every link but the base must stay above table_z (m); worst 0.0 when clear, else
    1 + penetration / PENETRATION_SCALE_M; `min_z_m` is the lowest vertex height over the checked
    rows. table_z None skips it.
    """
    pm = load_panda(0.0)
    data, gdata = pm.data()
    rows = np.unique(np.r_[np.arange(0, len(seg.q), COLLISION_STRIDE), len(seg.q) - 1])
    names = [g.name for g in pm.geom.geometryObjects]
    judged = [i for i, n in enumerate(names) if not n.startswith(BASE_GEOMETRY_PREFIX)]
    verts = _vertices(pm)
    hit, pair = None, None
    min_z, min_at = np.inf, None
    for k in rows:
        if pin.computeCollisions(pm.model, data, pm.geom, gdata, seg.q[k], True) and hit is None:
            cp = pm.geom.collisionPairs[
                next(i for i, r in enumerate(gdata.collisionResults) if r.isCollision())
            ]
            hit, pair = int(k), f"{names[cp.first]}-{names[cp.second]}"
        for i in judged:
            placement = gdata.oMg[i]
            z = float(np.min(verts[i] @ placement.rotation[2]) + placement.translation[2])
            if z < min_z:
                min_z, min_at = z, int(k)
    out = {
        "self_collision": result(
            0.0 if hit is None else CONTACT_WORST, 0.0, index, hit, None, pair=pair
        )
    }
    if table_z is None:
        out["table"] = result(0.0, None, index, None, None, min_z_m=None, skipped=True)
    else:
        worst = 0.0 if min_z >= table_z else 1.0 + (table_z - min_z) / PENETRATION_SCALE_M
        out["table"] = result(worst, table_z, index, min_at, None, min_z_m=min_z)
    return out
