"""The MuJoCo scene: the example-robot-data Panda, a table, a virtual table, a box, walls.

World frame = robot base frame (panda_link0 at the origin), z up, metres. The real table's
top is at z = 0 (`TABLE_TOP_Z`) in front of the robot. Collision filtering (contype /
conaffinity bits) implements constraint relaxation without recompiling:

    hand   <-> object          always (the hand and its fingers)
    arm    <-> object          at the real table (links 0-7; `SceneConfig.arm_object_collision`,
                               per env at Delta_R = 0): with the relaxed table the forearm
                               came up through the table and carried the box, a lift no real
                               robot can copy, so in stage 1 the arm passes through the box
                               as through the table
    robot  <-> virtual table   always (a mocap box whose top sits Delta_R below the table
                               top, with pivot-grasp's walls on it; Delta_R = 0 makes it the
                               real table and walls for the robot; the reflex and distill's
                               table filter count these contacts)
    object <-> real table      always (and the real walls)
    robot  <-> real table      never (the virtual table and its walls stand in for them)
"""

import dataclasses
import re

import mujoco
import numpy as np

from privreal.paths import panda_description_dir
from privreal.robot.limits import load_limits, sim_params

TABLE_TOP_Z = 0.0
ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")

# Collision bits.
_HAND, _OBJECT, _TABLE, _VIRTUAL, _ARM = 1, 2, 4, 8, 16
HAND_BODIES = ("panda_hand", "panda_leftfinger", "panda_rightfinger")
# The hand's collision box in its frame (m): the bounds of example-robot-data's collision
# mesh meshes/collision/hand.stl (x +-0.0316, y -0.104..0.1004, z -0.0259..0.066); its
# bottom is 3.7 cm above the TCP (0.1034 m), the fingers reach 0.9 cm below it.
HAND_BOX_HALF_M = (0.0316, 0.1022, 0.04595)
HAND_BOX_POS_M = (0.0, -0.0018, 0.02005)
ARM_BODIES = tuple(f"panda_link{i}" for i in range(8))
# Friction of the hand's housing and the fingers' outer faces on whatever they touch, the
# object and the (virtual) table (plastic and aluminium; the rubber pads keep 1.5). It takes
# precedence over the other geom's (MuJoCo otherwise takes the larger, the object's 1.0): at
# 1.0 a hand pushing the box at mid-height wedged it against the table (kinematic pusher: 16 N
# mean where 3 N slides it; at 0.5, 3 N).
HAND_PUSH_FRICTION = 0.5
HARD_SOLIMP = [0.99, 0.999, 0.001, 0.5, 2.0]  # finger limits, finger coupling
CONTACT_SOLIMP = [0.95, 0.99, 0.001, 0.5, 2.0]  # every geom
ARM_DISTANCE_CUTOFF_M = 0.05  # arm-object distance sensors read at most this


@dataclasses.dataclass(frozen=True)
class SceneConfig:
    """Geometry and physics of the scene (SI units)."""

    timestep_s: float = 0.005
    table_center_xy: tuple[float, float] = (0.5, 0.0)
    table_half_xy: tuple[float, float] = (0.3, 0.25)
    box_size_m: tuple[float, float, float] = (0.15, 0.10, 0.06)  # full extents x, y, z
    box_mass_kg: float = 0.3
    friction: float = 1.0
    walls: bool = False  # pivot-grasp: walls along the table edges block pushing off
    wall_height_m: float = 0.06
    # The arm's links collide with the box at the real table (Delta_R = 0). Until session 30
    # they never did, and session 29's push-grasp policy's wrist passed through the box in 39
    # of its 82 successes of 96 rollouts, up to 4.9 cm deep (docs/RESULTS.md, section 27);
    # False reproduces the checkpoints trained so.
    arm_object_collision: bool = True
    finger_kp: float = 1000.0  # N/m on the finger actuator (40 N at full error)
    # Start configuration, rad: the TCP 15 cm above the table at (0.5, 0), pointing down.
    # Closer to the box than Menagerie's home (TCP at 0.52 m), where the reaching term is flat.
    initial_arm_q: tuple[float, ...] = (0.0, 0.1513, 0.0, -2.398, 0.0, 2.5494, -0.7854)


