"""Checks that need the Pinocchio model: torques, collisions, table, Cartesian speeds.

The model is the Panda's (example-robot-data); FR3 streams are judged with it too (same
kinematic structure and joint torque limits, close link geometry).
"""

import dataclasses

import coal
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


@dataclasses.dataclass(frozen=True)
class Table:
    """The table the arm must not go into, in the robot base frame, m.

    top_z_m: height of the table top. xy_bounds_m: its footprint (xmin, xmax, ymin, ymax); a
    point is in the table iff it is below the top and inside the footprint (edges included),
    so links may go below the top beyond the table's edges. None: an infinite plane (every
    point below the top is in the table). walls_m: boxes standing on it (pivot-grasp's
    walls), each (x, y, z, half_x, half_y, half_z): centre and half extents, axis-aligned;
    a link in one is in the table.
    """

    top_z_m: float
    xy_bounds_m: tuple[float, float, float, float] | None
    walls_m: tuple[tuple[float, float, float, float, float, float], ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "top_z_m", float(self.top_z_m))
        walls = tuple(tuple(float(v) for v in w) for w in self.walls_m)
        if any(len(w) != 6 or min(w[3:]) <= 0.0 for w in walls):
            raise ValueError(
                f"table walls_m must be (x, y, z, half_x, half_y, half_z) boxes with positive "
                f"half extents, got {self.walls_m}"
            )
        object.__setattr__(self, "walls_m", walls)
        if self.xy_bounds_m is None:
            return
        bounds = tuple(float(b) for b in self.xy_bounds_m)
        if len(bounds) != 4 or not (bounds[0] <= bounds[1] and bounds[2] <= bounds[3]):
            raise ValueError(
                f"table xy_bounds_m must be (xmin, xmax, ymin, ymax) with xmin <= xmax and "
                f"ymin <= ymax, got {self.xy_bounds_m}"
            )
        object.__setattr__(self, "xy_bounds_m", bounds)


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


def _lowest_over_table(
    rot: np.ndarray, pos: np.ndarray, verts: list[np.ndarray], table: Table
) -> tuple[float | None, int | None]:
    """The lowest height (m) of the points over the table's footprint, and the index of its
    row, given the placements rot (K, G, 3, 3), pos (K, G, 3) of G geometry objects at K rows
    and their points verts[g] (V_g, 3) in their own frames; (None, None) if no point is ever
    over the footprint."""
    lowest = np.full(len(rot), np.inf)
    for g, v in enumerate(verts):
        world = v @ rot[:, g].transpose(0, 2, 1) + pos[:, g, None]  # (K, V_g, 3)
        z = world[..., 2]
        if table.xy_bounds_m is not None:
            xmin, xmax, ymin, ymax = table.xy_bounds_m
            x, y = world[..., 0], world[..., 1]
            z = np.where((x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax), z, np.inf)
        np.minimum(lowest, z.min(axis=1), out=lowest)
    k = int(np.argmin(lowest))
    return (float(lowest[k]), k) if np.isfinite(lowest[k]) else (None, None)


def _table_boxes(table: Table) -> list[tuple[coal.Box, coal.Transform3s]]:
    """The table as a 1 m thick box under its top (100 m wide for an infinite plane), then
    its walls."""
    if table.xy_bounds_m is None:
        size, centre = (100.0, 100.0), (0.0, 0.0)
    else:
        xmin, xmax, ymin, ymax = table.xy_bounds_m
        size, centre = (xmax - xmin, ymax - ymin), ((xmin + xmax) / 2, (ymin + ymax) / 2)
    boxes = [(coal.Box(size[0], size[1], 1.0), np.array([*centre, table.top_z_m - 0.5]))]
    boxes += [(coal.Box(*(2 * np.array(w[3:]))), np.array(w[:3])) for w in table.walls_m]
    return [(box, coal.Transform3s(np.eye(3), centre)) for box, centre in boxes]


