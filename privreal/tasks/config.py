"""Typed task configuration, built by factory functions (`task_config("push-grasp")`).

Every number has its unit in its name or comment. The resolved configuration is written
into every checkpoint and artifact (`to_dict`) and rebuilt from there (`from_dict`).
"""

import dataclasses
import math
from typing import Any

from privreal.errors import BadInput
from privreal.sim.scene import SceneConfig

TASKS = ("push-grasp", "pivot-grasp")
# The tasks' start configuration, rad: the TCP 21 cm above the table at (0.5, 0), the hand
# already turned for a side grasp (approach -y, fingers closing vertically; the hand body
# then reaches 11 cm below the TCP, so 4 cm above the box). Starting pointing down left a
# 90 deg wrist turn for exploration to find (docs/RESULTS.md).
SIDE_GRASP_HOME_Q = (0.3659, 0.5179, 0.0718, -2.0602, -1.2191, 1.3187, 1.8444)
CURRICULUM_MODES = ("full", "no-stage1", "no-stage2", "none")
RANDOMIZATION_LEVELS = ("none", "default", "strong")

FORCE_ACTIONS = slice(7, 9)  # the action entries of the virtual force (ControlConfig)


@dataclasses.dataclass(frozen=True)
class ControlConfig:
    """Action space: moves of a TCP target pose, tracked by damped least squares IK.

    Action layout (9,), each entry clipped to [-1, 1] by the env:
      [0:3] moves the TCP target position by a * pos_step_m this control step, world frame,
            m; the target is kept inside the workspace box [workspace_low_m,
            workspace_high_m] and within max_lead_m of the TCP;
      [3:6] turns the TCP target orientation by the rotation vector a * rot_step_rad, world
            frame, kept within max_lead_rad of the TCP's;
      [6]   gripper: close if a < 0, else open (IsaacLab's binary gripper); the per-finger
            opening target moves to 0 or 0.04 m at finger_speed_mps;
      [7:9] virtual force on the object in world x, y, times `force_max_n` (stage 2 only;
            a vector longer than 1 is scaled to length 1).

    The target pose starts at the reset pose, so a = 0 holds it and any start state (e.g. a
    pre-grasp start with the hand turned 90 deg) is stable under a neutral policy; absolute
    pose targets pulled every such start back to their zero (docs/RESULTS.md). IK tracks the
    target, so the servo's lag does not drift the hand: with increments from the measured
    pose, 45 steps of translation turned the hand by 0.75 rad. The gripper is binary because
    an opening increment left closing to a random walk of about 1 mm per step, which
    exploration did not turn into a grasp (docs/RESULTS.md). At |a| = 1 the hand moves 6 mm
    per 40 ms step (0.16 m/s) or turns 0.035 rad (0.9 rad/s). The steps are small so that
    the policy's own exploration noise (std 0.5) leaves a grasp possible: a scripted close-
    and-lift from open starts around the box succeeded from 69 % of 64 starts without noise
    and 0 % with it at the earlier 5 cm / 0.3 rad increments, and 64 % and 38 % here
    (docs/RESULTS.md).
    """

    substeps: int = 8  # physics steps per control step: 8 x 5 ms = 25 Hz control
    pos_step_m: float = 0.02  # per axis at |a| = 1
    rot_step_rad: float = 0.05  # rotation vector per axis at |a| = 1
    max_lead_m: float = 0.02  # the target pose stays this close to the TCP
    max_lead_rad: float = 0.1
    workspace_low_m: tuple[float, float, float] = (0.2, -0.45, -0.3)  # table edges +- 0.25
    workspace_high_m: tuple[float, float, float] = (0.8, 0.45, 0.5)
    ik_damping: float = 0.05
    finger_speed_mps: float = 0.05  # per finger; the Franka Hand closes at <= 0.1 m/s width
    # The reflex: the real robot stops (cartesian_reflex) when its external force passes the
    # collision threshold, libfranka's default 20 N per axis (examples_common.cpp,
    # setDefaultBehavior). The episode ends when the hand-object or robot-table contact force,
    # its largest world axis, has a median above reflex_force_n over the last
    # reflex_window_steps control steps (sampled once per step): a press that lasts, not an
    # impact (a box sliding into the hand at 0.2 m/s peaks above 20 N; the sim's contact
    # impulses are sharper than the robot's filtered estimate). None: no reflex.
    reflex_force_n: float | None = 20.0
    reflex_window_steps: int = 5

    @property
    def num_actions(self) -> int:
        return 9