def object_conaffinity(cfg: SceneConfig, real_table: bool) -> int:
    """The box's collision bits: the hand and the table always; the arm's links at the real
    table (`real_table`: Delta_R = 0) if `cfg.arm_object_collision`."""
    arm = _ARM if cfg.arm_object_collision and real_table else 0
    return _HAND | _TABLE | arm


def _urdf_with_compiler() -> str:
    """panda_collision.urdf (primitive collision shapes) with MuJoCo's compiler element."""
    desc = panda_description_dir()
    text = (desc / "urdf" / "panda_collision.urdf").read_text()
    compiler = (
        f'<mujoco><compiler meshdir="{desc / "meshes" / "collision"}" strippath="true" '
        'fusestatic="false" discardvisual="true" balanceinertia="true"/></mujoco>'
    )
    return re.sub(r"(<robot[^>]*>)", r"\1" + compiler, text, count=1)


def build_spec(cfg: SceneConfig) -> mujoco.MjSpec:
    """The scene as an MjSpec (compile with .compile())."""
    spec = mujoco.MjSpec.from_string(_urdf_with_compiler())
    spec.option.timestep = cfg.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    sim = sim_params()

    # Robot geometry: capsules for the links, a box for the hand, box pads for the fingers.
    for body in spec.bodies:
        if not body.name.startswith("panda_"):
            continue
        body.gravcomp = 1.0  # the real robot compensates gravity in firmware
        geoms = list(body.geoms)
        finger = body.name.endswith("finger")
        hand = body.name == "panda_hand"
        cylinders = [g for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_CYLINDER]
        for g in geoms:
            if finger or hand or (cylinders and g.type == mujoco.mjtGeom.mjGEOM_SPHERE):
                spec.delete(g)
        for g in cylinders if not finger else []:
            g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        if hand:
            # The URDF's capsule (radius 5 cm) reaches 2.3 cm above the TCP and 5 cm to the
            # sides; pushing with the fingers down, it sat on the box's top and the arm pressed
            # it there with 30-120 N (scripted push) where 3 N slides the box.
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=HAND_BOX_HALF_M, pos=HAND_BOX_POS_M)
        if finger:
            side = 1.0 if body.name == "panda_leftfinger" else -1.0
            # Pad: the finger's inner face at y = 0 of the finger frame (fingers closed at 0).
            body.add_geom(
                name=body.name.replace("panda_", "") + "_pad",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.0105, 0.005, 0.0125],
                pos=[0.0, side * 0.005, 0.0415],
                friction=[1.5, 0.02, 0.002],
                condim=4,
            )
            body.add_geom(  # the finger's outer body, so it cannot pass through the box
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.0105, 0.0075, 0.015],
                pos=[0.0, side * 0.0175, 0.02],
            )
        for g in body.geoms:
            g.contype = _HAND if body.name in HAND_BODIES else _ARM
            g.conaffinity = _VIRTUAL
            g.solref = [0.005, 1.0]
            if body.name in HAND_BODIES and not g.name.endswith("_pad"):
                g.friction = [HAND_PUSH_FRICTION, 0.005, 0.0001]
                g.priority = 1

    for name, armature in zip(ARM_JOINTS, sim["armature"], strict=True):
        joint = spec.joint(name)
        joint.armature = armature
        joint.damping = [sim["damping"], 0.0, 0.0]
    for name in FINGER_JOINTS:
        # Hard finger limits: at MuJoCo's default impedance 20 N opened a finger 5.6 mm past
        # its 4 cm limit, and policies wedged the box diagonally between fingers pushed 1 cm
        # open. Now 200 N opens it 1.3 mm. (MuJoCo raises a time constant below 2 timesteps
        # to 2 timesteps, 0.01 s.)
        spec.joint(name).solref_limit = [0.01, 1.0]
        spec.joint(name).solimp_limit = HARD_SOLIMP
    # The URDF's <mimic> becomes a joint equality; the real hand couples its fingers
    # mechanically, so make it stiff (default 0.02 s let a grasped box push one finger 2 mm
    # past its limit while the other closed).
    for eq in spec.equalities:
        eq.solref = [0.002, 1.0]
        eq.solimp = HARD_SOLIMP

    # The servos' torques stop at the robot's joint limits (87 / 12 Nm), as in Menagerie's
    # panda.xml, whose gains these are; without them two joints fought at +-500 Nm.
    tau_max = load_limits("panda").tau_max
    for i, name in enumerate(ARM_JOINTS):
        joint = spec.joint(name)
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=sim["kp"][i], kv=sim["kp"][i] / 10.0)
        act.ctrlrange = joint.range
        act.ctrllimited = True
        act.forcerange = [-tau_max[i], tau_max[i]]
        act.forcelimited = True
    finger = spec.add_actuator(
        name="gripper", target=FINGER_JOINTS[0], trntype=mujoco.mjtTrn.mjTRN_JOINT
    )
    finger.set_to_position(kp=cfg.finger_kp, kv=cfg.finger_kp / 20.0)
    finger.ctrlrange = [0.0, 0.04]
    finger.ctrllimited = True
    finger.forcerange = [-70.0, 70.0]
    finger.forcelimited = True

    world = spec.worldbody
    tx, ty = cfg.table_center_xy
    hx, hy = cfg.table_half_xy
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, 0.02],
        pos=[tx, ty, TABLE_TOP_Z - 0.02],
        contype=_TABLE,
        conaffinity=0,
        rgba=[0.6, 0.5, 0.4, 1],
    )
    # The walls stand on the table's edges, so they are relaxed with it: the real ones stop the
    # box, and the robot meets their copies on the virtual table, Delta_R below. With the
    # walls real for the robot in every stage, 47 of 64 of pivot-grasp's stage-1 pre-grasp
    # starts began with the robot inside one (docs/RESULTS.md, section 29).
    vt_pos = np.array([tx, ty, TABLE_TOP_Z - 0.05])
    if cfg.walls:
        walls = world.add_body(name="walls")  # the real walls: they stop the box
        for name, pos, size in wall_boxes(cfg):
            walls.add_geom(
                name=name,
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=size,
                pos=pos,
                contype=_TABLE,
                conaffinity=0,
                rgba=[0.5, 0.5, 0.5, 1],
            )
    # The real table's footprint, so at Delta_R = 0 the robot meets exactly the real table
    # (a hand beyond the table edge may go below the table top, as on the real robot).
    vt = world.add_body(name="virtual_table", mocap=True, pos=vt_pos)
    vt.add_geom(
        name="virtual_table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, 0.05],
        contype=_VIRTUAL,
        conaffinity=0,
        rgba=[0.3, 0.6, 0.9, 0.3],
    )
    if cfg.walls:  # one body, so one sensor sees the robot's contacts with all three
        virtual_walls = vt.add_body(name="virtual_walls")
        for name, pos, size in wall_boxes(cfg):
            virtual_walls.add_geom(
                name=f"virtual_{name}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=size,
                pos=np.array(pos) - vt_pos,
                contype=_VIRTUAL,
                conaffinity=0,
                rgba=[0.3, 0.6, 0.9, 0.3],
            )

    bx, by, bz = cfg.box_size_m
    obj = world.add_body(name="object", pos=[tx, ty, TABLE_TOP_Z + bz / 2])
    obj.add_freejoint(name="object")
    obj.add_geom(
        name="object",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[bx / 2, by / 2, bz / 2],
        mass=cfg.box_mass_kg,
        friction=[cfg.friction, 0.02, 0.002],
        condim=4,
        contype=_OBJECT,
        conaffinity=object_conaffinity(cfg, real_table=True),
        rgba=[0.8, 0.3, 0.2, 1],
    )
    obj.add_site(name="object", size=[0.005, 0.005, 0.005])
    spec.body("panda_hand_tcp").add_site(name="tcp", size=[0.005, 0.005, 0.005])

    for pad in ("leftfinger_pad", "rightfinger_pad"):
        spec.add_sensor(
            name=f"{pad}_object",
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_GEOM,
            objname=pad,
            reftype=mujoco.mjtObj.mjOBJ_GEOM,
            refname="object",
            intprm=[1, 0, 1],  # data: found (count); no reduction; one slot
        )
        _add_object_distance(spec, mujoco.mjtObj.mjOBJ_GEOM, pad, cutoff_m=0.01)
    _add_net_contact(spec, "hand_object", "panda_hand", "object")  # the hand, both fingers
    _add_net_contact(spec, "robot_object", "panda_link0", "object")  # the whole robot
    _add_net_contact(spec, "robot_table", "panda_link0", "virtual_table")
    if cfg.walls:  # the virtual walls: the reflex and distill's filter see them
        _add_net_contact(
            spec, "robot_walls", "panda_link0", "virtual_walls", mujoco.mjtObj.mjOBJ_BODY
        )

    # Harder contacts: at MuJoCo's default impedance (0.9-0.95) a policy pressed the finger
    # pads 1.2-1.7 cm into the box's sides, wedging it; here 5-9 mm (success also bounds the
    # pads' penetration). Harder still (0.97-0.995) made a scripted side grasp slip.
    for g in spec.geoms:
        g.solimp = CONTACT_SOLIMP

    home = np.asarray(cfg.initial_arm_q, dtype=float)
    key = spec.add_key(name="home")
    key.qpos = np.concatenate([home, [0.04, 0.04], [tx, ty, TABLE_TOP_Z + bz / 2, 1, 0, 0, 0]])
    key.ctrl = np.concatenate([home, [0.04]])
    key.mpos = vt_pos  # Delta_R = 0 (until session 33 5 cm toward +x of the real table)
    key.mquat = [1, 0, 0, 0]
    return spec