def _table_penetration(
    rot: np.ndarray, pos: np.ndarray, shapes: list, table: Table
) -> tuple[float, int | None]:
    """The deepest penetration (m, 0 if none) of G collision shapes into the table or its
    walls, exact on their meshes (coal), given their placements rot (K, G, 3, 3), pos
    (K, G, 3) at K rows, and the first row index where one touches (None if none does)."""
    boxes = _table_boxes(table)
    request = coal.CollisionRequest()
    request.enable_contact = True
    deepest, first = 0.0, None
    for k in range(len(rot)):
        for g, shape in enumerate(shapes):
            placement = coal.Transform3s(rot[k, g], pos[k, g])
            for box, box_tf in boxes:
                res = coal.CollisionResult()
                if coal.collide(shape, placement, box, box_tf, request, res):
                    contacts = range(res.numContacts())
                    depth = max(-res.getContact(i).penetration_depth for i in contacts)
                    deepest = max(deepest, depth, 0.0)
                    first = k if first is None else first
    return deepest, first


def collision_checks(seg: ArmSegment, table: Table | None, index: int) -> dict[str, dict]:
    """self_collision and table on the collision meshes, every COLLISION_STRIDE rows.

    self_collision: worst CONTACT_WORST if any SRDF-enabled pair touches at a checked row, else
    0.0 (limit 0: no contact); `pair` names the first colliding pair. table: no link but the
    base may touch `table` (below its top and inside its footprint, or in one of its walls),
    tested exactly on the meshes (coal), so a link straddling the footprint's edge is seen
    too; worst 0.0 when clear, else 1 + penetration / PENETRATION_SCALE_M (penetration: the
    deeper of the lowest vertex's depth and coal's); limit: the top's height (m); `min_z_m`:
    the lowest vertex height over the footprint at the checked rows (None if no vertex is
    ever over it); `xy_bounds_m`: the footprint (None: infinite plane). table None skips it.
    """
    pm = load_panda(0.0)
    data, gdata = pm.data()
    rows = np.unique(np.r_[np.arange(0, len(seg.q), COLLISION_STRIDE), len(seg.q) - 1])
    names = [g.name for g in pm.geom.geometryObjects]
    judged = [i for i, n in enumerate(names) if not n.startswith(BASE_GEOMETRY_PREFIX)]
    rot, pos = np.empty((len(rows), len(judged), 3, 3)), np.empty((len(rows), len(judged), 3))
    hit, pair = None, None
    for r, k in enumerate(rows):
        if pin.computeCollisions(pm.model, data, pm.geom, gdata, seg.q[k], True) and hit is None:
            cp = pm.geom.collisionPairs[
                next(i for i, c in enumerate(gdata.collisionResults) if c.isCollision())
            ]
            hit, pair = int(k), f"{names[cp.first]}-{names[cp.second]}"
        for j, i in enumerate(judged):
            placement = gdata.oMg[i]
            rot[r, j], pos[r, j] = placement.rotation, placement.translation
    out = {
        "self_collision": result(
            0.0 if hit is None else CONTACT_WORST, 0.0, index, hit, None, pair=pair
        )
    }
    if table is None:
        out["table"] = result(
            0.0, None, index, None, None, min_z_m=None, xy_bounds_m=None, skipped=True
        )
        return out
    verts = _vertices(pm)
    min_z, r = _lowest_over_table(rot, pos, [verts[i] for i in judged], table)
    shapes = [pm.geom.geometryObjects[i].geometry for i in judged]
    depth, touch = _table_penetration(rot, pos, shapes, table)
    top = table.top_z_m
    if min_z is not None and min_z < top:
        depth = max(depth, top - min_z)
    touched = touch is not None or (min_z is not None and min_z < top)
    worst = 1.0 + depth / PENETRATION_SCALE_M if touched else 0.0
    bounds = None if table.xy_bounds_m is None else list(table.xy_bounds_m)
    at = None if r is None else int(rows[r])
    if touched and (min_z is None or min_z >= top):  # only the meshes' faces reach in
        at = int(rows[touch])
    out["table"] = result(worst, top, index, at, None, min_z_m=min_z, xy_bounds_m=bounds)
    return out
