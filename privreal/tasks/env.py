"""The batched push-grasp / pivot-grasp environment (numpy; the rsl-rl adapter wraps it).

One `BoxEnv` steps N simulations of the scene with `mujoco.batch.Batch`. Privileges are per
environment and take effect at each environment's reset, so an episode never changes its
rules half-way: `set_privileges(stage, delta_r, alpha, version)` sets what the next resets use.
"""

import dataclasses
import functools

import mujoco
import mujoco.batch
import numpy as np

from privreal.errors import BadInput
from privreal.privileges import (
    footprint_normal,
    force_active,
    force_schedule,
    gate_open,
    nearest_box_point,
    virtual_force,
)
from privreal.sim.scene import (
    ARM_BODIES,
    ARM_JOINTS,
    HAND_BODIES,
    TABLE_TOP_Z,
    build_model,
    object_conaffinity,
)
from privreal.tasks import rewards
from privreal.tasks.config import FORCE_ACTIONS, PrivilegeConfig, TaskConfig

OBS_LAYOUT = (  # name, size: the policy observation, in order
    ("arm_q", 7),
    ("arm_dq", 7),
    ("finger_q", 2),
    ("finger_dq", 2),
    ("tcp_pos", 3),
    ("tcp_rot6", 6),
    ("obj_pos", 3),
    ("obj_rot6", 6),
    ("obj_linvel", 3),
    ("obj_angvel", 3),
    ("goal", 3),
    ("obj_minus_tcp", 3),
    ("goal_minus_obj", 3),
    ("last_action", 9),
)
CRITIC_EXTRAS = (("pad_contacts", 2), ("delta_r", 1), ("alpha", 1), ("gate", 1), ("stage", 3))
# TCP orientations (columns in world): pointing down with the fingers along x; a side
# grasp's (the start pose's), approaching along -y with the fingers along z; a push's,
# the side grasp turned 90 deg about x: pointing down with the fingers along y.
TOP_DOWN_ROT = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
SIDE_GRASP_ROT = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
FALL_Z = TABLE_TOP_Z - 0.15  # an object this low has left the table: episode ends
GRASP_PAD_GAP_M = 0.003  # both pads this near the object: held (no virtual force)
RESTING_GAP_M = 0.01  # lowest corner this near the table top: resting (virtual force allowed)
PREGRASP_BOX_POSES = 16  # box poses per pre-grasp start place
PREGRASP_POSES = 32  # open-hand candidate poses per box pose, solved once by IK
# Where an episode starts: 0 the ordinary start (what play and the curriculum count), then the
# training-only pre-grasp start places (`BoxEnv._start_helped`).
START_PLACES = ("ordinary", "through", "edge", "setback", "push", "demo")


@dataclasses.dataclass(frozen=True)
class StartPlace:
    """Pre-grasp starts at one place: per box pose b, the box (B, 3) (x m, y m, yaw rad),
    the grasp pose's arm joints (B, 7) rad (None at "push": no grasp there) and the valid
    open-hand poses (n_b, 7) rad."""

    box_poses: np.ndarray
    grasp_q: np.ndarray | None
    open_q: list[np.ndarray]


@dataclasses.dataclass
class StepResult:
    """What one control step returns; arrays over the N environments."""

    obs: np.ndarray  # (N, policy dim)
    critic_obs: np.ndarray  # (N, critic dim)
    reward: np.ndarray  # (N,)
    terminated: np.ndarray  # (N,) bool: object fell, the reflex stopped the robot, or the
    # simulation diverged
    truncated: np.ndarray  # (N,) bool: time limit
    success: np.ndarray  # (N,) bool, physically valid success this step
    episode_success: np.ndarray  # (N,) bool, a success seen this episode (up to this step)
    terms: dict[str, np.ndarray]  # weighted reward terms, (N,) each
    gate: np.ndarray  # (N,) bool, virtual force gate open and active
    robot_table_force: np.ndarray  # (N,) N, contact force robot <-> (virtual) table and walls
    pad_contacts: np.ndarray  # (N, 2) contacts of the left and right pad with the object
    finished_place: np.ndarray  # (N,) int: the episode's START_PLACES index (0: ordinary)
    finished_demo_step: np.ndarray  # (N,) int: a demo start's step in its rollout, else -1
    finished_versions: np.ndarray  # (N,) curriculum version each done episode started under
    reflex: np.ndarray  # (N,) bool: the reflex ended the episode (ControlConfig.reflex_force_n)