@dataclasses.dataclass(frozen=True)
class RewardConfig:
    """IsaacLab lift weights; every term except the bonus is multiplied by the control dt."""

    reach: float = 1.0
    reach_std_m: float = 0.1
    lift: float = 15.0
    lift_height_m: float = 0.04  # the box's lowest corner above the table top
    goal_coarse: float = 16.0
    goal_coarse_std_m: float = 0.3
    goal_fine: float = 5.0
    goal_fine_std_m: float = 0.05
    action_rate: float = -1e-4
    joint_vel: float = -1e-4
    success_bonus: float = 10.0  # once, at an episode's first success (not multiplied by dt)


@dataclasses.dataclass(frozen=True)
class SuccessConfig:
    """A success is physically valid: at the goal, held between both pads, within limits."""

    goal_tolerance_m: float = 0.05
    joint_limit_tolerance_rad: float = 0.01
    finger_limit_tolerance_m: float = 0.001
    pad_penetration_m: float = 0.004  # a scripted grasp holds at 0.6 mm; a wedged box 5-9 mm


@dataclasses.dataclass(frozen=True)
class PrivilegeConfig:
    """The two privileges and the curriculum that removes them (paper's Algorithm 1).

    The gate B(x) is open iff ||p_obj - p_tcp|| < delta_p_m * alpha and
    ||v_obj - v_tcp|| < delta_v_mps * alpha. The paper gives 10 and 5 without units. With
    delta_p = 1 m the gate stayed open over the whole workspace down to alpha 0.1, and stage 2
    learned to wait at the grasp side while the force alone pushed the box; from alpha ~0.5
    the force no longer moved most boxes, and the hand had never learned to push
    (docs/RESULTS.md). With 0.3 m the gate binds from the start of stage 2: at alpha 0.85 it
    admits the start pose (TCP 18 cm from the box's centre, 25.5 cm), at 0.45 only a hand
    within 13.5 cm (beside the box, or behind it pushing), from about 0.2 not even a hand
    pushing behind the -y face (about 6 cm), and at the floor 0.06 only a hand 1.8 cm from the
    centre. The velocity term (0.25 m/s x alpha, 0.21 m/s at the start of stage 2, a little
    above the hand's 0.16 m/s) lets the force move the box only about as fast as a hand can
    follow it: with 2 m/s it bound only once the box was flying, and the force at full threw
    the box off the table in 0.44 s (1.5 m/s), as it did in 61 of 64 of the stage-2 policy's
    ordinary episodes (docs/RESULTS.md, section 8). The force scales with alpha too, so its role
    shrinks by x14 before stage 3 removes it.
    """

    delta_r_start_m: float = 0.3
    delta_r_step_m: float = 0.1
    alpha_start: float = 0.85
    alpha_decay: float = 0.9
    alpha_min: float = 0.06
    delta_p_m: float = 0.3
    delta_v_mps: float = 0.25
    # The force's largest magnitude in any direction (N), times alpha with
    # force_scales_with_alpha: above the nominal box's sliding friction (~3 N), below tipping
    # it (~7 N). Before session 28 a diagonal action got sqrt(2) of it (docs/RESULTS.md,
    # section 25).
    force_max_n: float = 6.0
    force_scales_with_alpha: bool = True
    # None: the gate's distance is from the TCP to the box's centre. A value h (m): from the
    # TCP to the box's nearest point, and the gate stays shut while the TCP is more than
    # h x alpha above the box's top. The centre's gate admits a hand hovering over the box
    # (the stage-2 policy's, 3-4 cm over its top, was there in 0.92 of its gate-open steps)
    # as long as it admits a hand pushing beside it; h x alpha brings the hover down, beside
    # the box, as alpha falls (0: only below the top). docs/RESULTS.md, section 12. 0.12 is
    # the shipped policy's (sessions 27-30).
    gate_over_top_m: float | None = 0.12
    # None: gate and force follow alpha down to alpha_min, then stage 3. A value a (between
    # alpha_min and alpha_start, with force_scales_with_alpha off): below alpha a the gate's
    # thresholds stay where they are at a, and the force fades as force_max_n x alpha / a,
    # so the promotions from a to alpha_min take the force's strength away from a hand the
    # gate already holds at the box's side (a = 0.06, alpha_min = 0.01: 6 N -> 1 N, where
    # sliding the nominal box takes about 3 N). The gate alone at its floor handed over to
    # stage 3 a hand that waited for the force (docs/RESULTS.md, sections 12-13).
    force_fade_alpha: float | None = None
    # On (with force_fade_alpha): below alpha a the gate's distance and velocity thresholds go
    # on shrinking with alpha while the force fades, so with gate_on_touch it is the touch
    # that keeps the force, not a hand waiting within the floor's 1.8 cm and 1.5 cm/s (with
    # the thresholds held the force and the hand pushed together for 0.03-0.06 of the box's
    # travel). Off by default: shrinking them by one level cost 0.1-0.2 of stage-2 success
    # without the hand taking over the push (docs/RESULTS.md, sections 13-14).
    fade_shrinks_gate: bool = False
    # On: the gate also opens while the hand or a finger touches the box (and, with
    # gate_over_top_m, the TCP is within its allowance over the box's top), whatever the
    # distance and velocity terms say. At the floor those terms shut the gate on a hand
    # pushing the box (its TCP 2.5-3.1 cm from the face it pushes, the box chattering at
    # +-8 cm/s) and admit one hovering beside it, so the force never acted with the hand on
    # the box (docs/RESULTS.md, section 13).
    gate_on_touch: bool = False
    # On: the gate's distance is the hand's (housing and fingers, their collision boxes)
    # signed distance to the box, not the TCP's. A hand pushing the box has its TCP 2.5-3.1
    # cm from the face it pushes, beyond the floor's 1.8 cm, while its fingers touch it
    # (docs/RESULTS.md, section 13); this distance admits the pushing hand at every alpha
    # (the velocity term still shuts the gate on most pushing steps at the floor: 0.95 of
    # them; gate_on_touch opens it on contact; section 15). With gate_over_top_m the TCP's
    # height allowance over the box's top still applies.
    gate_from_hand: bool = False
    force_in_stage1: bool = False
    # Set (N): the reflex is relaxed like the other privileges. Its threshold is this value in
    # stage 1 and reflex_relaxed_n x alpha / alpha_start in stage 2, never below
    # ControlConfig.reflex_force_n, which stage 3 (and every start under stage 3's rules) has.
    # At full strength from the stage-2 switch on, the reflex ended 0.88-0.99 of the fresh
    # run's ordinary episodes about a second in (its stage-1 grasp passes the housing through
    # the real table, or lands it on the box), and none succeeded in 10M steps of stage 2
    # (docs/RESULTS.md, sections 11 and 22). A hand its servos press down on the box loads
    # 250-270 N; 300 N lets that run in stage 1 and reaches 21 N at alpha_min 0.06. Branched
    # with 300 N in stage 1, stage 1 learned faster, but in stage 2 ordinary success still
    # fell to 0 (the stage-1 grasp goes through the table), and the pressing it learned ends
    # every episode under stage 3's reflex (section 22). None (default): the real threshold
    # in every stage.
    reflex_relaxed_n: float | None = None
    # Set: the force pushes like a contact, only through a cone of this half-angle (deg,
    # 0-90] around the normal of the box's side nearest the TCP in x-y (`footprint_normal`),
    # none with the TCP over the box, so that it only adds to a push the hand could make from
    # where it is; it rules out the "setback" starts. None (default): any direction, which
    # lets a hand waiting beyond the box's end have it pushed toward the edge (docs/RESULTS.md,
    # section 16). Session 7's `force_push_only` (12.6M steps, stage 2 never succeeded from an
    # ordinary start) was a 90 deg cone about the TCP-to-centre line, exempt over the centre.
    force_cone_deg: float | None = None
    # On: the force acts only on a box resting on the table (lowest corner under 1 cm above
    # the top) and not held (both finger pads within 3 mm): a pushing aid, never a hold.
    # Without it the stage-2 policy let the force press the box into its closed fingers (in
    # every held step the gate was open, 2.0 N toward the TCP; cut while held, stage-2
    # success fell from 0.53 to 0). With the hold cut alone it learned to carry the box on
    # the back of the hand, the force pressing it there (docs/RESULTS.md, section 7).
    force_only_on_resting_box: bool = True
    # Start-state help for training (off by default; `privreal train --pregrasp-fraction`):
    # this fraction of a training env's resets starts with the open hand turned 90 deg for a
    # side grasp of the box's +y end (fingers closing vertically), the box drawn like an
    # ordinary start's (a bank of poses). The TCP is placed from the grasp point (2.5 cm
    # deep, mid-height), in the box's frame: half the poses around the box already (back
    # along +y by U(at_back), up by U(at_up) m: close and lift), half on the way from the
    # ordinary start (back by U(approach_back), over the box included; up by U(approach_up)
    # to the start's height; sideways by up to approach_side m at that height, 0 at the
    # grasp's). The hand's yaw follows the box's at the grasp height and the start's at the
    # start height. With starts only beyond the box's end, the policy never learned the way
    # from the ordinary start over the box (docs/RESULTS.md). Places: "edge" (box
    # overhanging the +y table edge by pregrasp_overhang_m, hand beyond the edge: valid in
    # every stage; push-grasp only) and "through" (the lower finger below the table top:
    # only while the virtual table is >= pregrasp_through_min_delta_r_m below it). A
    # pregrasp_closed_fraction of them start at the grasp point with the fingers closed on
    # the box instead: with open hands only, the policy never closed (docs/RESULTS.md); with
    # closed ones only, it closed everywhere. Such episodes train the policy but never
    # count for the curriculum, and evaluation (`play`, `distill`) never uses them.
    pregrasp_start_fraction: float = 0.0
    pregrasp_closed_fraction: float = 1 / 3
    pregrasp_overhang_m: float = 0.04
    pregrasp_through_min_delta_r_m: float = 0.1
    pregrasp_at_back_m: tuple[float, float] = (0.0, 0.02)
    pregrasp_at_up_m: tuple[float, float] = (0.0, 0.005)
    pregrasp_approach_back_m: tuple[float, float] = (-0.1, 0.1)
    pregrasp_approach_up_m: tuple[float, float] = (0.0, 0.18)  # the start TCP's height
    pregrasp_approach_side_m: float = 0.08  # the ordinary start's box x range
    # Stage 2 only, and only without `force_cone_deg`: place "setback", the hand open at the
    # edge place's grasp pose and the box set back along -y by U(setback) m (0.32: to the far
    # side of an ordinary start), for the virtual force to push into the hand. Without it,
    # stage 2 learned to push the box to the edge but kept the hand on top of it, pressing it
    # down (docs/RESULTS.md).
    pregrasp_setback_m: tuple[float, float] = (0.0, 0.32)
    # Stage 2: pre-grasp starts other than "setback" get stage 3's rules (no virtual force),
    # so they teach the grasp and the push that stage 3 needs. With the force, they were
    # solved by the force drawing the box to the hand: by iteration 7950, in stage 3, the
    # open starts near the grasp went from 4 of 7 to 0 of 7 (docs/RESULTS.md). Only ordinary
    # starts, the ones the curriculum counts, keep it.
    pregrasp_without_force: bool = True
    # Stages 2 and 3, both tasks: place "push", the box drawn like an ordinary start's and the
    # open hand pointing down (fingers along the box's y) behind its -y face, back by
    # U(push_back) m from the face, sideways by up to push_side m, up by U(push_up) m from
    # mid-height. Turned for the side grasp the hand is 20 cm tall around the TCP and cannot
    # push a 6 cm box over the real table; pointing down it can (docs/RESULTS.md).
    pregrasp_push_back_m: tuple[float, float] = (0.05, 0.1)
    pregrasp_push_side_m: float = 0.03
    pregrasp_push_up_m: tuple[float, float] = (0.0, 0.12)
    # A reverse curriculum over the push, as a start distribution: a push start's box is
    # U(push_progress) of the way along +y from its ordinary draw to the edge place's pose
    # (1: already overhanging), so some pushes are short enough for the lift reward to be
    # found after them. From ordinary-start boxes only (0, 0), 2,800 push episodes in stage 3
    # never taught the hand to push; with (0, 1), about 6,000 did not either (docs/RESULTS.md).
    pregrasp_push_progress: tuple[float, float] = (0.0, 1.0)
    # Push starts above mid-height turn back toward the side grasp (the ordinary start's
    # orientation) by U(0, 1) x this angle x their share of push_up's top, rad: the way from
    # the ordinary start to pointing down behind the box.
    pregrasp_push_unturn_rad: float = math.pi / 2
    # The open poses around the side grasp ("through", "edge") turn toward pointing down by
    # U(0, 1) x this angle about the box's x axis x their share of the start height (none at
    # the grasp's), rad: the way back from a push to the side grasp.
    pregrasp_approach_turn_rad: float = math.pi / 2
    # Stages 2 and 3: place "demo", a state drawn uniformly along the successful rollouts
    # of the task's script (`tasks/scripted.py`, stage 3: push-turn-grasp; pivot-grasp's
    # tip-and-grasp) from this many ordinary starts (0: no such place), at rest, with the
    # box and gains of that rollout's draw. A reverse curriculum along a whole solution,
    # ordinary start included: the place-by-place starts above taught the links near the
    # grasp (closed 12/12, open near 3/7) but never the one from the push to the side grasp.
    # In 22M steps (session 9, at a learning rate of 1e-5 and then 1e-4) the policy still
    # succeeded only from the script's last 75-100 steps, as before them (docs/RESULTS.md
    # section 6).
    pregrasp_demo_episodes: int = 64
    # The share of pre-grasp starts at "demo" where it is valid; the other places share the
    # rest evenly (as at 1/4 in stage 2, session 9's first 10M steps: same demo success).
    pregrasp_demo_share: float = 0.5
    # Set (lo, hi): demo starts only from the control steps [lo, hi) of their rollouts, to
    # train where the policy stops finishing them (the rollouts go down behind the box at
    # steps 50-69 and push at 70-110; the policy finished 0.29-0.38 of the starts from
    # 100-149, none from 50-99: docs/RESULTS.md, sections 17-18). None: all steps.
    pregrasp_demo_steps: tuple[int, int] | None = None
    # Stages 2-3: when demo starts from the window's front half succeed above
    # demo_advance_rate over a success_window of them, the window above moves this many steps
    # earlier (its width kept, its start not below 0): a reverse curriculum toward the
    # ordinary start, its window kept in the curriculum's state. The front half decides: over
    # the whole window, success at its easy end moved it while the front half stood at 0.10-
    # 0.17 (docs/RESULTS.md section 18). 0: the window stays where it is. The rate is chosen:
    # training's demo starts over every step succeeded 0.36-0.43 of the time, where the
    # deterministic policy finished everything from step 250 on (section 17).
    pregrasp_demo_advance_steps: int = 0
    pregrasp_demo_advance_rate: float = 0.4
    # The share of demo starts drawn from every step from the window's start to the
    # rollouts' end instead of from the window, so that the steps a moving window has left
    # stay trained: the sliding window forgot them (success from steps 125-149 fell from 0.88
    # to 0.33 once it had passed them, docs/RESULTS.md section 18). 0: all from the window.
    pregrasp_demo_keep_share: float = 0.0
    success_threshold: float = 0.7
    success_window: int = 256  # finished episodes per decision; reset after each change

    def __post_init__(self):
        if self.force_fade_alpha is not None and self.force_scales_with_alpha:
            raise BadInput(
                "force_fade_alpha needs force_scales_with_alpha off: set it false, or drop the fade"
            )
        if self.fade_shrinks_gate and self.force_fade_alpha is None:
            raise BadInput("fade_shrinks_gate needs force_fade_alpha: set one, or turn it off")
        if self.pregrasp_demo_steps is not None and not (
            0 <= self.pregrasp_demo_steps[0] < self.pregrasp_demo_steps[1]
        ):
            raise BadInput(
                f"pregrasp_demo_steps {self.pregrasp_demo_steps} is not a step range "
                "0 <= lo < hi: give one, or None for every step"
            )
        shares = (
            "pregrasp_start_fraction",
            "pregrasp_closed_fraction",
            "pregrasp_demo_share",
            "pregrasp_demo_keep_share",
        )
        for name in shares:
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise BadInput(f"{name} {getattr(self, name)} is outside [0, 1]: give a share")
        if self.pregrasp_demo_advance_steps < 0 or not 0.0 <= self.pregrasp_demo_advance_rate < 1.0:
            raise BadInput(
                f"pregrasp_demo_advance_steps {self.pregrasp_demo_advance_steps} must be >= 0 and "
                f"pregrasp_demo_advance_rate {self.pregrasp_demo_advance_rate} in [0, 1)"
            )
        if self.pregrasp_demo_advance_steps and self.pregrasp_demo_steps is None:
            raise BadInput(
                "pregrasp_demo_advance_steps moves a demo step window: set pregrasp_demo_steps too"
            )
        if self.pregrasp_demo_keep_share and self.pregrasp_demo_steps is None:
            raise BadInput(
                "pregrasp_demo_keep_share keeps the steps after a demo step window: "
                "set pregrasp_demo_steps too"
            )
        if self.force_cone_deg is not None and not 0.0 < self.force_cone_deg <= 90.0:
            raise BadInput(
                f"force_cone_deg {self.force_cone_deg} is outside (0, 90] deg: "
                "give a cone half-angle, or None for any direction"
            )


