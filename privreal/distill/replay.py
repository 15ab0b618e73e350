"""Open-loop replay of a distilled trajectory in MuJoCo, nominal and perturbed.

The 1 kHz arm stream (positions and velocities) drives the position actuators, sampled at the
5 ms physics step; a gripper action moves the finger targets at the gripper's speed, a grasp
squeezing with its force: one of its own with the arm at rest, then settling for SETTLE_S; a
timed one from its `at_s` on, while the arm goes on. Perturbations of the object: pose
+-5 mm / +-2 deg, friction and mass x U(0.9, 1.1). The reflex (`ControlConfig.reflex_force_n`)
watches every physics step over the same 0.2 s window as in training: a replay it would have
stopped is not a success.
"""

import hashlib

import numpy as np

from privreal.errors import BadInput
from privreal.tasks.config import ControlConfig, from_dict
from privreal.tasks.env import BoxEnv
from privreal.trajectory import CONTROL_DT, ArmSegment, GripperAction, Trajectory

SETTLE_S = 0.3  # hold after each gripper action


def replay_trajectory(traj: Trajectory, provenance: dict, perturbations: int = 8) -> float:
    """Fraction of 1 + perturbations replays that end in a valid success: the object held
    between both pads, lifted, every joint within limits, and within the goal tolerance of
    where the rollout brought it (the rollout stopped as soon as it entered the goal ball, so
    its own goal sits at that ball's edge), and the reflex never stopped the robot.

    Needs what distill stores: the task config in the provenance, and per trajectory the
    randomization drawn and the final object position (BadInput otherwise).
    """
    randomization = traj.info.get("randomization", {})
    needed = ("object_mass_kg", "friction_scale", "object_half_size_m")
    if (
        "task_config" not in provenance
        or "final_object_pos" not in traj.info
        or any(k not in randomization for k in needed)
    ):
        raise BadInput(
            f"trajectory {traj.id} has no simulation record (task config, goal, "
            "randomization) to replay from; it was not made by privreal distill"
        )
    base = from_dict(provenance["task_config"])
    cfg = base.replace(randomization=base.randomization.__class__(level="none"))
    n = 1 + perturbations
    env = BoxEnv(cfg, n, seed=0, nthread=2)
    seed = int.from_bytes(hashlib.sha256(traj.id.encode()).digest()[:4], "little")
    rng = np.random.default_rng(seed)
    info = traj.info
    pose = np.tile(np.asarray(traj.object_pose, dtype=float), (n, 1))
    mass = np.full(n, info["randomization"]["object_mass_kg"])
    friction = np.full(n, info["randomization"]["friction_scale"])
    pose[1:, :2] += rng.uniform(-0.005, 0.005, size=(perturbations, 2))
    pose[1:, 2] += np.deg2rad(rng.uniform(-2.0, 2.0, size=perturbations))
    mass[1:] *= rng.uniform(0.9, 1.1, size=perturbations)
    friction[1:] *= rng.uniform(0.9, 1.1, size=perturbations)
    half = np.tile(info["randomization"]["object_half_size_m"], (n, 1))
    env.place(
        np.arange(n),
        np.tile(traj.start_q, (n, 1)),
        pose,
        mass,
        friction,
        goal=np.tile(info["final_object_pos"], (n, 1)),
        half_size=half,
    )
    dt = cfg.scene.timestep_s
    stride = int(round(dt / CONTROL_DT))
    finger = np.full(n, 0.04)  # per-finger opening target, m
    goal, rate = 0.04, 0.0  # where the fingers are going (m) and how fast (m per physics step)
    arm = np.tile(traj.start_q, (n, 1))
    loads = []  # env.contact_load() after every physics step, (n,) N each

    def command(action: GripperAction) -> None:
        nonlocal goal, rate
        goal, rate = finger_command(action, cfg.scene.finger_kp, dt)

    def advance(velocity: np.ndarray | None = None) -> None:
        nonlocal finger
        finger = finger + np.clip(goal - finger, -rate, rate)
        env.physics_step(arm, finger, velocity)
        loads.append(env.contact_load().copy())

    for step in traj.steps:
        if isinstance(step, ArmSegment):
            pending = list(step.gripper_actions)
            for k in range(0, len(step.q), stride):
                while pending and round(pending[0].at_s / CONTROL_DT) <= k:
                    command(pending.pop(0))
                arm = np.tile(step.q[k], (n, 1))
                advance(np.tile(step.dq[k], (n, 1)))
            for action in pending:  # issued at the last row
                command(action)
            arm = np.tile(step.q[-1], (n, 1))
            advance()
        elif isinstance(step, GripperAction):
            command(step)
            moving = int(np.ceil(np.max(np.abs(goal - finger)) / rate)) if rate > 0 else 0
            for _ in range(moving + int(SETTLE_S / dt)):
                advance()
    return float(np.mean(env.success() & ~reflex_stopped(np.array(loads), cfg.control)))


def finger_command(action: GripperAction, finger_kp: float, dt: float) -> tuple[float, float]:
    """Where `action` drives each finger's opening target (m; a grasp squeezes past its width
    by force / finger_kp, finger_kp in N/m) and how fast (m per physics step of dt s)."""
    goal = action.width_m / 2
    if action.action == "grasp":
        goal -= action.force_n / finger_kp
    return goal, action.speed_mps / 2 * dt


def reflex_stopped(loads: np.ndarray, control: ControlConfig) -> np.ndarray:
    """(n,) bool: the median of `loads` (T, n) N over any window of the reflex's length (in
    physics steps, the window starting empty) passed `reflex_force_n`."""
    if control.reflex_force_n is None:
        return np.zeros(loads.shape[1], dtype=bool)
    window = control.reflex_window_steps * control.substeps
    padded = np.vstack([np.zeros((window - 1, loads.shape[1])), loads])
    medians = np.median(np.lib.stride_tricks.sliding_window_view(padded, window, axis=0), axis=-1)
    return (medians > control.reflex_force_n).any(axis=0)