class BoxEnv:
    """N parallel simulations of one task.

    cfg: resolved task config; num_envs: N; seed: seeds every random draw; nthread: physics
    threads (the machine's cores); record: keep every physics step's arm+finger positions;
    help_starts: draw pre-grasp starts (`PrivilegeConfig.pregrasp_start_fraction`), for
    training envs only.
    """

    def __init__(
        self,
        cfg: TaskConfig,
        num_envs: int,
        seed: int,
        nthread: int = 2,
        record: bool = False,
        help_starts: bool = False,
    ):
        self.cfg = cfg
        self.num_envs = num_envs
        pc = cfg.privileges
        self.model = build_model(
            cfg.scene,
            arm_object_distance=record,
            # The sensors read at most the widest gate, so a far hand reads beyond any gate.
            hand_object_cutoff_m=pc.delta_p_m * pc.alpha_start if pc.gate_from_hand else None,
        )
        self.batch = mujoco.batch.Batch(self.model, num_envs, nthread, persistent=True)
        self.rng = np.random.default_rng(seed)
        self.record = record
        m = self.model
        self.dt = cfg.control_dt
        self.max_steps = cfg.max_episode_steps

        self._qpos = self.batch.bind("qpos")
        self._qvel = self.batch.bind("qvel")
        self._ctrl = self.batch.bind("ctrl")
        self._xfrc = self.batch.bind("xfrc_applied")
        self._mocap = self.batch.bind("mocap_pos")
        self._sensor = self.batch.bind("sensordata")
        self._site_xpos = self.batch.bind("site_xpos")
        self._site_xmat = self.batch.bind("site_xmat")

        self._arm_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
        self._arm_dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in ARM_JOINTS])
        obj_joint = m.joint("object")
        self._obj_qadr = m.jnt_qposadr[obj_joint.id]
        self._obj_dadr = m.jnt_dofadr[obj_joint.id]
        self._finger_qadr = np.array(
            [m.jnt_qposadr[m.joint(f"panda_finger_joint{i}").id] for i in (1, 2)]
        )
        self._finger_dadr = np.array(
            [m.jnt_dofadr[m.joint(f"panda_finger_joint{i}").id] for i in (1, 2)]
        )
        self._obj_body = m.body("object").id
        self._obj_geom = m.geom("object").id
        self._tcp_site = m.site("tcp").id
        self._obj_site = m.site("object").id
        self._tcp_body = m.site_bodyid[self._tcp_site]
        self._sensor_adr = {m.sensor(i).name: m.sensor_adr[i] for i in range(m.nsensor)}
        self._arm_distance_adr = (
            [self._sensor_adr[f"{b}_object_distance"] for b in ARM_BODIES] if record else []
        )
        self._hand_distance_adr = (
            [self._sensor_adr[f"{b}_object_distance"] for b in HAND_BODIES]
            if pc.gate_from_hand
            else []
        )
        self._arm_range = m.jnt_range[[m.joint(j).id for j in ARM_JOINTS]]
        self._key_qpos = m.key_qpos[0].copy()
        self._vt_offset = m.key_mpos[0].copy()  # virtual table at Delta_R = 0
        self._home_q = self._key_qpos[self._arm_qadr]

        # Per-environment model parameters for randomization (allocated once).
        self._geom_friction = self.batch.expand("geom_friction")
        self._geom_size = self.batch.expand("geom_size")
        self._geom_rbound = self.batch.expand("geom_rbound")
        self._geom_aabb = self.batch.expand("geom_aabb")
        self._body_mass = self.batch.expand("body_mass")
        self._body_inertia = self.batch.expand("body_inertia")
        self._gainprm = self.batch.expand("actuator_gainprm")
        self._biasprm = self.batch.expand("actuator_biasprm")
        self._geom_conaffinity = self.batch.expand("geom_conaffinity")
        self._nominal = {
            "friction": m.geom_friction[self._obj_geom].copy(),
            "size": m.geom_size[self._obj_geom].copy(),
            "mass": m.body_mass[self._obj_body],
            "inertia": m.body_inertia[self._obj_body].copy(),
            "kp": m.actuator_gainprm[:7, 0].copy(),
            "kv": -m.actuator_biasprm[:7, 2].copy(),
        }

        n = num_envs
        self.stage = np.full(n, 3, dtype=int)
        self.delta_r = np.zeros(n)
        self.alpha = np.full(n, cfg.privileges.alpha_min)
        self.version = np.zeros(n, dtype=int)
        self._next = (3, 0.0, cfg.privileges.alpha_min, 0)
        self.force_in_stage1 = cfg.privileges.force_in_stage1
        self.goal = np.zeros((n, 3))
        self.half_size = np.tile(self._nominal["size"], (n, 1))
        self.step_count = np.zeros(n, dtype=int)
        self.prev_action = np.zeros((n, cfg.control.num_actions))
        self.finger_target = np.full(n, 0.04)
        self.tcp_prev = np.zeros((n, 3))
        self.target_pos = np.zeros((n, 3))  # the TCP target pose the actions move, m
        self.target_rot = np.tile(np.eye(3), (n, 1, 1))
        self.gate = np.zeros(n, dtype=bool)
        self.randomization_drawn: list[dict] = [{} for _ in range(n)]
        self.start_place = np.zeros(n, dtype=int)  # this episode's START_PLACES index
        self.demo_step = np.full(n, -1)  # a demo start's control step in its rollout, else -1
        self.succeeded = np.zeros(n, dtype=bool)  # a success seen this episode
        # contact_load() of the last reflex_window_steps control steps, N (ring buffer)
        self._loads = np.zeros((n, cfg.control.reflex_window_steps))
        self._pregrasp = (
            _pregrasp_starts(cfg)
            if help_starts and cfg.privileges.pregrasp_start_fraction > 0
            else {}
        )
        self._demos = None  # scripted demonstration states (the "demo" place)
        if self._pregrasp and cfg.privileges.pregrasp_demo_episodes:
            from privreal.tasks.scripted import demo_states  # it drives a BoxEnv: no cycle

            stage3 = cfg.replace(privileges=PrivilegeConfig())  # one cache entry per physics
            self._demos = demo_states(stage3, cfg.privileges.pregrasp_demo_episodes)
            if self._demos is not None:
                self.set_demo_steps(cfg.privileges.pregrasp_demo_steps)
        # When recording, the last step before any reset: arm+finger positions at every
        # physics step (N, substeps, 9), finger targets (N,) m, TCP and object positions (N, 3),
        # the arm's signed distance to the object (N,) m (capped at ARM_DISTANCE_CUTOFF_M).
        self.substep_qpos: np.ndarray | None = None
        self.step_start_qpos: np.ndarray | None = None  # record: robot qpos (N, 9) before it
        self.step_finger_target: np.ndarray | None = None
        self.step_tcp_pos: np.ndarray | None = None
        self.step_object_pos: np.ndarray | None = None
        self.step_arm_object_distance: np.ndarray | None = None
        self.reset(np.arange(n))

    @property
    def has_demos(self) -> bool:
        """Episodes may start at place "demo" (the task's scripted rollouts, when helped)."""
        return self._demos is not None

    @property
    def helped(self) -> np.ndarray:
        """(N,) bool: the current episode began from a pre-grasp start."""
        return self.start_place > 0

    # ----------------------------------------------------------------- privileges
    def set_privileges(self, stage: int, delta_r: float, alpha: float, version: int) -> None:
        """Privileges that environments get at their next reset."""
        self._next = (stage, delta_r, alpha, version)

    def set_demo_steps(self, steps: tuple[int, int] | list[int] | None) -> None:
        """Demo starts from the next resets on are drawn from the control steps [lo, hi) of
        the scripted rollouts (None: every step), a `pregrasp_demo_keep_share` of them from
        every step from lo on; refuses a window past the rollouts' ends."""
        at = self._demos.step
        lo, hi = steps if steps is not None else (0, at.max() + 1)
        rows = np.flatnonzero((at >= lo) & (at < hi))
        if len(rows) == 0:
            raise BadInput(
                f"pregrasp_demo_steps {steps}: the scripted demonstrations end by "
                f"step {at.max()}; give a range below that"
            )
        self._demo_rows = rows  # the states demo starts draw from
        self._demo_keep_rows = np.flatnonzero(at >= lo)  # ... and those the keep share does

    def force_active(self) -> np.ndarray:
        """Whether each env's stage has the virtual force (N,) bool."""
        return force_active(self.stage, self.force_in_stage1)

    def box_sliding_friction_n(self) -> np.ndarray:
        """Each env's box's sliding friction on the table, mu m g (N,) N, as drawn at its last
        reset: mu the larger of the box's and the table's sliding coefficients (MuJoCo's rule
        for a contact's friction). A push must exceed it to slide the box."""
        table = self.model.geom("table").id
        mu = np.maximum(
            self._geom_friction[:, self._obj_geom, 0], self.model.geom_friction[table, 0]
        )
        return mu * self._body_mass[:, self._obj_body] * -self.model.opt.gravity[2]

    def privilege_schedule(self) -> tuple[np.ndarray, np.ndarray]:
        """Each env's gate alpha (N,) and the virtual force's strength (N,) N at its curriculum
        alpha (`privileges.force_schedule`; whether its stage has the force is apart)."""
        pc = self.cfg.privileges
        return force_schedule(
            self.alpha,
            pc.force_max_n,
            pc.force_scales_with_alpha,
            pc.force_fade_alpha,
            pc.fade_shrinks_gate,
        )

    # ----------------------------------------------------------------- reset
    def reset(self, ids: np.ndarray) -> None:
        """Reset environments `ids` (sorted unique) with fresh randomization."""
        ids = np.asarray(ids, dtype=int)
        if len(ids) == 0:
            return
        self.batch.reset(
            ids=ids, keyframe=np.zeros(len(ids), dtype=int), stage=mujoco.mjtStage.mjSTAGE_NONE
        )
        stage, delta_r, alpha, version = self._next
        self.stage[ids], self.delta_r[ids], self.alpha[ids], self.version[ids] = (
            stage,
            delta_r,
            alpha,
            version,
        )
        self._randomize(ids)
        self._mocap[ids, 0] = self._vt_offset - np.array([0.0, 0.0, 1.0]) * delta_r
        self._geom_conaffinity[ids, self._obj_geom] = object_conaffinity(
            self.cfg.scene, real_table=delta_r == 0
        )
        g = self.cfg.goal
        self.goal[ids] = self.rng.uniform(
            [g.x_m[0], g.y_m[0], g.z_m[0]], [g.x_m[1], g.y_m[1], g.z_m[1]], size=(len(ids), 3)
        )
        self.step_count[ids] = 0
        self.prev_action[ids] = 0.0
        self.finger_target[ids] = 0.04
        self.start_place[ids] = 0
        self.demo_step[ids] = -1
        self.succeeded[ids] = False
        self._loads[ids] = 0.0
        if self._pregrasp:
            self._start_helped(ids, stage, delta_r)
        self._ctrl[ids, :7] = self._qpos[ids][:, self._arm_qadr]
        self._ctrl[ids, 7] = self.finger_target[ids]
        self._xfrc[ids] = 0.0
        self.batch.set_const(ids)
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self._hold_pose(ids)

    def _hold_pose(self, ids: np.ndarray) -> None:
        """After placing `ids`: the TCP target pose is where the TCP is, and it is at rest."""
        self.tcp_prev[ids] = self._site_xpos[ids, self._tcp_site]
        self.target_pos[ids] = self._site_xpos[ids, self._tcp_site]
        self.target_rot[ids] = self._site_xmat[ids, self._tcp_site].reshape(-1, 3, 3)

    def _start_helped(self, ids: np.ndarray, stage: int, delta_r: float) -> None:
        """Put a `pregrasp_start_fraction` of `ids` into a start place valid at this stage
        and delta_r (evenly over places but "demo", which gets `pregrasp_demo_share`, then
        over the place's box poses); of those, `pregrasp_closed_fraction` at the grasp pose
        with the fingers touching the box and commanded closed, the others open at one of
        the box pose's open-hand poses. Place "push" (stages 2 and 3: the hand must push)
        starts open. Place "setback" (stage 2 only, and only if the force may draw the box
        toward the hand: no `force_cone_deg`): the edge place's grasp pose, open, with the
        box set back along -y by U(`pregrasp_setback_m`). Place "demo" (stages 2 and 3): a
        state along one of the task's scripted rollouts (`_start_demo`; push-turn-grasp or
        tip-and-grasp). With `pregrasp_without_force`, the places but "setback" get stage
        3's rules in stage 2."""
        pc = self.cfg.privileges
        places = [
            p
            for p in self._pregrasp
            if (p != "through" or delta_r >= pc.pregrasp_through_min_delta_r_m)
            and (p != "push" or stage >= 2)
        ]
        if stage == 2 and "edge" in places and pc.force_cone_deg is None:
            places.append("setback")
        if stage >= 2 and self._demos is not None:
            places.append("demo")
        chosen = ids[self.rng.uniform(size=len(ids)) < pc.pregrasp_start_fraction]
        if not places or not len(chosen):
            return
        if "demo" in places and len(places) > 1:
            share = np.full(len(places), (1.0 - pc.pregrasp_demo_share) / (len(places) - 1))
            share[places.index("demo")] = pc.pregrasp_demo_share
            pick = self.rng.choice(len(places), size=len(chosen), p=share)
        else:  # even: the draws of runs without demo starts, as before them
            pick = self.rng.integers(len(places), size=len(chosen))
        for j, place in enumerate(places):
            sel = chosen[pick == j]
            if place == "demo":
                self._start_demo(sel)
            else:
                self._start_at(sel, place)
            self.start_place[sel] = START_PLACES.index(place)
            if stage == 2 and place != "setback" and pc.pregrasp_without_force:
                self.stage[sel] = 3  # stage 3's rules: no force (the table is the same)

    def _start_at(self, sel: np.ndarray, place: str) -> None:
        """Envs `sel` at one of `place`'s bank poses (see `_start_helped`)."""
        pc = self.cfg.privileges
        bank = self._pregrasp["edge" if place == "setback" else place]
        n = len(sel)
        box = self.rng.integers(len(bank.box_poses), size=n)
        closed = self.rng.uniform(size=n) < pc.pregrasp_closed_fraction
        open_q = np.array(
            [bank.open_q[b][self.rng.integers(len(bank.open_q[b]))] for b in box]
        ).reshape(n, 7)
        xy = bank.box_poses[box, :2]
        if place == "setback":
            closed[:], open_q = False, bank.grasp_q[box]
            xy = xy - np.outer(self.rng.uniform(*pc.pregrasp_setback_m, size=n), [0, 1])
        if bank.grasp_q is None:
            closed[:] = False
            q_arm = open_q
        else:
            q_arm = np.where(closed[:, None], bank.grasp_q[box], open_q)
        self._set_poses(sel, q_arm, xy, bank.box_poses[box, 2])
        grip = sel[closed]
        q = self._qpos[grip]
        q[:, self._finger_qadr] = self.half_size[grip, 2:3]  # each finger on the box
        self._qpos[grip] = q
        self.finger_target[grip] = 0.0  # as after a close command: squeezing

    def _start_demo(self, sel: np.ndarray) -> None:
        """Envs `sel` at states drawn uniformly from the scripted demonstrations (within the
        step window of `set_demo_steps`, or with `pregrasp_demo_keep_share` from every step
        from its start on), with the box size, mass, friction and actuator gains of the
        demonstration's draw, at rest."""
        d = self._demos
        k = self._demo_rows[self.rng.integers(len(self._demo_rows), size=len(sel))]
        share = self.cfg.privileges.pregrasp_demo_keep_share
        if share:  # without one, the draws are those of the runs before the keep share
            keep = np.flatnonzero(self.rng.random(len(sel)) < share)
            rows = self._demo_keep_rows
            k[keep] = rows[self.rng.integers(len(rows), size=len(keep))]
        self._set_object_params(sel, d.half_size[k], d.mass_kg[k], d.friction_scale[k])
        self._set_gains(sel, d.gain_scale[k])
        self._qpos[sel] = d.qpos[k]
        self._qvel[sel] = 0.0
        self.finger_target[sel] = d.finger_target[k]
        self.demo_step[sel] = d.step[k]

    def _randomize(self, ids: np.ndarray) -> None:
        """Named events; distributions in RandomizationConfig. Records what was drawn."""
        r = self.cfg.randomization
        k = r.scale()
        n = len(ids)
        u = lambda half, shape=(): self.rng.uniform(-half, half, size=(n, *shape))  # noqa: E731
        cx, cy, cyaw = r.object_pose_center
        xy = np.array([cx, cy]) + u(r.object_xy_m * k, (2,))
        yaw = cyaw + u(r.object_yaw_rad * k)
        size = self._nominal["size"] * (1.0 + u(r.object_size_rel * k, (3,)))
        mass_scale = 1.0 + u(r.object_mass_rel * k)
        friction_scale = 1.0 + u(r.friction_rel * k)
        gain_scale = 1.0 + u(r.actuator_gain_rel * k, (7,))
        offsets = u(r.joint_offset_rad * k, (7,))

        self._set_object_params(ids, size, self._nominal["mass"] * mass_scale, friction_scale)
        self._set_gains(ids, gain_scale)
        arm = np.clip(self._home_q + offsets, self._arm_range[:, 0], self._arm_range[:, 1])
        self._set_poses(ids, arm, xy, yaw)
        for row, i in enumerate(ids):
            self.randomization_drawn[i] = {
                "object_pose": [float(xy[row, 0]), float(xy[row, 1]), float(yaw[row])],
                "object_half_size_m": size[row].tolist(),
                "object_mass_kg": float(self._nominal["mass"] * mass_scale[row]),
                "friction_scale": float(friction_scale[row]),
                "actuator_gain_scale": gain_scale[row].tolist(),
                "initial_arm_q": arm[row].tolist(),
            }

    def _set_object_params(
        self,
        ids: np.ndarray,
        half_size: np.ndarray | None,
        mass_kg: np.ndarray | None,
        friction_scale: np.ndarray | None,
    ) -> None:
        """Per-env box half extents (n, 3) m, mass (n,) kg, friction scale (n,); None keeps."""
        g, b = self._obj_geom, self._obj_body
        if half_size is not None:
            self._geom_size[ids, g] = half_size
            self._geom_rbound[ids, g] = np.linalg.norm(half_size, axis=1)
            self._geom_aabb[ids, g, 3:] = half_size
            self.half_size[ids] = half_size
        if mass_kg is not None:
            self._body_mass[ids, b] = mass_kg
            self._body_inertia[ids, b] = (
                self._nominal["inertia"] * (mass_kg / self._nominal["mass"])[:, None]
            )
        if friction_scale is not None:
            self._geom_friction[ids, g] = self._nominal["friction"] * friction_scale[:, None]

    def _set_gains(self, ids: np.ndarray, gain_scale: np.ndarray) -> None:
        """Per-env arm actuator gains: the nominal kp and kv times `gain_scale` (n, 7)."""
        kp = self._nominal["kp"] * gain_scale
        self._gainprm[ids, :7, 0] = kp
        self._biasprm[ids, :7, 1] = -kp
        self._biasprm[ids, :7, 2] = -self._nominal["kv"] * gain_scale

    def _set_poses(
        self, ids: np.ndarray, arm_q: np.ndarray, xy: np.ndarray, yaw: np.ndarray
    ) -> None:
        """Arm joints (n, 7) rad and the box lying flat at (x, y) m with yaw rad, at rest."""
        n = len(ids)
        q = self._qpos[ids]
        q[:, self._arm_qadr] = arm_q
        o = self._obj_qadr
        q[:, o : o + 2] = xy
        q[:, o + 2] = TABLE_TOP_Z + self.half_size[ids, 2]
        q[:, o + 3 : o + 7] = np.stack(
            [np.cos(yaw / 2), np.zeros(n), np.zeros(n), np.sin(yaw / 2)], axis=1
        )
        self._qpos[ids] = q
        self._qvel[ids] = 0.0

    # ----------------------------------------------------------------- direct control
    def place(
        self,
        ids: np.ndarray,
        arm_q: np.ndarray,
        object_pose: np.ndarray,
        mass_kg: np.ndarray | None = None,
        friction_scale: np.ndarray | None = None,
        goal: np.ndarray | None = None,
        half_size: np.ndarray | None = None,
    ) -> None:
        """Reset `ids` to a given arm configuration (n, 7) rad and object pose (n, 3) as
        (x m, y m, yaw rad), with optional object mass (n,) kg, friction scale (n,), goal
        (n, 3) m and box half extents (n, 3) m."""
        ids = np.asarray(ids, dtype=int)
        self.reset(ids)
        self._set_object_params(ids, half_size, mass_kg, friction_scale)
        self._set_poses(ids, arm_q, object_pose[:, :2], object_pose[:, 2])
        self._ctrl[ids, :7] = arm_q
        if goal is not None:
            self.goal[ids] = goal
        self.batch.set_const(ids)
        self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self._hold_pose(ids)

    def physics_step(
        self,
        arm_targets: np.ndarray,
        finger_target: np.ndarray,
        arm_velocities: np.ndarray | None = None,
    ) -> None:
        """One physics step (no policy, no privileges) with joint targets (N, 7) rad and
        per-finger opening targets (N,) m: open-loop replay of a joint stream. With the
        stream's velocities (N, 7) rad/s the servos damp the velocity error, not the velocity
        (the position target leads by kv / kp x velocity), as a tracking controller does:
        without it the servo trails a moving target by 0.1 s."""
        if arm_velocities is not None:
            arm_targets = arm_targets + self._nominal["kv"] / self._nominal["kp"] * arm_velocities
        self._ctrl[:, :7] = arm_targets
        self._ctrl[:, 7] = finger_target
        self.batch.step(nstep=1, stage=mujoco.mjtStage.mjSTAGE_VEL)

    def servo_chatter(self, speed_rad_s: float = 0.3) -> np.ndarray:
        """(N,) bool, record mode only: in the last control step some arm joint's velocity
        changed sign between more than half of the pairs of consecutive physics steps, faster
        than `speed_rad_s` both times: a servo switching between its torque limits every
        step (as joints 1 and 3 did with 0.1 kg m^2 of armature, docs/RESULTS.md, 21)."""
        q = np.concatenate([self.step_start_qpos[:, None, :7], self.substep_qpos[:, :, :7]], 1)
        v = np.diff(q, axis=1) / self.cfg.scene.timestep_s  # (N, substeps, 7) rad/s
        fast = (np.abs(v[:, 1:]) > speed_rad_s) & (np.abs(v[:, :-1]) > speed_rad_s)
        flips = ((np.sign(v[:, 1:]) != np.sign(v[:, :-1])) & fast).sum(axis=1)
        return (2 * flips > v.shape[1] - 1).any(axis=1)

    def success(self) -> np.ndarray:
        """(N,) bool: physically valid success in the current state."""
        return self._success()

    def finger_q(self) -> np.ndarray:
        """(N, 2) m."""
        return self._qpos[:, self._finger_qadr]

    # ----------------------------------------------------------------- state
    def arm_q(self) -> np.ndarray:
        """(N, 7) rad."""
        return self._qpos[:, self._arm_qadr]

    def object_pos(self) -> np.ndarray:
        return self._qpos[:, self._obj_qadr : self._obj_qadr + 3]

    def tcp_pos(self) -> np.ndarray:
        return self._site_xpos[:, self._tcp_site]

    def _object_rot(self) -> np.ndarray:
        return self._site_xmat[:, self._obj_site].reshape(-1, 3, 3)

    def lowest_corner_z(self) -> np.ndarray:
        """z of the box's lowest corner, (N,) m: centre z - sum_i |R_zi| * half_i."""
        rot = self._object_rot()
        return self.object_pos()[:, 2] - np.sum(np.abs(rot[:, 2, :]) * self.half_size, axis=1)

    def pad_contacts(self) -> np.ndarray:
        """(N, 2) contact counts of the left and right finger pads with the object."""
        s = self._sensor
        return np.stack(
            [
                s[:, self._sensor_adr["leftfinger_pad_object"]],
                s[:, self._sensor_adr["rightfinger_pad_object"]],
            ],
            axis=1,
        )

    def hand_object_contact(self) -> tuple[np.ndarray, np.ndarray]:
        """Contacts of the hand and its fingers with the object: counts (N,) and the net force
        they exert on it (N, 3), N, world frame."""
        adr = self._sensor_adr["hand_object"]
        return self._sensor[:, adr], self._sensor[:, adr + 1 : adr + 4]

    def robot_table_contact(self) -> np.ndarray:
        """(N, 3) N: the net force of the robot's contacts with the (virtual) table and, in
        pivot-grasp, its walls, world."""
        adr = self._sensor_adr["robot_table"]
        force = self._sensor[:, adr + 1 : adr + 4]
        walls = self._sensor_adr.get("robot_walls")
        return force if walls is None else force + self._sensor[:, walls + 1 : walls + 4]

    def contact_load(self) -> np.ndarray:
        """(N,) N: the largest world-axis component of the robot-object (hand, fingers and
        arm) and robot-table (and walls) contact forces (what the reflex watches)."""
        adr = self._sensor_adr["robot_object"]
        robot = np.abs(self._sensor[:, adr + 1 : adr + 4]).max(axis=1)
        return np.maximum(robot, np.abs(self.robot_table_contact()).max(axis=1))

    def reflex_threshold(self) -> np.ndarray:
        """(N,) N: the contact load above which the reflex stops each env's robot, from the
        env's stage and alpha (PrivilegeConfig.reflex_relaxed_n); inf without a reflex."""
        real = self.cfg.control.reflex_force_n
        if real is None:
            return np.full(self.num_envs, np.inf)
        limit = np.full(self.num_envs, real)
        p = self.cfg.privileges
        if p.reflex_relaxed_n is not None:
            limit[self.stage == 1] = max(real, p.reflex_relaxed_n)
            s2 = self.stage == 2
            limit[s2] = np.maximum(real, p.reflex_relaxed_n * self.alpha[s2] / p.alpha_start)
        return limit

    def pads_hold(self) -> np.ndarray:
        """(N,) bool: both pads within GRASP_PAD_GAP_M of the object."""
        return np.all(self.pad_object_distance() < GRASP_PAD_GAP_M, axis=1)

    def box_resting(self) -> np.ndarray:
        """(N,) bool: the box's lowest corner within RESTING_GAP_M of the table top."""
        return self.lowest_corner_z() < TABLE_TOP_Z + RESTING_GAP_M

    def hand_object_distance(self) -> np.ndarray:
        """(N,) m: the smallest signed distance of the hand's and fingers' collision geoms to
        the object (negative: inside it), capped at the gate's widest distance. Only with
        PrivilegeConfig.gate_from_hand, whose sensors these are."""
        if not self._hand_distance_adr:
            raise RuntimeError("hand_object_distance needs PrivilegeConfig.gate_from_hand")
        return self._sensor[:, self._hand_distance_adr].min(axis=1)

    def pad_object_distance(self) -> np.ndarray:
        """(N, 2) signed distance of the left and right pad to the object, m (negative:
        inside it; capped at 1 cm)."""
        s = self._sensor
        return np.stack(
            [
                s[:, self._sensor_adr["leftfinger_pad_object_distance"]],
                s[:, self._sensor_adr["rightfinger_pad_object_distance"]],
            ],
            axis=1,
        )

    def observe(self, ids: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Policy (n, 60) and critic (n, 68) observations of `ids` (default all), fresh."""
        i = slice(None) if ids is None else ids
        q, v = self._qpos[i], self._qvel[i]
        od = self._obj_dadr
        tcp, obj = self._site_xpos[i, self._tcp_site], q[:, self._obj_qadr : self._obj_qadr + 3]
        tcp_rot = self._site_xmat[i, self._tcp_site].reshape(-1, 3, 3)
        obj_rot = self._site_xmat[i, self._obj_site].reshape(-1, 3, 3)
        parts = [
            q[:, self._arm_qadr],
            v[:, self._arm_dadr],
            q[:, self._finger_qadr],
            v[:, self._finger_dadr],
            tcp,
            tcp_rot[:, :, :2].reshape(-1, 6),
            obj,
            obj_rot[:, :, :2].reshape(-1, 6),
            v[:, od : od + 3],
            v[:, od + 3 : od + 6],
            self.goal[i],
            obj - tcp,
            self.goal[i] - obj,
            self.prev_action[i],
        ]
        obs = np.concatenate(parts, axis=1)
        noise = self.cfg.randomization.observation_noise * self.cfg.randomization.scale()
        if noise > 0:
            obs = obs + self.rng.normal(0.0, noise, size=obs.shape)
        critic = np.concatenate(
            [
                obs,
                np.minimum(self.pad_contacts()[i], 1.0),
                self.delta_r[i, None],
                self.alpha[i, None],
                self.gate[i, None].astype(float),
                np.eye(3)[self.stage[i] - 1],
            ],
            axis=1,
        )
        return obs, critic

    # ----------------------------------------------------------------- step
    def _ik_targets(self, action: np.ndarray) -> np.ndarray:
        """Joint targets (N, 7) rad toward the TCP target pose, by damped least squares.

        The action moves the target pose (it starts at the reset pose), which stays within
        max_lead_m / max_lead_rad of the TCP; the IK then corrects whatever the servo's lag
        left, so moving does not drift the hand's orientation."""
        c = self.cfg.control
        tcp, rot = self.tcp_pos(), self._site_xmat[:, self._tcp_site].reshape(-1, 3, 3)
        pos = np.clip(
            self.target_pos + action[:, 0:3] * c.pos_step_m, c.workspace_low_m, c.workspace_high_m
        )
        lead = pos - tcp
        pos = (
            tcp
            + lead * np.minimum(1.0, c.max_lead_m / (np.linalg.norm(lead, axis=1) + 1e-12))[:, None]
        )
        target_rot = rotvec_matrix(action[:, 3:6] * c.rot_step_rad) @ self.target_rot
        ahead = rotation_error(rot, target_rot)
        angle = np.linalg.norm(ahead, axis=1)
        over = angle > c.max_lead_rad
        if over.any():
            scaled = ahead[over] * (c.max_lead_rad / angle[over])[:, None]
            target_rot[over] = rotvec_matrix(scaled) @ rot[over]
        self.target_pos, self.target_rot = pos, target_rot
        jacp, jacr = self.batch.jac(np.full(self.num_envs, self._tcp_body), tcp)
        jac = np.concatenate([jacp, jacr], axis=1)[:, :, self._arm_dadr]  # (N, 6, 7)
        err = np.concatenate([pos - tcp, rotation_error(rot, target_rot)], axis=1)
        jjt = jac @ jac.transpose(0, 2, 1) + (c.ik_damping**2) * np.eye(6)
        dq = (jac.transpose(0, 2, 1) @ np.linalg.solve(jjt, err[:, :, None]))[:, :, 0]
        target = self.arm_q() + dq
        return np.clip(target, self._arm_range[:, 0], self._arm_range[:, 1])

    def step(self, action: np.ndarray) -> StepResult:
        """Advance every environment by one control step; done ones are reset.

        action: (N, 9), clipped here to [-1, 1] (rsl-rl does not clip).
        """
        cfg = self.cfg
        action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        self._ctrl[:, :7] = self._ik_targets(action)
        max_move = cfg.control.finger_speed_mps * self.dt  # per finger, m per control step
        goal_opening = np.where(action[:, 6] < 0.0, 0.0, 0.04)
        self.finger_target += np.clip(goal_opening - self.finger_target, -max_move, max_move)
        self._ctrl[:, 7] = self.finger_target

        p_obj, p_tcp = self.object_pos().copy(), self.tcp_pos().copy()
        v_obj = self._qvel[:, self._obj_dadr : self._obj_dadr + 3].copy()
        v_tcp = (p_tcp - self.tcp_prev) / self.dt
        pc = cfg.privileges
        gate_alpha, force_n = self.privilege_schedule()
        if pc.gate_over_top_m is None:
            p_gate = p_obj
        else:
            over_top = pc.gate_over_top_m * gate_alpha
            p_gate = nearest_box_point(p_tcp, p_obj, self._object_rot(), self.half_size, over_top)
        distance = np.linalg.norm(p_gate - p_tcp, axis=1)  # infinite over the top
        if pc.gate_from_hand:
            distance = np.where(np.isfinite(distance), self.hand_object_distance(), np.inf)
        self.gate = gate_open(distance, v_obj, v_tcp, gate_alpha, pc.delta_p_m, pc.delta_v_mps)
        if pc.gate_on_touch:  # the last substep's contacts
            self.gate |= (self.hand_object_contact()[0] > 0) & np.isfinite(distance)
        self.gate &= self.force_active()
        if pc.force_only_on_resting_box:
            self.gate &= self.box_resting() & ~self.pads_hold()
        push_dir = None  # any direction
        if pc.force_cone_deg is not None:
            push_dir = footprint_normal(p_tcp, p_obj, self._object_rot(), self.half_size)
        self._xfrc[:, self._obj_body, :3] = virtual_force(
            action[:, FORCE_ACTIONS], self.gate, force_n, push_dir, pc.force_cone_deg or 90.0
        )
        self.tcp_prev = p_tcp

        if self.record:
            robot = np.r_[self._arm_qadr, self._finger_qadr]  # arm joints then fingers
            self.step_start_qpos = self._qpos[:, robot].copy()
            rec = self.batch.rollout(cfg.control.substeps, record=("qpos",))
            self.substep_qpos = rec["qpos"][:, :, robot].copy()
            self.step_finger_target = self.finger_target.copy()
            self.batch.forward(stage=mujoco.mjtStage.mjSTAGE_VEL)
        else:
            self.batch.step(nstep=cfg.control.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self.step_count += 1

        success = self._success()
        first_success = success & ~self.succeeded  # the bonus is paid once per episode
        self.succeeded |= success
        pads = self.pad_contacts().copy()
        p_obj, p_tcp = self.object_pos(), self.tcp_pos()
        terms = rewards.weighted_terms(
            cfg.reward,
            self.dt,
            p_tcp=p_tcp,
            p_obj=p_obj,
            goal=self.goal,
            lowest_corner_z=self.lowest_corner_z(),
            table_z=TABLE_TOP_Z,
            action=action,
            prev_action=self.prev_action,
            dq_arm=self._qvel[:, self._arm_dadr],
            first_success=first_success,
        )
        reward = sum(terms.values())
        self.prev_action = action
        fell = p_obj[:, 2] < FALL_Z
        diverged = ~np.isfinite(self._qpos).all(axis=1)
        slot = (self.step_count - 1) % self._loads.shape[1]
        self._loads[np.arange(self.num_envs), slot] = self.contact_load()
        reflex = np.median(self._loads, axis=1) > self.reflex_threshold()
        terminated = fell | diverged | reflex  # not success: the policy is paid to hold the box
        truncated = (self.step_count >= self.max_steps) & ~terminated
        table_force = np.linalg.norm(self.robot_table_contact(), axis=1)
        finished_versions = self.version.copy()
        finished_place = self.start_place.copy()
        finished_demo_step = self.demo_step.copy()
        episode_success = self.succeeded.copy()
        if self.record:
            self.step_tcp_pos = self.tcp_pos().copy()
            self.step_object_pos = self.object_pos().copy()
            self.step_arm_object_distance = self._sensor[:, self._arm_distance_adr].min(axis=1)

        obs, critic = self.observe()  # terminal observation, before reset
        done = np.flatnonzero(terminated | truncated)
        if len(done):
            self.reset(done)
            obs[done], critic[done] = self.observe(done)
        return StepResult(
            obs,
            critic,
            np.nan_to_num(reward),
            terminated,
            truncated,
            success,
            episode_success,
            terms,
            self.gate.copy(),
            table_force,
            pads,
            finished_place,
            finished_demo_step,
            finished_versions,
            reflex,
        )

    def _success(self) -> np.ndarray:
        """Physically valid success: lifted to the goal, between both pads (not pressed into
        the box), all joints in limits."""
        s = self.cfg.success
        at_goal = np.linalg.norm(self.object_pos() - self.goal, axis=1) < s.goal_tolerance_m
        held = (self.pad_contacts() > 0).all(axis=1)
        q = self.arm_q()
        tol = s.joint_limit_tolerance_rad
        arm_ok = ((q >= self._arm_range[:, 0] - tol) & (q <= self._arm_range[:, 1] + tol)).all(1)
        fingers = self._qpos[:, self._finger_qadr]
        ft = s.finger_limit_tolerance_m
        fingers_ok = ((fingers >= -ft) & (fingers <= 0.04 + ft)).all(axis=1)
        lifted = self.lowest_corner_z() > TABLE_TOP_Z + self.cfg.reward.lift_height_m
        pads_out = (self.pad_object_distance() > -s.pad_penetration_m).all(axis=1)
        return at_goal & held & arm_ok & fingers_ok & lifted & pads_out


def rotation_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """0.5 * sum_i cur_i x tgt_i over the columns: the world-frame rotation vector (N, 3) rad
    from `current` (N, 3, 3) to `target` (N, 3, 3) or (3, 3) for small errors, pointing the
    right way (and shorter) for large ones."""
    target = np.broadcast_to(target, current.shape)  # cross() would take a (3, 3)'s rows
    return 0.5 * np.cross(current, target, axis=1).sum(axis=2)


def rotvec_matrix(v: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of rotation vectors (N, 3) rad (Rodrigues)."""
    angle = np.linalg.norm(v, axis=1)
    k = v / np.maximum(angle, 1e-12)[:, None]
    skew = np.zeros((len(v), 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    skew = skew - skew.transpose(0, 2, 1)
    sin, cos = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + sin * skew + (1.0 - cos) * skew @ skew


def _yaw_rot(yaw: np.ndarray) -> np.ndarray:
    """Rotations about z, (n, 3, 3), for yaw angles (n,) rad."""
    return rotvec_matrix(np.column_stack([np.zeros_like(yaw), np.zeros_like(yaw), yaw]))


def _x_rot(angle: np.ndarray) -> np.ndarray:
    """Rotations about x, (n, 3, 3), for angles (n,) rad."""
    return rotvec_matrix(np.column_stack([angle, np.zeros_like(angle), np.zeros_like(angle)]))


def _push_offsets(pc, rng: np.random.Generator, nb: int, npose: int) -> np.ndarray:
    """TCP offsets (nb, npose, 3) m from the centre of the box's -y face at mid-height, in
    the box's frame: sideways U(+-push_side), back U(push_back), up U(push_up)."""
    return np.stack(
        [
            rng.uniform(-pc.pregrasp_push_side_m, pc.pregrasp_push_side_m, size=(nb, npose)),
            -rng.uniform(*pc.pregrasp_push_back_m, size=(nb, npose)),
            rng.uniform(*pc.pregrasp_push_up_m, size=(nb, npose)),
        ],
        axis=-1,
    )


def _pregrasp_offsets(pc, rng: np.random.Generator, nb: int, npose: int) -> np.ndarray:
    """TCP offsets (nb, npose + 1, 3) m from the grasp point, in the box frame (x along the
    box, y out of its +y end, z up): the grasp point itself, then npose open-hand candidates,
    half around the box already (`pregrasp_at_*`), half on the way from the start
    (`pregrasp_approach_*`: sideways up to `pregrasp_approach_side_m` at the start height,
    shrinking to 0 at the grasp height)."""
    half = npose // 2
    at = np.stack(
        [
            np.zeros((nb, half)),
            rng.uniform(*pc.pregrasp_at_back_m, size=(nb, half)),
            rng.uniform(*pc.pregrasp_at_up_m, size=(nb, half)),
        ],
        axis=-1,
    )
    up = rng.uniform(*pc.pregrasp_approach_up_m, size=(nb, npose - half))
    side = pc.pregrasp_approach_side_m * up / pc.pregrasp_approach_up_m[1]
    approach = np.stack(
        [
            rng.uniform(-1.0, 1.0, size=up.shape) * side,
            rng.uniform(*pc.pregrasp_approach_back_m, size=up.shape),
            up,
        ],
        axis=-1,
    )
    return np.concatenate([np.zeros((nb, 1, 3)), at, approach], axis=1)


@functools.lru_cache(maxsize=4)
def _pregrasp_starts(cfg: TaskConfig) -> dict[str, StartPlace]:
    """Start places -> their banks of pre-grasp starts, solved once by IK.

    place: "through" (the box around the pose centre, the lower finger below the table
    top), "edge" (the box overhanging the +y table edge) or "push" (the box around the
    pose centre or part of the way from there to the edge place, the hand pointing
    down behind it, turned back toward the side grasp when high). Per place,
    PREGRASP_BOX_POSES box poses drawn like an ordinary start's (x, y, yaw; at the edge
    only x, yaw at half the range), each with PREGRASP_POSES open-hand candidates
    (`PrivilegeConfig`): around a side grasp of the box's +y end, or behind its -y face
    at "push"; the unreachable ones and the ones touching the box or the (virtual)
    table dropped. The same banks for every seed and env: cached per process, read only."""
    pc = cfg.privileges
    model = build_model(cfg.scene)
    vt_offset = model.key_mpos[0]  # virtual table at Delta_R = 0
    r, k = cfg.randomization, cfg.randomization.scale()
    cx, cy, _ = r.object_pose_center
    half_y, half_z = cfg.scene.box_size_m[1] / 2, cfg.scene.box_size_m[2] / 2
    rng = np.random.default_rng(0)  # the same bank for every seed
    push_rng = np.random.default_rng([0, 1])  # push progress and unturn: own stream
    nb, npose = PREGRASP_BOX_POSES, PREGRASP_POSES
    places = {"through": pc.pregrasp_through_min_delta_r_m, "push": 0.0}
    edge = cfg.scene.table_center_xy[1] + cfg.scene.table_half_xy[1]
    if not cfg.scene.walls:  # walls keep the box from overhanging
        places["edge"] = 0.0
    starts = {}
    for place, delta_r in places.items():
        u = lambda half, shape=(): rng.uniform(-half, half, size=(nb, *shape))  # noqa: E731
        if place == "edge":
            yaw = u(r.object_yaw_rad * k / 2)
            y = edge + pc.pregrasp_overhang_m - np.cos(yaw) * half_y
            xy = np.stack([cx + u(r.object_xy_m * k), y], axis=1)
        else:
            xy = np.array([cx, cy]) + u(r.object_xy_m * k, (2,))
            yaw = u(r.object_yaw_rad * k)
        if place == "push" and not cfg.scene.walls:  # part of the way to the edge place
            progress = push_rng.uniform(*pc.pregrasp_push_progress, size=nb)
            edge_y = edge + pc.pregrasp_overhang_m - np.cos(yaw) * half_y
            xy[:, 1] += progress * np.maximum(edge_y - xy[:, 1], 0.0)
        boxes = np.column_stack([xy, yaw])
        if place == "push":  # from the -y face's centre; no grasp pose
            offsets = _push_offsets(pc, rng, nb, npose)
            local = offsets + [0.0, -half_y, 0.0]
            hand_yaw = np.repeat(yaw[:, None], npose, axis=1)
            height = offsets[:, :, 2] / pc.pregrasp_push_up_m[1]
            unturn = pc.pregrasp_push_unturn_rad * height * push_rng.uniform(size=height.shape)
            turn = np.pi / 2 - unturn
        else:  # from the grasp point, 2.5 cm deep; the grasp pose first
            offsets = _pregrasp_offsets(pc, rng, nb, npose)
            local = offsets + [0.0, half_y - 0.025, 0.0]
            # The hand turns with the box at the grasp and back to the start's at its
            # height, and toward pointing down by up to the approach turn there.
            height = offsets[:, :, 2] / pc.pregrasp_approach_up_m[1]
            hand_yaw = yaw[:, None] * (1.0 - height)
            turn = pc.pregrasp_approach_turn_rad * height * rng.uniform(size=height.shape)
        rot = _yaw_rot(yaw)  # (nb, 3, 3)
        centre = np.column_stack([xy, np.full(nb, TABLE_TOP_Z + half_z)])
        targets = centre[:, None] + np.einsum("bij,bpj->bpi", rot, local)
        hand_rots = _yaw_rot(hand_yaw.reshape(-1)) @ _x_rot(turn.reshape(-1)) @ SIDE_GRASP_ROT
        shape = offsets.shape[:2]
        q, reached, touches = _start_qs(
            model,
            targets.reshape(-1, 3),
            hand_rots,
            np.repeat(boxes, shape[1], axis=0),
            vt_offset - [0.0, 0.0, delta_r],
            cfg.control.ik_damping,
        )
        q, reached, touches = (
            q.reshape(*shape, 7),
            reached.reshape(shape),
            touches.reshape(shape),
        )
        valid = reached & ~touches
        if place == "push":
            keep = valid.any(axis=1)
            grasp_q, open_q, open_valid = None, q, valid
        else:
            valid[:, 0] = reached[:, 0]  # the grasp pose's open fingers touch the box
            keep = valid[:, 0] & (valid[:, 1:].sum(axis=1) > 0)  # a grasp and an open pose
            grasp_q, open_q, open_valid = q[keep, 0], q[:, 1:], valid[:, 1:]
        starts[place] = StartPlace(
            box_poses=boxes[keep],
            grasp_q=grasp_q,
            open_q=[open_q[b][open_valid[b]] for b in np.flatnonzero(keep)],
        )
    return starts


def _start_qs(
    model: mujoco.MjModel,
    targets: np.ndarray,
    rots: np.ndarray,
    boxes: np.ndarray,
    virtual_table_pos: np.ndarray,
    damping: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arm joints (M, 7) rad with the TCP at `targets` (M, 3) m in the orientations `rots`
    (M, 3, 3) (columns in world), and (M,) bools: whether each was reached (2 mm, 1 deg),
    and whether the robot, fingers open, touches the box lying at `boxes` (M, 3) (x m, y m,
    yaw rad) or the virtual table (and its walls) at `virtual_table_pos` (3,) m. Damped least
    squares from the start pose, all at once."""
    n = len(targets)
    batch = mujoco.batch.Batch(model, n, 2, persistent=False)
    qpos, site_xpos, site_xmat = (
        batch.bind("qpos"),
        batch.bind("site_xpos"),
        batch.bind("site_xmat"),
    )
    batch.reset(keyframe=np.zeros(n, dtype=int), stage=mujoco.mjtStage.mjSTAGE_NONE)
    tcp = model.site("tcp").id
    lo, hi = model.jnt_range[:7, 0], model.jnt_range[:7, 1]
    for _ in range(60):
        batch.forward(stage=mujoco.mjtStage.mjSTAGE_POS)
        p, rot = site_xpos[:, tcp], site_xmat[:, tcp].reshape(-1, 3, 3)
        err = np.concatenate([targets - p, rotation_error(rot, rots)], axis=1)
        jacp, jacr = batch.jac(np.full(n, model.site_bodyid[tcp]), p)
        jac = np.concatenate([jacp, jacr], axis=1)[:, :, :7]
        jjt = jac @ jac.transpose(0, 2, 1) + damping**2 * np.eye(6)
        dq = (jac.transpose(0, 2, 1) @ np.linalg.solve(jjt, err[:, :, None]))[:, :, 0]
        qpos[:, :7] = np.clip(qpos[:, :7] + dq, lo, hi)
    q = qpos[:, :7].copy()
    reached = (np.linalg.norm(err[:, :3], axis=1) < 2e-3) & (
        np.linalg.norm(err[:, 3:], axis=1) < np.radians(1.0)
    )
    touches = np.zeros(n, dtype=bool)
    data = mujoco.MjData(model)
    names = ("object", "virtual_table", "virtual_walls")  # no walls in push-grasp: id -1
    fixed = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in names} - {-1}
    obstacles = {g for g in range(model.ngeom) if model.geom_bodyid[g] in fixed}
    fixed.add(0)
    obj = model.jnt_qposadr[model.joint("object").id]
    for i in np.flatnonzero(reached):
        mujoco.mj_resetDataKeyframe(model, data, 0)
        data.qpos[:7] = q[i]
        x, y, yaw = boxes[i]
        data.qpos[obj : obj + 2] = x, y
        data.qpos[obj + 3 : obj + 7] = np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)
        data.mocap_pos[0] = virtual_table_pos
        mujoco.mj_forward(model, data)
        for c in data.contact[: data.ncon]:
            pair = {c.geom1, c.geom2}
            bodies = {model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]}
            if pair & obstacles and not bodies <= fixed:
                touches[i] = True
                break
    return q, reached, touches