@dataclasses.dataclass(frozen=True)
class RandomizationConfig:
    """Named randomization events, applied at reset (observation noise at every step).

    Ranges are half-widths of uniform distributions around the nominal value; `level` none
    turns every event off, strong doubles every range.
    """

    level: str = "default"
    object_pose_center: tuple[float, float, float] = (0.5, 0.0, 0.0)  # x m, y m, yaw rad
    object_xy_m: float = 0.08  # x, y ~ center + U(-0.08, 0.08)
    object_yaw_rad: float = math.pi / 6  # yaw ~ center + U(-pi/6, pi/6)
    object_size_rel: float = 0.05  # each extent * U(0.95, 1.05)
    object_mass_rel: float = 0.3  # mass * U(0.7, 1.3)
    friction_rel: float = 0.3  # object friction * U(0.7, 1.3)
    actuator_gain_rel: float = 0.1  # arm kp, kv * U(0.9, 1.1)
    observation_noise: float = 0.002  # Gaussian sigma on every observation entry
    joint_offset_rad: float = 0.05  # initial arm joints: home + U(-0.05, 0.05)

    def scale(self) -> float:
        return {"none": 0.0, "default": 1.0, "strong": 2.0}[self.level]


@dataclasses.dataclass(frozen=True)
class GoalConfig:
    """Goal position of the object's centre, sampled per episode, world frame, m.

    The default is one lift point, 22 cm above the box's rest height at the table centre:
    the skill is push, grasp, lift. IsaacLab's goal box (x 0.4-0.6, y +-0.1, z 0.2-0.3)
    adds goal-conditioned carrying, which on this budget held success from grasp starts at
    0.05 with the box lifted but a median 16 cm off its goal (docs/RESULTS.md).
    """

    x_m: tuple[float, float] = (0.5, 0.5)
    y_m: tuple[float, float] = (0.0, 0.0)
    z_m: tuple[float, float] = (0.25, 0.25)


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """Everything that defines the environment; a checkpoint stores it resolved."""

    task: str
    scene: SceneConfig
    control: ControlConfig = ControlConfig()
    reward: RewardConfig = RewardConfig()
    success: SuccessConfig = SuccessConfig()
    privileges: PrivilegeConfig = PrivilegeConfig()
    randomization: RandomizationConfig = RandomizationConfig()
    goal: GoalConfig = GoalConfig()
    # Push (about 0.25 m), turn back over the box, grasp and lift: the scripted sequence
    # (scripts/scripted_push_turn_grasp.py) used 310-314 control steps (12.4-12.6 s) where it
    # succeeded, at the hand's 0.16 m/s; 10 s left no room for it (docs/RESULTS.md).
    episode_length_s: float = 15.0

    @property
    def control_dt(self) -> float:
        return self.scene.timestep_s * self.control.substeps

    @property
    def max_episode_steps(self) -> int:
        return int(round(self.episode_length_s / self.control_dt))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def replace(self, **changes) -> "TaskConfig":
        return dataclasses.replace(self, **changes)