def wall_boxes(cfg: SceneConfig) -> list[tuple[str, list[float], list[float]]]:
    """The walls on the table's front, left and right edges (none without `cfg.walls`):
    (name, centre, half extents), m, world frame; 2 cm thick, `wall_height_m` high."""
    if not cfg.walls:
        return []
    (tx, ty), (hx, hy), h = cfg.table_center_xy, cfg.table_half_xy, cfg.wall_height_m
    z = TABLE_TOP_Z + h / 2
    return [
        ("wall_front", [tx + hx + 0.01, ty, z], [0.01, hy + 0.02, h / 2]),
        ("wall_left", [tx, ty + hy + 0.01, z], [hx, 0.01, h / 2]),
        ("wall_right", [tx, ty - hy - 0.01, z], [hx, 0.01, h / 2]),
    ]


def build_model(
    cfg: SceneConfig,
    arm_object_distance: bool = False,
    hand_object_cutoff_m: float | None = None,
) -> mujoco.MjModel:
    """The compiled scene. arm_object_distance adds one signed-distance sensor per arm link
    to the box (m, negative inside, at most ARM_DISTANCE_CUTOFF_M): in stage 1 (and without
    `arm_object_collision`) the arm passes through the box, so a recording must see whether
    it did.
    hand_object_cutoff_m adds one per HAND_BODIES body, reading at most that (m): the gate
    that measures from the hand's surface (PrivilegeConfig.gate_from_hand)."""
    spec = build_spec(cfg)
    if arm_object_distance:
        for body in ARM_BODIES:
            _add_object_distance(spec, mujoco.mjtObj.mjOBJ_BODY, body, ARM_DISTANCE_CUTOFF_M)
    if hand_object_cutoff_m is not None:
        for body in HAND_BODIES:
            _add_object_distance(spec, mujoco.mjtObj.mjOBJ_BODY, body, hand_object_cutoff_m)
    return spec.compile()


def _add_net_contact(
    spec: mujoco.MjSpec, name: str, body: str, ref: str, reftype=mujoco.mjtObj.mjOBJ_GEOM
) -> None:
    """Sensor `name`: the contacts of body `body`'s subtree with `ref` (a geom, or with
    mjOBJ_BODY a body's own geoms), as their count and net force (N, world frame)."""
    spec.add_sensor(
        name=name,
        type=mujoco.mjtSensor.mjSENS_CONTACT,
        objtype=mujoco.mjtObj.mjOBJ_XBODY,
        objname=body,
        reftype=reftype,
        refname=ref,
        intprm=[3, 3, 1],  # data: found + force; reduce: net force
    )


def _add_object_distance(spec: mujoco.MjSpec, objtype, name: str, cutoff_m: float) -> None:
    """Sensor `<name>_object_distance`: signed distance (m) from the geom or body `name` to the
    box, negative inside it, at most cutoff_m."""
    spec.add_sensor(
        name=f"{name}_object_distance",
        type=mujoco.mjtSensor.mjSENS_GEOMDIST,
        objtype=objtype,
        objname=name,
        reftype=mujoco.mjtObj.mjOBJ_GEOM,
        refname="object",
        cutoff=cutoff_m,
    )
