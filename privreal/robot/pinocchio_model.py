"""The Panda's Pinocchio model from example-robot-data: 7 arm joints, collision meshes.

The fingers are locked (reduced model), collision pairs are all pairs minus those the SRDF
disables, and an optional payload is a point mass at the grasp point (panda_hand_tcp).
"""

import dataclasses
from functools import cache, lru_cache

import numpy as np
import pinocchio as pin

from privreal.paths import panda_description_dir

TCP_FRAME = "panda_hand_tcp"  # grasp point between the fingers: panda_hand + 0.1034 m along z
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
FINGER_LOCK_M = 0.04  # finger position used when locking them (open hand), m


@dataclasses.dataclass(frozen=True)
class PandaModel:
    """model: Pinocchio model with nq = nv = 7; geom: collision geometry with SRDF-filtered
    pairs; q_default: SRDF 'default' configuration (7,) rad; tcp_frame: frame id of
    panda_hand_tcp; payload_kg: point mass added at the TCP."""

    model: pin.Model
    geom: pin.GeometryModel
    q_default: np.ndarray
    tcp_frame: int
    payload_kg: float

    def data(self) -> tuple[pin.Data, pin.GeometryData]:
        """Fresh work buffers (one set per thread)."""
        return self.model.createData(), pin.GeometryData(self.geom)


@cache
def _full_model() -> tuple[pin.Model, pin.GeometryModel]:
    root = panda_description_dir()
    share = root.parents[2]  # the URDF names meshes package://example-robot-data/robots/...
    return pin.buildModelsFromUrdf(
        str(root / "urdf" / "panda.urdf"), str(share), geometry_types=pin.GeometryType.COLLISION
    )


@lru_cache(maxsize=16)  # every distilled rollout draws its own object mass: keep a few
def load_panda(payload_kg: float = 0.0) -> PandaModel:
    """The cached reduced Panda model, with a point mass of payload_kg (kg) at the TCP."""
    full, full_geom = _full_model()
    root = panda_description_dir()
    srdf = str(root / "srdf" / "panda.srdf")
    q_full = pin.neutral(full)
    for name in FINGER_JOINTS:
        q_full[full.joints[full.getJointId(name)].idx_q] = FINGER_LOCK_M
    locked = [full.getJointId(name) for name in FINGER_JOINTS]
    model, geom = pin.buildReducedModel(full, full_geom, locked, q_full)
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geom, srdf)
    pin.loadReferenceConfigurations(model, srdf)
    tcp = model.getFrameId(TCP_FRAME)
    if payload_kg > 0:
        frame = model.frames[tcp]
        mass = pin.Inertia(payload_kg, frame.placement.translation, np.zeros((3, 3)))
        model.appendBodyToJoint(frame.parentJoint, mass, pin.SE3.Identity())
    return PandaModel(
        model=model,
        geom=geom,
        q_default=np.array(model.referenceConfigurations["default"]),
        tcp_frame=tcp,
        payload_kg=payload_kg,
    )