_SECTIONS = {
    "scene": SceneConfig,
    "control": ControlConfig,
    "reward": RewardConfig,
    "success": SuccessConfig,
    "privileges": PrivilegeConfig,
    "randomization": RandomizationConfig,
    "goal": GoalConfig,
}


def task_config(task: str, randomization: str = "default") -> TaskConfig:
    """The default configuration of `task` ('push-grasp' or 'pivot-grasp')."""
    if task not in TASKS:
        raise BadInput(f"unknown task {task!r}; choose one of {', '.join(TASKS)}")
    if randomization not in RANDOMIZATION_LEVELS:
        raise BadInput(
            f"unknown randomization {randomization!r}; choose {', '.join(RANDOMIZATION_LEVELS)}"
        )
    scene = SceneConfig(walls=task == "pivot-grasp", initial_arm_q=SIDE_GRASP_HOME_Q)
    if task == "push-grasp":
        # The edge at y = 0.2 m, not 0.25: the side grasp beyond a 0.25 m edge (TCP at
        # y 0.27, 3 cm up) has no IK solution for a box at x >= 0.55 and is near singular
        # from x 0.5 (the Jacobian's smallest singular value 0.08; 0.15 at x 0.35). Beyond
        # 0.2 (y 0.215) it reaches x 0.55 (0.08; scripts/side_grasp_reach.py), and the
        # scripted solution succeeds from 61 of 64 starts, not 46 (docs/RESULTS.md, 21).
        scene = dataclasses.replace(scene, table_half_xy=(0.3, 0.2))
    return TaskConfig(
        task=task, scene=scene, randomization=RandomizationConfig(level=randomization)
    )


def from_dict(raw: dict[str, Any]) -> TaskConfig:
    """Rebuild a TaskConfig from `to_dict()` output (as stored in a checkpoint)."""

    def build(cls, values: dict):
        names = {f.name for f in dataclasses.fields(cls)}
        if set(values) != names:  # never fill in today's defaults silently
            diff = sorted(set(values) ^ names)
            raise BadInput(
                f"stored {cls.__name__} does not match this privreal ({diff}); "
                "it was made by another version"
            )
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})

    sections = {name: build(cls, raw[name]) for name, cls in _SECTIONS.items()}
    return TaskConfig(task=raw["task"], episode_length_s=raw["episode_length_s"], **sections)
