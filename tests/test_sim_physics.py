"""Physics of the real scene: virtual table, real table, virtual force. Steps real MuJoCo."""

import dataclasses

import mujoco
import numpy as np
import pytest
import torch

from privreal.distill.pipeline import scene_table
from privreal.errors import BadInput
from privreal.robot.limits import load_limits, sim_params
from privreal.sim import scene
from privreal.sim.scene import HAND_BOX_HALF_M, HAND_BOX_POS_M, TABLE_TOP_Z, SceneConfig
from privreal.tasks.config import PrivilegeConfig, task_config
from privreal.tasks.env import SIDE_GRASP_ROT, START_PLACES, BoxEnv
from privreal.tasks.scripted import (
    cube_config,
    demo_states,
    pick_and_lift,
    push_turn_grasp,
    tip_and_grasp,
    toward,
)

DOWN = np.array([0, 0, -1.0, 0, 0, 0, 0, 0, 0])
WIDE_TABLE_HALF_XY = (0.3, 0.25)  # the scene's default table, pivot-grasp's


def make_env(
    stage: int,
    delta_r: float,
    alpha: float = 0.85,
    reflex: bool = True,
    box_mass_kg: float = SceneConfig.box_mass_kg,
    box_friction: float = SceneConfig.friction,
    gate_over_top_m: float | None = None,
    **privileges,
) -> BoxEnv:
    """One push-grasp env with the hand pointing down (the scene's default start), so the
    fingers' lower edge is 2 cm below the TCP. reflex False: no reflex (to press on). The
    gate measures from the box's centre unless `gate_over_top_m` is given (the tests'
    distances are computed for it; the task's default is 0.12)."""
    privileges["gate_over_top_m"] = gate_over_top_m
    cfg = task_config("push-grasp", randomization="none")
    cfg = cfg.replace(
        scene=dataclasses.replace(
            cfg.scene,
            initial_arm_q=SceneConfig().initial_arm_q,
            box_mass_kg=box_mass_kg,
            friction=box_friction,
        )
    )
    if not reflex:
        cfg = cfg.replace(control=dataclasses.replace(cfg.control, reflex_force_n=None))
    cfg = cfg.replace(privileges=dataclasses.replace(cfg.privileges, **privileges))
    env = BoxEnv(cfg, 1, seed=0, nthread=1)
    env.set_privileges(stage, delta_r, alpha, 0)
    env.reset(np.array([0]))
    return env


def move_object(env: BoxEnv, x: float, y: float) -> None:
    q = env._qpos[0].copy()
    q[env._obj_qadr : env._obj_qadr + 2] = (x, y)
    env._qpos[0] = q
    env.batch.forward(stage=1)


def descend(env: BoxEnv, steps: int, forces: list | None = None) -> list[float]:
    """TCP heights (m) while commanding straight down; robot-table forces (N) into `forces`."""
    heights = []
    for _ in range(steps):
        result = env.step(DOWN[None])
        heights.append(float(env.tcp_pos()[0, 2]))
        if forces is not None:
            forces.append(float(result.robot_table_force[0]))
    return heights


def test_hand_passes_below_real_table_and_stops_on_virtual_table():
    env = make_env(stage=1, delta_r=0.2, reflex=False)
    move_object(env, 0.75, 0.12)  # out of the hand's way, on the table (edge y 0.2)
    forces = []
    heights = descend(env, 60, forces)
    # The finger pads' lower edge is about 2 cm below the TCP.
    assert min(heights) < TABLE_TOP_Z - 0.15, "the hand should pass through the real table"
    # The virtual table's top is at -0.2 m; the pads stop on it (1 cm soft-contact allowance).
    assert min(heights) > TABLE_TOP_Z - 0.2 - 0.01, "the hand should stop on the virtual table"
    # Pressed on, the hand tilts (increments hold whatever pose it is pushed into) but it
    # stays well below the real table top.
    assert max(heights[-20:]) < TABLE_TOP_Z - 0.1, "the hand should stay down there"
    assert max(forces[-20:]) > 1.0, "pressing on the virtual table"


def test_stage3_hand_stops_on_real_table():
    env = make_env(stage=3, delta_r=0.0)
    move_object(env, 0.75, 0.12)
    heights = descend(env, 40)
    assert min(heights) > TABLE_TOP_Z, "with Delta_R = 0 the virtual table is the real one"


def test_object_never_passes_through_real_table_even_when_pressed():
    env = make_env(stage=1, delta_r=0.3, reflex=False)
    half_z = env.half_size[0, 2]
    for _ in range(60):  # the hand presses straight down on the box centre
        env.step(DOWN[None])
        assert env.object_pos()[0, 2] > TABLE_TOP_Z + half_z - 0.006


def test_the_reflex_stops_a_hand_pressing_on_the_box():
    """Stage 3, the hand pointing down over the box's centre, commanded straight down: it
    lands on the box's top and presses. Without the reflex the press holds above 20 N; with
    it the episode ends (terminated, `reflex`) at the step where the median of the last 5
    loads passes 20 N, and not before the hand touches."""
    pressed = make_env(stage=3, delta_r=0.0, reflex=False)
    loads = []
    for _ in range(40):
        pressed.step(DOWN[None])
        loads.append(pressed.contact_load()[0])
    touch = int(np.argmax(np.array(loads) > 0))
    assert touch > 0 and np.mean(loads[-10:]) > 40.0, loads

    env = make_env(stage=3, delta_r=0.0)
    stop = None
    for i in range(40):
        result = env.step(DOWN[None])
        if result.terminated[0]:
            stop = i
            break
    assert stop is not None and result.reflex[0], "the reflex ended the episode"
    padded = np.r_[np.zeros(4), loads]  # the window starts empty (zeros)
    first_over = int(np.argmax([np.median(padded[i : i + 5]) > 20.0 for i in range(40)]))
    assert touch <= stop == first_over, (touch, stop, first_over)
    assert env.step_count[0] == 0, "and reset it"


def test_a_relaxed_reflex_lets_a_privileged_hand_press_and_tightens_with_alpha():
    """With `reflex_relaxed_n` 300 N the threshold is 300 N in stage 1, 300 x alpha / 0.85 in
    stage 2 (21.2 N at the floor, 0.06) but never below the real 20 N, and 20 N in stage 3.
    The hand pointing down, commanded down onto the box's top in stage 1 (Delta_R 0.3: the
    box still stands on the real table), presses with its servos' 250-270 N: that runs on
    under the relaxed reflex and ends by the real one."""
    relaxed = make_env(stage=1, delta_r=0.3, reflex_relaxed_n=300.0)
    assert relaxed.reflex_threshold()[0] == 300.0
    cases = ((2, 0.425, 150.0), (2, 0.06, 21.176), (2, 0.03, 20.0), (3, 0.06, 20.0))
    for stage, alpha, expected in cases:
        relaxed.stage[0], relaxed.alpha[0] = stage, alpha
        assert relaxed.reflex_threshold()[0] == pytest.approx(expected, abs=1e-3), (stage, alpha)
    relaxed.stage[0], relaxed.alpha[0] = 1, 0.85

    real = make_env(stage=1, delta_r=0.3)
    ended = {"relaxed": False, "real": False}
    loads = []
    for _ in range(40):
        for name, env in (("relaxed", relaxed), ("real", real)):
            ended[name] |= bool(env.step(DOWN[None]).reflex[0])
        loads.append(relaxed.contact_load()[0])
    assert 250.0 < np.median(loads[-20:]) < 270.0, "the relaxed hand pressed on the box"
    assert ended == {"relaxed": False, "real": True}


def _push(env: BoxEnv, force_xy: tuple[float, float], steps: int = 10) -> np.ndarray:
    start = env.object_pos()[0].copy()
    action = np.zeros((1, 9))
    action[0, 7:9] = force_xy
    for _ in range(steps):
        env.step(action)
    return env.object_pos()[0] - start


def test_virtual_force_moves_object_in_x_only_when_gate_open():
    env = make_env(stage=2, delta_r=0.0, alpha=0.85)
    moved = _push(env, (0.8, 0.0), steps=5)  # 0.8 * 0.85 * 6 N = 4.1 N > friction 2.9 N
    assert moved[0] > 0.02
    assert abs(moved[1]) < 1e-3
    assert abs(moved[2]) < 3e-3


@pytest.mark.parametrize(
    ("cone_deg", "box_from_tcp_m", "slides"),
    [
        (None, (-0.10, 0.0), True),  # the hand beyond the box's +x end: pushed toward +y
        (26.6, (-0.10, 0.0), False),  # through the hand's friction cone: 2.3 N, under 2.9 N
        (26.6, (0.0, 0.12), True),  # the hand behind its -y face: all 5.1 N along +y
        (26.6, (0.02, -0.02), False),  # the hand over the box: no side to push
    ],
)
def test_a_force_through_a_cone_cannot_push_the_box_across_the_hand(
    cone_deg, box_from_tcp_m, slides
):
    """Stage 2, alpha 0.85 (gate radius 25.5 cm from the centre), the hand held still 18 cm
    above the table, the box placed beside its x-y point, the force commanded at full
    (5.1 N) along +y for 0.4 s. At the cone's edge, 26.6 deg (atan 0.5, the hand's
    friction) off the normal of the box's side nearest the hand, a hand beyond the box's end
    gets 5.1 x sin 26.6 = 2.3 N, under the nominal box's sliding friction (0.3 kg x 9.81 x
    1.0 = 2.9 N); a hand over the box gets none."""
    env = make_env(stage=2, delta_r=0.0, alpha=0.85, force_cone_deg=cone_deg)
    tcp = env.tcp_pos()[0]
    pose = np.array([[tcp[0] + box_from_tcp_m[0], tcp[1] + box_from_tcp_m[1], 0.0]])
    env.place(np.array([0]), env.arm_q().copy(), pose)
    moved = _push(env, (0.0, 1.0), steps=1)
    assert env.gate[0], "the gate is open: only the cone differs"
    moved += _push(env, (0.0, 1.0), steps=9)
    if slides:
        assert moved[1] > 0.01, moved
    else:
        assert np.linalg.norm(moved[:2]) < 1e-3, moved


@pytest.mark.parametrize(("alpha", "slides"), [(0.45, False), (0.85, True)])
def test_a_diagonal_force_is_no_stronger_than_force_max_n_times_alpha(alpha, slides):
    """The force commanded at full along x and y at once, the box under the TCP (12 cm from
    its centre, inside the gate from alpha 0.4). At alpha 0.45 it is 6 x 0.45 = 2.7 N, under
    the nominal box's sliding friction (0.3 kg x 9.81 x 1.0 = 2.9 N); scaled per axis it was
    sqrt(2) x 2.7 = 3.8 N and slid it. At 0.85 (5.1 N) it slides the box at 45 deg."""
    env = make_env(stage=2, delta_r=0.0, alpha=alpha)
    moved = _push(env, (1.0, 1.0), steps=1)
    assert env.gate[0], "the gate is open: only the force's strength differs"
    moved += _push(env, (1.0, 1.0), steps=9)
    if slides:
        assert moved[0] > 0.01 and moved[1] == pytest.approx(moved[0], rel=0.2), moved
    else:
        assert np.linalg.norm(moved[:2]) < 1e-3, moved


@pytest.mark.parametrize(
    ("box_friction", "friction_n"),
    [
        (1.0, 0.4 * 9.81 * 1.0),  # 3.92 N
        (0.6, 0.4 * 9.81 * 1.0),  # the table's 1.0: MuJoCo takes the larger coefficient
        (1.3, 0.4 * 9.81 * 1.3),  # 5.10 N
    ],
)
def test_the_box_slides_under_a_push_above_its_sliding_friction(box_friction, friction_n):
    """A 0.4 kg box on the table (mu 1.0): its sliding friction mu m g is computed by hand.
    The virtual force at 0.9 of it leaves the box still; at 1.1 it slides."""
    env = make_env(stage=2, delta_r=0.0, box_mass_kg=0.4, box_friction=box_friction)
    assert env.box_sliding_friction_n() == pytest.approx([friction_n], rel=1e-3)
    for share, slides in ((0.9, False), (1.1, True)):
        env = make_env(
            stage=2,
            delta_r=0.0,
            box_mass_kg=0.4,
            box_friction=box_friction,
            force_max_n=share * friction_n,
            force_scales_with_alpha=False,
        )
        moved = np.linalg.norm(_push(env, (1.0, 0.0))[:2])
        assert (moved > 0.01) if slides else (moved < 1e-3), (share, moved)


def test_virtual_force_has_no_effect_with_gate_shut_or_outside_stage2():
    # alpha = 0.06 admits 1.8 cm; the hand starts about 18 cm from the box centre.
    for stage, alpha in ((2, 0.06), (3, 0.85), (1, 0.85)):
        env = make_env(stage=stage, delta_r=0.0 if stage > 1 else 0.3, alpha=alpha)
        moved = _push(env, (1.0, 1.0))
        assert np.linalg.norm(moved[:2]) < 1e-3, (stage, alpha)


def test_the_gate_from_the_boxs_nearest_point_admits_a_hand_over_its_top_only_so_high():
    # The start's TCP is 9 cm straight over the box's top: at alpha 0.85, 0.15 m x alpha
    # (12.75 cm) lets the force push the box (as the centre's gate does, the test above),
    # 0.1 m x alpha (8.5 cm) does not.
    for over_top_m, pushes in ((0.15, True), (0.1, False)):
        env = make_env(stage=2, delta_r=0.0, alpha=0.85, gate_over_top_m=over_top_m)
        moved = np.linalg.norm(_push(env, (0.8, 0.0), steps=5)[:2])
        assert (moved > 0.02) if pushes else (moved < 1e-3), (over_top_m, moved)


def test_the_hand_gate_measures_from_the_hands_lowest_surface_not_the_tcp():
    # The start's hand points down 9 cm over the box's top, over its footprint: the hand's
    # distance is its collision boxes' lowest corner over the top (the fingers' tips, 0.9 cm
    # below the TCP). At alpha 0.285 (8.55 cm) the hand's gate lets the force push the box;
    # the TCP's, from the box's nearest point, does not. The velocity term is left out.
    def env_with(gate_from_hand: bool) -> BoxEnv:
        return make_env(
            stage=2,
            delta_r=0.0,
            alpha=0.285,
            gate_over_top_m=1.0,
            gate_from_hand=gate_from_hand,
            delta_v_mps=100.0,
            force_scales_with_alpha=False,
        )

    env = env_with(True)
    m, geom_xpos, geom_xmat = env.model, env.batch.bind("geom_xpos"), env.batch.bind("geom_xmat")
    lowest = np.inf
    for body in scene.HAND_BODIES:
        for g in np.flatnonzero(m.geom_bodyid == m.body(body).id):
            rot = geom_xmat[0, g].reshape(3, 3)
            lowest = min(lowest, geom_xpos[0, g, 2] - np.abs(rot[2]) @ m.geom_size[g])
    box_top = env.object_pos()[0, 2] + env.half_size[0, 2]
    assert env.tcp_pos()[0, 2] - box_top == pytest.approx(0.09, abs=0.002)
    np.testing.assert_allclose(env.hand_object_distance(), [lowest - box_top], atol=1e-4)
    assert 0.0855 - env.hand_object_distance()[0] > 0.003  # inside the gate by 3 mm or more
    assert np.linalg.norm(_push(env, (0.8, 0.0), steps=5)[:2]) > 0.02  # 4.8 N > 2.94 N
    assert np.linalg.norm(_push(env_with(False), (0.8, 0.0), steps=5)[:2]) < 1e-3


def test_the_force_fades_below_force_fade_alpha_while_the_gate_stays_there_or_shrinks():
    # The start's TCP is 12 cm from the box's centre; delta_p 2.3 m admits it at alpha 0.06
    # (13.8 cm), not at 0.045 (10.4 cm); the velocity term is left out (100 m/s).
    def pushed(alpha: float, fade: float | None, shrinks: bool = False) -> np.ndarray:
        env = make_env(
            stage=2,
            delta_r=0.0,
            alpha=alpha,
            delta_p_m=2.3,
            delta_v_mps=100.0,
            force_scales_with_alpha=False,
            force_fade_alpha=fade,
            fade_shrinks_gate=shrinks,
        )
        return _push(env, (1.0, 0.0), steps=5)

    # Faded to 6 N x 0.045 / 0.06 = 4.5 N on the 0.3 kg box at friction 1.0 (2.94 N): it
    # slides 1/2 (4.5 - 2.94) / 0.3 (0.2 s)^2 = 0.104 m in the five 40 ms steps.
    np.testing.assert_allclose(
        pushed(0.045, 0.06)[0], 0.5 * (4.5 - 0.3 * 9.81) / 0.3 * 0.04, rtol=0.1
    )
    assert abs(pushed(0.045, None)[0]) < 1e-3  # without the fade the gate shuts at 0.045
    assert abs(pushed(0.045, 0.06, shrinks=True)[0]) < 1e-3  # and so it does with the fade
    assert abs(pushed(0.02, 0.06)[0]) < 1e-3  # 2 N does not slide it


def test_force_in_stage1_option_turns_it_on():
    env = make_env(stage=1, delta_r=0.3, alpha=0.85, force_in_stage1=True)
    assert _push(env, (0.0, -1.0))[1] < -0.02


@pytest.mark.parametrize("task", ["push-grasp", "pivot-grasp"])
def test_box_stood_on_end_is_not_lifted(task):
    env = BoxEnv(task_config(task, randomization="none"), 1, seed=0, nthread=1)
    q = env._qpos[0].copy()
    o = env._obj_qadr
    half_x = env.half_size[0, 0]
    # Rotate 90 deg about y: the 15 cm extent becomes vertical; centre at 7.5 cm.
    q[o : o + 7] = [0.6, 0.1, half_x, np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0]
    env._qpos[0] = q
    env.batch.forward(stage=1)
    assert env.object_pos()[0, 2] > 0.07
    assert abs(env.lowest_corner_z()[0] - TABLE_TOP_Z) < 1e-6
    assert not env._success()[0]


def test_walls_block_the_box_in_pivot_grasp():
    cfg = task_config("pivot-grasp", randomization="none")
    centre_gate = dataclasses.replace(cfg.privileges, gate_over_top_m=None)  # open 40 steps
    env = BoxEnv(cfg.replace(privileges=centre_gate), 1, seed=0, nthread=1)
    env.set_privileges(2, 0.0, 0.85, 0)
    env.reset(np.array([0]))
    moved = _push(env, (0.0, 0.7), steps=40)  # towards the +y edge at 0.25 m
    assert env.object_pos()[0, 1] < 0.25, "the wall must stop the box at the table edge"
    assert moved[1] > 0.1


def test_the_trajectory_checks_judge_the_walls_the_simulation_collides_with():
    """distill's table for the checks has pivot-grasp's three walls where MuJoCo placed
    them (world centres and half extents after mj_forward), push-grasp's none."""
    cfg = task_config("pivot-grasp")
    model = scene.build_model(cfg.scene)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    body = model.body("walls").id
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
    simulated = sorted(tuple(np.r_[data.geom_xpos[g], model.geom_size[g]]) for g in geoms)
    table = scene_table(cfg.scene)
    assert len(simulated) == 3
    np.testing.assert_allclose(sorted(table.walls_m), simulated, atol=1e-12)
    assert scene_table(task_config("push-grasp").scene).walls_m == ()


@pytest.mark.parametrize(("stage", "delta_r"), [(1, 0.1), (3, 0.0)])
def test_the_robot_meets_pivot_grasps_walls_on_the_virtual_table(stage, delta_r):
    """Pivot-grasp's walls are relaxed with the table: the robot meets their copies Delta_R
    below the real ones. The hand pointing down, fingers closed, goes 15 cm over the +y
    wall's copy (y 0.26 m, its top 6 cm - Delta_R up); in stage 1 it is commanded to the
    table top, through the real wall, and nothing stops it; then 6 cm below the copy's top:
    the fingers land on it and press, and the reflex ends the episode with the TCP still
    above that top."""
    cfg = task_config("pivot-grasp", randomization="none")
    cfg = cfg.replace(
        scene=dataclasses.replace(cfg.scene, initial_arm_q=SceneConfig().initial_arm_q)
    )
    env = BoxEnv(cfg, 1, seed=0, nthread=1)
    env.set_privileges(stage, delta_r, 0.85, 0)
    env.reset(np.array([0]))
    rot = env._site_xmat[0, env._tcp_site].reshape(3, 3).copy()
    obs, _ = env.observe()
    top = 0.06 - delta_r
    legs = [(top + 0.15, False)] + [(0.0, False)] * (stage == 1) + [(top - 0.06, True)]
    for z, ends in legs:
        for _ in range(40):
            action = np.zeros((1, 9))
            action[:, :6] = toward(obs, np.array([[0.5, 0.26, z]]), rot)
            action[:, 6] = -1.0
            tcp_z = env.tcp_pos()[0, 2]
            result = env.step(action)
            obs = result.obs
            if result.terminated[0]:
                break
        assert result.terminated[0] == ends, f"only the press on the copy ends it (at z {z})"
        if z == 0.0 and not ends:
            assert tcp_z < 0.02, f"the hand must pass through the real wall, TCP at z {tcp_z}"
    assert result.reflex[0] and tcp_z > top, tcp_z


def _drive(env: BoxEnv, waypoints, step=None) -> bool:
    """Scripted pose-increment control of env 0 through (position, gripper, steps)
    waypoints with the hand turned for a side grasp; True once a success is seen."""
    step = step or env.step
    obs, _ = env.observe()
    for pos, grip, steps in waypoints:
        for _ in range(steps):
            action = np.zeros((1, 9))
            action[:, :6] = toward(obs, np.asarray(pos, dtype=float)[None], SIDE_GRASP_ROT)
            action[0, 6] = grip
            result = step(action)
            if result.success[0]:
                return True
            obs = result.obs
    return False


def _side_grasp(stage: int, delta_r: float) -> bool:
    return _side_grasp_with(make_env(stage=stage, delta_r=delta_r))


def _side_grasp_with(env: BoxEnv, step=None) -> bool:
    """Scripted side grasp of the wide box: hand turned so the fingers close vertically,
    the lower finger passing below the box (through the table top), then lift to the goal."""
    goal = tuple(env.goal[0])
    return _drive(
        env,
        (
            ((0.5, 0.16, 0.15), 1, 45),  # turn the hand while moving beyond the box's end
            ((0.5, 0.16, 0.03), 1, 30),
            ((0.5, 0.1, 0.03), 1, 20),  # in two moves: the TCP rose 2.6 cm in one
            ((0.5, 0.035, 0.03), 1, 30),
            ((0.5, 0.035, 0.03), -1, 20),
            ((0.5, 0.035, 0.2), -1, 40),
            (goal, -1, 60),
        ),
        step,
    )


def test_relaxed_table_admits_the_side_grasp_that_the_real_table_blocks():
    assert _side_grasp(stage=1, delta_r=0.3), "stage 1: the lower finger passes the table top"
    assert not _side_grasp(stage=3, delta_r=0.0), "stage 3: the table blocks the lower finger"


def test_a_success_pays_its_bonus_once_and_the_episode_runs_on():
    env = make_env(stage=1, delta_r=0.3)
    bonus, ended, success = [], [], []

    def step(action):
        result = env.step(action)
        bonus.append(result.terms["success"][0])
        ended.append(result.terminated[0] or result.truncated[0])
        success.append(result.episode_success[0])
        return result

    assert _side_grasp_with(env, step)
    hold = np.zeros((1, 9))
    hold[0, 6] = -1  # keep the fingers closed, the hand where it is
    for _ in range(20):
        step(hold)
    assert sum(bonus) == pytest.approx(10.0) and bonus[-21] == pytest.approx(10.0)
    assert not any(ended), "a success does not end the episode"
    assert all(success[-21:]), "the episode stays a success"


def _helped_env(stage: int, delta_r: float, seed: int = 0):
    from privreal.curriculum import Curriculum
    from privreal.train.vecenv import PrivilegedVecEnv

    cfg = task_config("push-grasp", randomization="none")
    cfg = cfg.replace(
        privileges=dataclasses.replace(
            # No randomization: the scripted demonstration fails, so there are no demo
            # starts either way; 0 skips its 64 tries.
            cfg.privileges,
            pregrasp_start_fraction=1.0,
            success_window=1,
            pregrasp_demo_episodes=0,
        )
    )
    curriculum = Curriculum("full", cfg.privileges)
    venv = PrivilegedVecEnv(BoxEnv(cfg, 1, seed=seed, nthread=1, help_starts=True), curriculum)
    venv.env.set_privileges(stage, delta_r, 0.06, 0)
    venv.env.reset(np.array([0]))
    return venv


def _into_grasp(env: BoxEnv, step=None) -> bool:
    """Script from a pre-grasp start: unless the fingers are around the box already, back
    off along +y, go down to the grasp height and move in to the grasp point; then close and
    lift to the goal. True once a success is seen."""
    tcp, box = env.tcp_pos()[0].copy(), env.object_pos()[0]
    at = tuple(box + [0, env.half_size[0, 1] - 0.025, 0])  # 2.5 cm deep, mid-height
    back, low = (at[0], at[1] + 0.05, tcp[2]), (at[0], at[1] + 0.05, at[2])
    around = tcp[1] - at[1] < 0.025 and tcp[2] - at[2] < 0.01
    moves = [] if around else [(back, 1, 15), (low, 1, 25), (at, 1, 20)]
    lift = [(at, -1, 15), ((at[0], at[1], 0.2), -1, 30), (tuple(env.goal[0]), -1, 60)]
    return _drive(env, [*moves, *lift], step)


def _box_yaw(env: BoxEnv) -> np.ndarray:
    """(N,) rad: each box's yaw (it lies flat)."""
    o = env._obj_qadr
    return 2 * np.arctan2(env._qpos[:, o + 6], env._qpos[:, o + 3])


def _box_frame(env: BoxEnv, points: np.ndarray) -> np.ndarray:
    """World points (N, 3) m in each env's box frame (x along the box, y out of its +y end)."""
    yaw = _box_yaw(env)
    d = points - env.object_pos()
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]], axis=1)


def _is_push_start(env: BoxEnv) -> np.ndarray:
    """(N,) bools: the TCP behind the box's -y face (a "push" start), not around its +y end."""
    return _box_frame(env, env.tcp_pos())[:, 1] < -(env.half_size[:, 1] + 0.045)


@pytest.mark.parametrize(
    ("stage", "delta_r", "places"),
    [(1, 0.3, {"through", "edge"}), (1, 0.1, {"through", "edge"}), (3, 0.0, {"edge"})],
)
def test_pregrasp_starts_are_valid_at_their_stage_and_lead_to_a_lift(stage, delta_r, places):
    seen, successes = set(), []
    for seed in range(40):  # every grasp start is checked; the first 12 are driven
        venv = _helped_env(stage, delta_r, seed)
        env = venv.env
        assert env.helped[0]
        if _is_push_start(env)[0]:  # stage 3's other place: test_push_starts_...
            assert stage >= 2
            continue
        tcp, box = env.tcp_pos()[0].copy(), env.object_pos()[0]
        closed = env.finger_target[0] == 0.0
        edge = env.cfg.scene.table_center_xy[1] + env.cfg.scene.table_half_xy[1]
        seen.add(("edge" if box[1] > edge - 0.1 else "through", closed))  # ordinary: y < 0.08
        offset = tcp - (box + [0, env.half_size[0, 1] - 0.025, 0])
        if closed:  # at the grasp point, each finger touching the box
            assert np.linalg.norm(offset) < 5e-3
            assert np.allclose(env.finger_q()[0], env.half_size[0, 2], atol=1e-6)
        else:  # open: up to the start's height, 10 cm either way along y, sideways 8 cm
            assert -0.005 < offset[2] < 0.185 and -0.105 < offset[1] < 0.105
            assert abs(offset[0]) < 0.08 * offset[2] / 0.18 + 5e-3
            assert env.finger_target[0] == 0.04
            assert np.allclose(env.finger_q()[0], 0.04, atol=1e-6)
            # Turned toward pointing down by at most 90 deg x its share of the start height.
            approach = env._site_xmat[0, env._tcp_site].reshape(3, 3)[:, 2]
            turn = np.arcsin(np.clip(-approach[2], -1.0, 1.0))
            assert -0.02 < turn < np.pi / 2 * offset[2] / 0.18 + 0.02
        if len(successes) >= 12:
            continue
        table_force = []

        def step(action, venv=venv, table_force=table_force):
            result = venv.env.step(action)
            table_force.append(result.robot_table_force[0])
            return result

        successes.append(_into_grasp(env, step))  # the script turns the hand back
        assert max(table_force[:2]) < 1.0, "the start pose touches no table"
    assert seen == {(place, closed) for place in places for closed in (False, True)}
    # A fixed script (move in, close, lift to the goal) from each start: most succeed.
    assert len(successes) >= 8 and np.mean(successes) >= 0.75, successes


def test_pivot_grasps_pregrasp_starts_clear_the_walls_and_a_lift_from_the_grasp_succeeds():
    """Pivot-grasp's stage-1 pre-grasp starts ("through": a side grasp of the box's +y end,
    the wrist low toward the +y wall) touch neither the virtual table nor its walls, and
    from the closed ones a fixed script (fingers closed, the TCP straight to the goal)
    succeeds from nearly all (63 of 64 measured). With the walls real in stage 1 the wrist
    began inside the +y wall in most of them and 1 of 64 succeeded."""
    cfg = task_config("pivot-grasp")
    privileges = dataclasses.replace(
        cfg.privileges,
        pregrasp_start_fraction=1.0,
        pregrasp_closed_fraction=1.0,
        pregrasp_demo_episodes=0,  # stage 1 has none; skips the script's 64 rollouts
    )
    n = 16
    env = BoxEnv(cfg.replace(privileges=privileges), n, seed=1, nthread=1, help_starts=True)
    env.set_privileges(1, 0.3, 0.85, 0)
    env.reset(np.arange(n))
    assert (env.start_place == START_PLACES.index("through")).all()
    succeeded, ended = np.zeros(n, bool), np.zeros(n, bool)
    for t in range(150):
        action = np.zeros((n, 9))
        action[:, :3] = np.clip((env.goal - env.tcp_pos()) / 0.02, -1.0, 1.0) * 0.5
        action[:, 6] = -1.0
        result = env.step(action)
        if t == 0:
            assert result.robot_table_force.max() < 1.0, "a start touches the table or a wall"
        succeeded |= ~ended & env.succeeded
        ended |= result.terminated | result.truncated
    assert succeeded.sum() >= 14, succeeded


DESCENT = 25  # control steps `_push_along_the_box` takes to lower the hand


def _box_y_axis(env: BoxEnv) -> np.ndarray:
    """(N, 3): each box's +y axis in the world (the box lies flat)."""
    yaw = _box_yaw(env)
    return np.stack([-np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], axis=1)


def _push_along_the_box(
    env: BoxEnv, push: np.ndarray, grip: float, distance_m: float, steps: int
) -> tuple[np.ndarray, ...]:
    """The `push` envs' hands (pointing down behind their boxes) keep their orientation, go
    down to the box's mid-height in `DESCENT` control steps, then toward `distance_m` along
    its +y in `steps`, the fingers commanded `grip` (1 open, -1 closed). Returns the box's
    travel along its +y (P,) m and, per control step (descent first), the robot-table force,
    the contact load and the hand's force on the box along the push, (T, P) N each."""
    n = env.num_envs
    rot = env._site_xmat[:, env._tcp_site].reshape(-1, 3, 3)[push]
    along = _box_y_axis(env)[push]
    box0, tcp0 = env.object_pos()[push].copy(), env.tcp_pos()[push].copy()
    low = np.column_stack([tcp0[:, :2], box0[:, 2]])
    obs, _ = env.observe()
    table_force, loads, hand_push = [], [], []
    for target, count in [(low, DESCENT), (low + distance_m * along, steps)]:
        for _ in range(count):
            action = np.zeros((n, 9))
            action[push, :6] = toward(obs[push], target, rot)
            action[:, 6] = grip
            result = env.step(action)
            obs = result.obs
            table_force.append(result.robot_table_force[push])
            loads.append(env.contact_load()[push])
            hand_push.append(np.sum(env.hand_object_contact()[1][push] * along, axis=1))
    moved = np.sum((env.object_pos()[push] - box0) * along, axis=1)
    return moved, np.array(table_force), np.array(loads), np.array(hand_push)


def _blind_push_config():
    """push-grasp with every start a pre-grasp one, the push starts' boxes at their ordinary
    draw and their hands pointing down (progress and unturn 0), no demo starts, and no reflex:
    a few blind pushes (the target 5 mm below where the fingers can go, or the open finger
    landing on the box's edge) press harder than 20 N; the tests measure the load instead.
    The table 0.25 m to each side, not push-grasp's 0.2, leaves room to push 25 cm."""
    cfg = task_config("push-grasp")
    cfg = cfg.replace(scene=dataclasses.replace(cfg.scene, table_half_xy=WIDE_TABLE_HALF_XY))
    privileges = dataclasses.replace(
        cfg.privileges,
        pregrasp_start_fraction=1.0,
        pregrasp_push_progress=(0.0, 0.0),
        pregrasp_push_unturn_rad=0.0,
        pregrasp_demo_episodes=0,
    )
    control = dataclasses.replace(cfg.control, reflex_force_n=None)
    return cfg.replace(privileges=privileges, control=control)


def test_push_starts_point_down_behind_the_box_and_the_hand_pushes_it_over_the_real_table():
    """Stages 2 and 3, not 1: some open starts point down (the fingers along the box's y)
    behind its -y face. In stage 3 (no force) lowering the hand to the box's mid-height and
    moving it 20 cm along the box's +y pushes the box without touching the table. Boxes at
    their ordinary draw and every hand pointing down here (progress and unturn 0: the next
    test has them)."""

    cfg = _blind_push_config()
    n = 48
    env = BoxEnv(cfg, n, seed=2, nthread=1, help_starts=True)
    env.set_privileges(1, 0.3, 0.85, 0)
    env.reset(np.arange(n))
    assert not _is_push_start(env).any(), "stage 1: the relaxed table lets the hand push"
    env.set_privileges(3, 0.0, 0.06, 0)
    env.reset(np.arange(n))
    push = _is_push_start(env)
    assert 8 < push.sum() < n, "stage 3: push and edge starts"
    assert np.all(env.finger_target[push] == 0.04)
    local = _box_frame(env, env.tcp_pos())[push]
    half_y = env.half_size[push, 1]
    assert np.all((local[:, 1] < -half_y - 0.049) & (local[:, 1] > -half_y - 0.101))
    assert np.all(np.abs(local[:, 0]) < 0.031) and np.all(
        (local[:, 2] > -1e-3) & (local[:, 2] < 0.121)
    )
    rot = env._site_xmat[:, env._tcp_site].reshape(-1, 3, 3)[push]
    np.testing.assert_allclose(rot[:, 2, 2], -1.0, atol=0.01)  # pointing down
    along = _box_y_axis(env)[push]
    np.testing.assert_allclose(np.abs(np.sum(rot[:, :, 1] * along, axis=1)), 1.0, atol=0.01)

    moved, table_force, loads, hand_push = _push_along_the_box(env, push, 1.0, 0.2, 45)
    assert np.mean(moved > 0.1) >= 0.8, moved
    assert np.max(table_force) < 1.0
    assert np.median(np.mean(loads[DESCENT:], axis=0)) < 5.0, "a push is gentle: 0-4.4 N mean"
    # The hand's force along the push, averaged over the push's steps (touching or not): it
    # is the hand that pushes (sliding friction 0.3 kg x 9.81 x mu (0.7-1.3) = 2.1-3.8 N).
    pushed = np.mean(hand_push[DESCENT:], axis=0)[moved > 0.1]
    assert np.all(pushed > 0.5), pushed


def _gate_while_pushing_at_the_floor(**privileges) -> tuple[np.ndarray, np.ndarray]:
    """Stage 2 at alpha 0.06 (1.8 cm, 1.5 cm/s), the gate from the box's nearest point (with
    `privileges` on top): closed hands from 15 push starts push the box 25 cm along its +y.
    Returns, per control step and push start, whether the gate was open (T, P) and whether
    the step before ended with the hand touching the box (T, P), the gate's own input."""
    cfg = _blind_push_config()
    cfg = cfg.replace(
        privileges=dataclasses.replace(
            cfg.privileges,
            pregrasp_without_force=False,
            gate_over_top_m=0.12,
            force_scales_with_alpha=False,
            **privileges,
        )
    )
    env = BoxEnv(cfg, 48, seed=2, nthread=1, help_starts=True)
    env.set_privileges(2, 0.0, 0.06, 0)
    env.reset(np.arange(48))
    push = env.start_place == START_PLACES.index("push")
    gate, touched = [], []
    step = env.step

    def recording_step(action):
        result = step(action)
        gate.append(env.gate[push].copy())  # decided from the step before's state
        touched.append(env.hand_object_contact()[0][push] > 0)
        return result

    env.step = recording_step
    moved, *_ = _push_along_the_box(env, push, -1.0, 0.25, 60)
    gate, touched = np.array(gate)[1:], np.array(touched)[:-1]
    assert push.sum() >= 8 and np.median(moved) > 0.1 and touched.mean() > 0.1
    return gate, touched


def test_at_the_floor_only_the_touch_gate_opens_on_a_hand_pushing_the_box():
    """With the gate from the box's nearest point, hands pushing the box at the floor almost
    never open the distance-and-velocity gate (measured: 1 of about 960 steps without a
    touch, 0.3 % of those after one); with `gate_on_touch` it is open in nearly every step
    after one that ended touching (0.99: a box tipped by the push is not resting, and the
    force acts only on a resting box)."""
    for on_touch in (False, True):
        gate, touched = _gate_while_pushing_at_the_floor(gate_on_touch=on_touch)
        assert gate[~touched].mean() < 0.01
        if on_touch:
            assert gate[touched].mean() > 0.95
        else:
            assert gate[touched].mean() < 0.01


def test_at_the_floor_a_hand_pushing_the_box_is_within_the_hand_gate_and_its_tcp_is_not():
    """The velocity term left out: while hands push the box at the floor, the hand's gate is
    open in nearly every step after one that ended touching (the fingers' signed distance
    under 1 mm; measured 0.99), the TCP's, from the box's nearest point, in few (0.02: the
    TCP is mostly 2-3 cm from the face it pushes, beyond the floor's 1.8 cm)."""
    for from_hand in (False, True):
        gate, touched = _gate_while_pushing_at_the_floor(
            gate_from_hand=from_hand, delta_v_mps=100.0
        )
        assert gate[touched].mean() > 0.95 if from_hand else gate[touched].mean() < 0.05


def _closed_push_from_push_starts(monkeypatch, hand_friction: float) -> tuple[float, float]:
    """Stage 3, no reflex: from 48 starts, the push starts' hands (pointing down behind the
    box) close, go down to its mid-height and move 25 cm along its +y. Returns the median over
    episodes of the mean contact load (N) and the share of episodes the 20 N reflex would have
    stopped (median over 5 control steps above 20 N)."""
    monkeypatch.setattr(scene, "HAND_PUSH_FRICTION", hand_friction)
    n = 48
    env = BoxEnv(_blind_push_config(), n, seed=2, nthread=1, help_starts=True)
    env.set_privileges(3, 0.0, 0.06, 0)
    env.reset(np.arange(n))
    push = env.start_place == START_PLACES.index("push")
    moved, _, loads, _ = _push_along_the_box(env, push, -1.0, 0.25, 60)
    assert np.mean(moved > 0.1) >= 0.8, moved
    pushing = loads[DESCENT:]
    window = np.lib.stride_tricks.sliding_window_view(pushing, 5, axis=0)
    stopped = (np.median(window, axis=-1) > 20.0).any(axis=0)
    return float(np.median(pushing.mean(axis=0))), float(np.mean(stopped))


def test_a_closed_hand_pushes_the_box_gently_where_a_rubber_grip_on_the_box_wedged_it(
    monkeypatch,
):
    """The hand's housing and fingers meet the box at friction 0.5 (priority over the box's
    1.0): the closed fingers push the box at mid-height with about 2 N on average, and the
    reflex would stop few pushes. At 1.0 the same pushes press the box into the table (5 N on
    average, three times more, where 3 N slides it) and a fifth of them would be stopped."""
    gentle_load, gentle_stopped = _closed_push_from_push_starts(monkeypatch, 0.5)
    wedged_load, wedged_stopped = _closed_push_from_push_starts(monkeypatch, 1.0)
    assert gentle_load < 3.0 and gentle_stopped <= 0.1, (gentle_load, gentle_stopped)
    assert wedged_load > 2 * gentle_load, (wedged_load, gentle_load)
    assert wedged_stopped >= gentle_stopped + 0.1, (wedged_stopped, gentle_stopped)


def test_the_arm_servos_stop_at_the_robots_joint_torque_limits():
    """A joint target half a radian away saturates every arm servo at robots/panda.toml's
    tau_max (87 Nm, 12 Nm at the wrist), not the 1,000-2,250 Nm its gain asks for."""
    env = make_env(3, 0.0)
    tau_max = load_limits("panda").tau_max
    env._ctrl[0, :7] = env.arm_q()[0] + np.where(np.arange(7) % 2 == 0, 1.0, -1.0) * 0.5
    env.batch.step(nstep=1)
    force = env.batch.bind("actuator_force")[0, :7]
    np.testing.assert_allclose(np.abs(force), tau_max)


def test_the_hand_contact_sensor_reads_the_hands_force_on_the_box():
    """The scripted pick of the 5 cm cube: no hand contact before the grasp; held still in
    the air, the hand carries the cube's weight, m g straight up."""
    env = BoxEnv(cube_config(), 1, seed=0, nthread=1)
    weight = env.model.body_mass[env._obj_body] * 9.81
    obs, _ = env.observe()
    counts, forces = [], []
    for _ in range(120):
        result = env.step(pick_and_lift(obs))
        assert not result.reflex[0], "a pick and a hold stay under the reflex"
        obs = result.obs
        count, force = env.hand_object_contact()
        counts.append(count[0])
        forces.append(force[0].copy())
    assert counts[0] == 0 and np.all(forces[0] == 0), "the hand starts above the cube"
    assert env.pads_hold()[0] and env.lowest_corner_z()[0] > 0.1, "held, lifted"
    assert counts[-1] >= 2
    np.testing.assert_allclose(forces[-1], [0.0, 0.0, weight], atol=0.02 * weight)


def _demo_rows(env: BoxEnv):
    """The envs at a demo start (ids), and for each the nearest state of its task's recorded
    rollouts (rows into the DemoStates, also returned): the one it must equal."""
    stage3 = env.cfg.replace(privileges=PrivilegeConfig())  # as the env builds its bank
    states = demo_states(stage3, env.cfg.privileges.pregrasp_demo_episodes)
    ids = np.flatnonzero(env.start_place == START_PLACES.index("demo"))
    rows = np.array([np.argmin(np.abs(states.qpos - env._qpos[i]).max(axis=1)) for i in ids])
    return ids, rows.astype(int), states


def test_demo_starts_restore_scripted_states_whose_held_boxes_stay_lifted():
    """Stage 2: half the pre-grasp starts are "demo" starts, states of successful scripted
    push-turn-grasp rollouts (stage 3 physics), under stage 3's rules. Restored at rest
    with their rollout's box, they are physically consistent: held still for 0.4 s, no box
    moves 1 cm, and every box that starts lifted 5 cm (in the fingers) is still lifted.
    Some start on the table."""

    cfg = task_config("push-grasp")
    pc = dataclasses.replace(cfg.privileges, pregrasp_start_fraction=1.0, pregrasp_demo_episodes=16)
    cfg = cfg.replace(privileges=pc)
    n = 64
    env = BoxEnv(cfg, n, seed=1, nthread=1, help_starts=True)
    env.set_privileges(2, 0.0, 0.4, 0)
    env.reset(np.arange(n))
    demo = env.start_place == START_PLACES.index("demo")
    assert 22 <= demo.sum() <= 42, "half the starts (pregrasp_demo_share), 3 places the rest"
    assert np.all(env.stage[demo] == 3)
    ids, rows, states = _demo_rows(env)  # each one a recorded state, its box size that run's
    np.testing.assert_allclose(env._qpos[ids], states.qpos[rows], atol=1e-12)
    np.testing.assert_allclose(env.half_size[ids], states.half_size[rows], atol=1e-12)
    lifted = env.lowest_corner_z() > TABLE_TOP_Z + 0.05
    assert (demo & lifted).any() and (demo & ~lifted).any()
    box0 = env.object_pos().copy()
    for _ in range(10):
        action = np.zeros((n, 9))
        action[:, 6] = np.where(env.finger_target < 0.02, -1.0, 1.0)  # keep the grip
        env.step(action)
    moved = np.linalg.norm(env.object_pos() - box0, axis=1)
    assert np.max(moved[demo]) < 0.01, moved[demo]
    assert np.all(env.lowest_corner_z()[demo & lifted] > TABLE_TOP_Z + 0.05)


def test_demo_starts_come_from_the_window_and_their_episodes_fill_the_demo_window():
    """`pregrasp_demo_steps` (50, 100): every demo start is a recorded state from control
    steps 50-99 of its rollout; a range past the rollouts' ends is refused. Through
    PrivilegedVecEnv, stage 3, the curriculum state's window decides where demo starts come
    from at the next reset, every finished demo-start episode (only those) lands in the
    curriculum's demo window if it began in the window's front half (only those), and those
    are counted apart. With `pregrasp_demo_keep_share` 1 demo starts come from every step
    from the window's start on."""
    from privreal.curriculum import Curriculum
    from privreal.train.vecenv import PrivilegedVecEnv

    cfg = task_config("push-grasp")
    pc = dataclasses.replace(
        cfg.privileges,
        pregrasp_start_fraction=1.0,
        pregrasp_demo_episodes=16,
        pregrasp_demo_steps=(50, 100),
        pregrasp_demo_advance_steps=25,
    )
    curriculum = Curriculum("none", pc)
    n = 24
    env = BoxEnv(cfg.replace(privileges=pc), n, seed=2, nthread=1, help_starts=True)
    venv = PrivilegedVecEnv(env, curriculum)
    ids, rows, states = _demo_rows(env)
    assert len(ids) >= 5
    np.testing.assert_allclose(env._qpos[ids], states.qpos[rows], atol=1e-12)
    assert np.all((states.step[rows] >= 50) & (states.step[rows] < 100)), states.step[rows]
    late = dataclasses.replace(pc, pregrasp_demo_steps=(5000, 6000))
    with pytest.raises(BadInput, match="end by step"):
        BoxEnv(cfg.replace(privileges=late), 4, seed=2, nthread=1, help_starts=True)
    keep = dataclasses.replace(pc, pregrasp_demo_keep_share=1.0)
    kept = BoxEnv(cfg.replace(privileges=keep), n, seed=2, nthread=1, help_starts=True)
    _, rows, states = _demo_rows(kept)
    assert len(rows) >= 5 and np.all(states.step[rows] >= 50)
    assert np.any(states.step[rows] >= 100), "past the window: 16 rollouts of 280-375 steps"

    curriculum.state.demo_steps = [0, 25]
    venv.apply_curriculum()
    env.reset(np.arange(n))
    _, rows, states = _demo_rows(env)
    at = states.step[rows]
    assert len(at) >= 3 and np.all(at < 25)
    for _ in range(env.max_steps):
        venv.step(torch.zeros(n, cfg.control.num_actions))
    finished = venv.stats["place_episodes"]
    assert finished.sum() == n, "a held pose: every episode ran to the time limit"
    front = np.sum(at < 12)  # the front half: steps 0-11
    assert venv.stats["demo_front"][0] == front == len(curriculum._demo_window)
    assert 0 < front < finished[START_PLACES.index("demo")] == len(at)
    assert len(curriculum._window) == finished[0] == 0, "every start was helped"


def test_push_starts_span_the_push_to_the_edge_and_high_hands_turn_back_toward_the_side_grasp():
    """Default push place: each box is U(0, 1) of the way from its ordinary draw to the edge
    place (its +y face 4 cm over the edge at the far end, never more); the hand points down
    at mid-height and turns back toward the side grasp by at most 90 deg x its share of the
    12 cm top, so some high hands are well turned."""

    cfg = task_config("push-grasp")
    pc = dataclasses.replace(cfg.privileges, pregrasp_start_fraction=1.0)
    n = 96
    env = BoxEnv(cfg.replace(privileges=pc), n, seed=3, nthread=1, help_starts=True)
    env.set_privileges(3, 0.0, 0.06, 0)
    env.reset(np.arange(n))
    push = env.start_place == START_PLACES.index("push")  # not the demo starts behind the box
    assert push.sum() > 20
    yaw = _box_yaw(env)[push]
    edge_y = cfg.scene.table_center_xy[1] + cfg.scene.table_half_xy[1]
    overhang = env.object_pos()[push, 1] + np.cos(yaw) * cfg.scene.box_size_m[1] / 2 - edge_y
    assert np.max(overhang) <= pc.pregrasp_overhang_m + 1e-3
    assert np.max(overhang) > 0.0, "some boxes already over the edge"
    assert np.min(overhang) < -0.15, "some boxes still at an ordinary start's distance"
    assert np.ptp(overhang) > 0.15
    rot = env._site_xmat[:, env._tcp_site].reshape(-1, 3, 3)[push]
    tilt = np.arccos(np.clip(-rot[:, 2, 2], -1.0, 1.0))  # approach axis from pointing down
    share = _box_frame(env, env.tcp_pos())[push, 2] / pc.pregrasp_push_up_m[1]
    assert np.all(tilt <= pc.pregrasp_push_unturn_rad * np.maximum(share, 0.0) + 0.02)
    assert np.max(tilt) > np.radians(30)


def _hand_box_gap(env: BoxEnv) -> np.ndarray:
    """(N,) m: the TCP's distance from the box's centre in x-y."""
    return np.linalg.norm((env.object_pos() - env.tcp_pos())[:, :2], axis=1)


@pytest.mark.parametrize("cone_deg", [90.0, None])
def test_the_virtual_force_pushes_the_box_away_from_the_hand_never_toward_it(cone_deg):
    """Stage 2, alpha 0.85 (gate radius 25.5 cm), the hand held pointing down behind the
    box's -y face (push starts; boxes yawed up to 30 deg). The force commanded at full along
    +y moves the box away from the hand. Along -y, without `force_cone_deg` it moves the
    box toward the hand; with a 90 deg cone, only the part along the box's -y side is left,
    which slides the box past the hand but never brings it nearer."""

    cfg = task_config("push-grasp")
    privileges = dataclasses.replace(
        cfg.privileges,
        pregrasp_start_fraction=1.0,
        force_cone_deg=cone_deg,
        pregrasp_without_force=False,  # the force on push starts, as on ordinary ones
    )
    n = 48
    toward_hand, nearest = {}, {}
    for direction in (1.0, -1.0):
        env = BoxEnv(cfg.replace(privileges=privileges), n, seed=2, nthread=1, help_starts=True)
        env.set_privileges(2, 0.0, 0.85, 0)
        env.reset(np.arange(n))
        push = _is_push_start(env)
        assert push.sum() > 8
        box0 = env.object_pos()[push, :2].copy()
        line = env.tcp_pos()[push, :2] - box0
        line /= np.linalg.norm(line, axis=1, keepdims=True)
        gap0, gap = _hand_box_gap(env)[push], np.inf
        for _ in range(10):
            action = np.zeros((n, 9))
            action[:, 6] = 1.0
            action[:, 8] = direction  # 0.85 * 6 N = 5.1 N, above sliding friction (<= 5 N)
            env.step(action)
            gap = np.minimum(gap, _hand_box_gap(env)[push])
        nearest[direction] = gap0 - gap
        toward_hand[direction] = np.sum((env.object_pos()[push, :2] - box0) * line, axis=1)
    assert np.mean(toward_hand[1.0] < -0.01) > 0.5, toward_hand[1.0]
    if cone_deg:
        assert np.max(nearest[-1.0]) < 2e-3, nearest[-1.0]
    else:
        assert np.mean(toward_hand[-1.0] > 0.01) > 0.5, toward_hand[-1.0]


def test_in_stage_2_pregrasp_starts_but_setback_get_no_virtual_force():
    """Stage 2, alpha 0.85 (5.1 N per axis, above sliding friction), the hand held open, the
    force commanded at full along +y for 0.4 s: by default (`pregrasp_without_force`) push
    and edge starts' boxes stay put, while setback starts' and ordinary starts' boxes
    (under the gate) slide."""

    cfg = task_config("push-grasp", randomization="none")
    n = 64
    moved, setback = {}, None
    for pregrasp in (1.0, 0.0):
        pc = dataclasses.replace(  # no demo starts without randomization (_helped_env)
            cfg.privileges,
            pregrasp_start_fraction=pregrasp,
            pregrasp_demo_episodes=0,
            gate_over_top_m=None,  # the centre's gate, open at every start place here
        )
        env = BoxEnv(cfg.replace(privileges=pc), n, seed=4, nthread=1, help_starts=True)
        env.set_privileges(2, 0.0, 0.85, 0)
        env.reset(np.arange(n))
        box0 = env.object_pos().copy()
        if pregrasp:
            setback = env.stage == 2
            assert np.all(env.helped) and 8 < setback.sum() < n - 8
        action = np.zeros((n, 9))
        action[:, 6], action[:, 8] = 1.0, 1.0
        for _ in range(10):
            env.step(action)
        moved[pregrasp] = np.linalg.norm((env.object_pos() - box0)[:, :2], axis=1)
    assert np.max(moved[1.0][~setback]) < 3e-3, moved[1.0][~setback]
    assert np.mean(moved[1.0][setback] > 0.01) > 0.6  # not the ones set back ~0 or past the gate
    assert np.mean(moved[0.0] > 0.01) > 0.8


def test_setback_starts_only_in_stage_2_and_the_virtual_force_pushes_the_box_into_the_hand():
    """Stage 2: some open starts wait at the edge grasp pose with the box set back along -y;
    the force alone (hand still, +y at full scale) slides it into the fingers, up to the
    palm. Stage 3 (no force), and stage 2 with a force that only pushes away
    from the hand (`force_cone_deg`), never start that way."""

    cfg = task_config("push-grasp", randomization="none")
    cfg = cfg.replace(  # no demo starts without randomization (_helped_env)
        privileges=dataclasses.replace(
            cfg.privileges, pregrasp_start_fraction=1.0, pregrasp_demo_episodes=0
        ),
        # No reflex: a box the force drives into the hand may wedge between the lower finger
        # and the table's edge above 20 N for 0.2 s (5 of 15 here) and end its episode.
        control=dataclasses.replace(cfg.control, reflex_force_n=None),
    )
    n = 48
    edge_y = cfg.scene.table_center_xy[1] + cfg.scene.table_half_xy[1]
    cone = cfg.replace(privileges=dataclasses.replace(cfg.privileges, force_cone_deg=90.0))
    env = BoxEnv(cone, n, seed=5, nthread=1, help_starts=True)
    env.set_privileges(2, 0.0, 0.85, 0)
    env.reset(np.arange(n))
    at_edge = env.object_pos()[:, 1] > edge_y - 0.1
    assert np.all(at_edge | _is_push_start(env)), "stage 2, a force through a cone: no box set back"
    env = BoxEnv(cfg, n, seed=5, nthread=1, help_starts=True)
    env.set_privileges(3, 0.0, 0.06, 0)
    env.reset(np.arange(n))
    at_edge = env.object_pos()[:, 1] > edge_y - 0.1
    assert np.all(at_edge | _is_push_start(env)), "stage 3: no box set back"
    env.set_privileges(2, 0.0, 0.85, 0)
    env.reset(np.arange(n))
    box0, tcp0 = env.object_pos().copy(), env.tcp_pos().copy()
    setback = (box0[:, 1] < edge_y - 0.06) & ~_is_push_start(env)
    assert setback.sum() > 8 and np.ptp(box0[setback, 1]) > 0.15
    assert np.all(env.finger_target[setback] == 0.04)
    action = np.zeros((n, 9))
    action[:, 6], action[:, 8] = 1.0, 1.0  # open, force +y
    for _ in range(40):
        env.step(action)
    box, tcp = env.object_pos()[setback], env.tcp_pos()[setback]
    np.testing.assert_allclose(tcp, tcp0[setback], atol=0.01)  # the hand stayed
    # Resting against the palm: 3.7 cm of box beyond the TCP along y (the hand box's bottom,
    # hand.stl's), give or take the pads (a box that arrives fast may tip onto the lower finger).
    half_y = cfg.scene.box_size_m[1] / 2
    palm = 0.1034 - (HAND_BOX_POS_M[2] + HAND_BOX_HALF_M[2])
    resting = np.abs(box[:, 1] + half_y - tcp[:, 1] - palm) < 0.01
    assert resting.mean() >= 0.8, box[:, 1]
    assert np.all(box[:, 1] < edge_y + 0.01), "the palm stops it, its centre at the edge"


def test_pregrasp_boxes_lie_like_ordinary_starts_and_the_hand_turns_with_them():
    """The helped box is drawn like an ordinary start's; at the grasp point the TCP sits
    2.5 cm inside the box's +y end, the hand turned by the box's yaw."""

    cfg = task_config("push-grasp")
    cfg = cfg.replace(privileges=dataclasses.replace(cfg.privileges, pregrasp_start_fraction=1.0))
    env = BoxEnv(cfg, 96, seed=3, nthread=1, help_starts=True)
    env.set_privileges(1, 0.3, 0.06, 0)
    env.reset(np.arange(96))
    box, tcp = env.object_pos(), env.tcp_pos()
    yaw = _box_yaw(env)
    through = box[:, 1] < 0.15
    assert through.sum() > 20 and (~through).sum() > 20
    assert np.all(np.abs(box[through, :2] - [0.5, 0.0]) <= 0.08)
    assert np.all(np.abs(yaw) <= np.pi / 6) and np.ptp(yaw[through]) > 0.5
    closed = env.finger_target == 0.0
    assert closed.sum() > 10
    depth = cfg.scene.box_size_m[1] / 2 - 0.025
    expected = box + depth * np.stack([-np.sin(yaw), np.cos(yaw), np.zeros(96)], axis=1)
    np.testing.assert_allclose(tcp[closed], expected[closed], atol=5e-3)
    tcp_x = env._site_xmat[:, env._tcp_site].reshape(-1, 3, 3)[:, :, 0]
    np.testing.assert_allclose(tcp_x[closed, 0], np.cos(yaw[closed]), atol=0.02)
    np.testing.assert_allclose(tcp_x[closed, 1], np.sin(yaw[closed]), atol=0.02)


@pytest.mark.parametrize(("stage", "delta_r", "alpha"), [(1, 0.3, 0.85), (2, 0.0, 0.5)])
def test_the_first_episodes_run_under_the_curriculum_state(stage, delta_r, alpha):
    """A fresh or resumed run's first episodes get the curriculum's privileges, not the
    env's construction default (stage 3), and count for it."""
    from privreal.curriculum import Curriculum, CurriculumState
    from privreal.train.vecenv import PrivilegedVecEnv

    cfg = task_config("push-grasp", randomization="none")
    state = CurriculumState(stage=stage, delta_r=delta_r, alpha=alpha, version=4)
    env = BoxEnv(cfg, 3, seed=0, nthread=1)
    PrivilegedVecEnv(env, Curriculum("full", cfg.privileges, state))
    assert np.all(env.stage == stage) and np.all(env.version == 4)
    np.testing.assert_allclose(env.alpha, alpha)
    table_top = env.model.geom("table").pos[2] + env.model.geom("table").size[2]
    vt_top = env._mocap[:, 0, 2] + env.model.geom("virtual_table").size[2]
    np.testing.assert_allclose(vt_top, table_top - delta_r, atol=1e-9)


def test_pregrasp_episodes_never_reach_the_curriculum():
    import types

    import torch

    venv = _helped_env(1, 0.3, seed=1)
    place = int(venv.env.start_place[0])
    assert START_PLACES[place] in ("through", "edge")

    def step(action):
        td, _, done, _ = venv.step(torch.tensor(action, dtype=torch.float32))
        return types.SimpleNamespace(success=venv.env.succeeded.copy(), obs=td["policy"].numpy())

    assert _into_grasp(venv.env, step), "the scripted grasp succeeds"
    while not venv.stats["place_episodes"].any():  # a success does not end the episode
        step(np.zeros((1, 9)))
    by_place = np.zeros(len(START_PLACES), dtype=int)
    by_place[place] = 1  # one episode, a success, counted at its start place only
    np.testing.assert_array_equal(venv.stats["place_episodes"], by_place)
    np.testing.assert_array_equal(venv.stats["place_successes"], by_place)
    assert venv.curriculum.success_rate is None, "helped episodes never reach the curriculum"


def test_arm_passes_through_the_box_and_a_recording_sees_it():
    """The arm links do not collide with the box; the recording env's distance sensors
    measure how far into the box they went (the hand still collides)."""
    cfg = task_config("push-grasp", randomization="none")
    env = BoxEnv(cfg, 2, seed=0, nthread=1, record=True)
    env.reset(np.arange(2))
    env.step(np.zeros((2, 9)))
    assert env.step_arm_object_distance == pytest.approx([0.05, 0.05]), "cut off at 5 cm"
    import mujoco

    data = mujoco.MjData(env.model)
    data.qpos[:] = env._qpos[0]
    mujoco.mj_forward(env.model, data)
    link5 = data.xpos[env.model.body("panda_link5").id]
    q = env._qpos[0].copy()
    q[env._obj_qadr : env._obj_qadr + 3] = link5  # the box around the forearm, env 0 only
    env._qpos[0] = q
    env.batch.forward(stage=1)
    env.step(np.zeros((2, 9)))
    assert env.step_arm_object_distance[0] < -0.02, "the forearm is inside the box"
    assert env.step_arm_object_distance[1] == pytest.approx(0.05)


def test_fingers_hold_their_limits_under_a_200_n_push():
    """A box wedged between the fingers must not pry them open past 4 cm (a policy did,
    at the default limit softness: 20 N opened a finger 5.6 mm past its limit)."""
    import mujoco

    env = BoxEnv(task_config("push-grasp", randomization="none"), 1, seed=0, nthread=1)
    m = env.model
    data = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, data, 0)
    joints = [m.joint(f"panda_finger_joint{i}") for i in (1, 2)]
    bodies = [m.body(n).id for n in ("panda_leftfinger", "panda_rightfinger")]
    for _ in range(400):  # 2 s, the gripper commanded to 4 cm, 200 N opening each finger
        mujoco.mj_forward(m, data)
        for joint, body in zip(joints, bodies, strict=True):
            data.xfrc_applied[body, :3] = 200.0 * data.xaxis[joint.id]
        mujoco.mj_step(m, data)
    opening = [data.qpos[m.jnt_qposadr[j.id]] for j in joints]
    assert max(opening) < 0.04 + 0.002


def test_success_bounds_how_far_the_pads_press_into_the_box():
    """The scripted side grasp carries the box with its pads 0.6 mm inside it (3 mm while
    closing): a success at the default 4 mm bound, none at 0.3 mm. (A policy had wedged the
    box between open fingers with its pads 5-9 mm inside it.)"""

    def grasp(bound_m: float) -> bool:
        env = make_env(stage=1, delta_r=0.3)
        success = dataclasses.replace(env.cfg.success, pad_penetration_m=bound_m)
        env.cfg = env.cfg.replace(success=success)
        return _side_grasp_with(env)

    assert grasp(0.004) and not grasp(0.0003)


def test_the_virtual_force_is_off_while_both_pads_hold_the_box():
    """Stage 2, alpha 0.85 (5.1 N per axis), pre-grasp starts given the force, the hand held
    still, the force commanded at full along +y then -y for 0.8 s. On boxes held between both
    pads (closed starts) `force_only_on_resting_box` (the default) applies no force, and they
    stay put in the hand; without it the full force acts on them in every step (whether the
    grip then slips depends on contact details: 2.7-4.1 mm on one machine, 0.3 mm on
    another). Boxes not held slide under the force either way."""
    cfg = task_config("push-grasp", randomization="none")
    n = 48
    for resting_only in (True, False):
        pc = dataclasses.replace(
            cfg.privileges,
            pregrasp_start_fraction=1.0,
            pregrasp_without_force=False,
            pregrasp_demo_episodes=0,
            force_only_on_resting_box=resting_only,
        )
        for direction in (1.0, -1.0):
            env = BoxEnv(cfg.replace(privileges=pc), n, seed=3, nthread=1, help_starts=True)
            env.set_privileges(2, 0.0, 0.85, 0)
            env.reset(np.arange(n))
            action = np.zeros((n, 9))
            action[:, 6] = np.where(env.finger_target < 0.02, -1.0, 1.0)  # keep closed / open
            for _ in range(3):  # let the closed fingers settle on the box
                env.step(action)
            held = np.all(env.pad_contacts() > 0, axis=1)
            assert held.sum() >= 4
            rel0, box0 = env.object_pos() - env.tcp_pos(), env.object_pos().copy()
            action[:, 8] = direction
            force_on_held = []
            for _ in range(20):
                env.step(action)
                force_on_held.append(env._xfrc[held, env._obj_body, 1] * direction)
            rel = env.object_pos() - env.tcp_pos()
            assert np.all(np.all(env.pad_contacts() > 0, axis=1)[held]), "still held"
            shift = np.linalg.norm((rel - rel0)[held, :2], axis=1)
            if resting_only:
                assert np.max(np.abs(force_on_held)) == 0.0
                assert np.max(shift) < 1e-3, shift  # the grip settling: 0.6 mm
            else:
                assert np.min(force_on_held) == pytest.approx(0.85 * cfg.privileges.force_max_n)
            slid = np.linalg.norm((env.object_pos() - box0)[~held, :2], axis=1)
            assert np.median(slid) > 0.05, "boxes not held slide under the force"


@pytest.mark.parametrize("resting_only", [True, False])
def test_the_virtual_force_does_not_push_a_box_in_the_air(resting_only):
    """Stage 2, alpha 0.85, the hand pointing down 7 cm from the box's centre (inside the
    gate's 25.5 cm), the box dropped from 5 cm above the table with the force at full along
    +x (5.1 N): it falls straight with `force_only_on_resting_box`, and without it the force
    carries it along x before it lands, 0.12 s later (10 cm here). The velocity gate is set
    loose (2 m/s) so that it does not shut the force on the falling box by itself."""
    env = make_env(
        stage=2,
        delta_r=0.0,
        alpha=0.85,
        force_only_on_resting_box=resting_only,
        delta_v_mps=2.0,
    )
    q = env._qpos[0].copy()
    q[env._obj_qadr + 2] += 0.05
    env._qpos[0] = q
    env.batch.forward(stage=1)
    x0 = env.object_pos()[0, 0]
    action = np.zeros((1, 9))
    action[0, 7] = 1.0
    airborne = 0
    while env.lowest_corner_z()[0] > TABLE_TOP_Z + 0.01:
        env.step(action)
        airborne += 1
        assert airborne < 10, "the box should land within 0.4 s"
    moved = env.object_pos()[0, 0] - x0
    if resting_only:
        assert abs(moved) < 2e-3, moved
    else:
        assert moved > 0.02, moved


@pytest.mark.parametrize("delta_v_mps", [0.25, 2.0])
def test_the_velocity_gate_keeps_the_virtual_force_from_throwing_the_box_off_the_table(
    delta_v_mps,
):
    """Stage 2, alpha 0.85 (5.1 N against about 2.9 N of sliding friction on the 0.3 kg
    box), the hand still at the default start (18 cm from the box's centre), the force at
    full along +y and then -y for 2 s. With the default gate (0.25 m/s x alpha = 0.21 m/s)
    the box is pushed only while it is slower than that, so it peaks within one control
    step's gain above it (measured 0.39 m/s) and stops where it leaves the 25.5 cm radius
    (19 cm on): it stays on the table. With 2 m/s the gate never binds and the box flies off
    the table in under 0.5 s (measured 11 steps, 1.5 m/s). On the wide table: on
    push-grasp's (edge 0.2 m) 19 cm is off it."""
    for direction in (1.0, -1.0):
        cfg = task_config("push-grasp", randomization="none")
        cfg = cfg.replace(scene=dataclasses.replace(cfg.scene, table_half_xy=WIDE_TABLE_HALF_XY))
        cfg = cfg.replace(
            privileges=dataclasses.replace(
                cfg.privileges,
                delta_v_mps=delta_v_mps,
                gate_over_top_m=None,  # the centre's
            )
        )
        env = BoxEnv(cfg, 1, seed=0, nthread=1)
        env.set_privileges(2, 0.0, 0.85, 0)
        env.reset(np.array([0]))
        action = np.zeros((1, 9))
        action[0, 6] = 1.0  # fingers open
        action[0, 8] = direction
        y0 = env.object_pos()[0, 1]
        peak_speed, fell_at = 0.0, None
        for t in range(50):
            if env.step(action).terminated[0]:
                fell_at = t
                break
            v_xy = env._qvel[0, env._obj_dadr : env._obj_dadr + 2]
            peak_speed = max(peak_speed, float(np.linalg.norm(v_xy)))
        if delta_v_mps == 0.25:
            assert fell_at is None, "the box left the table"
            assert peak_speed < 0.5, peak_speed
            moved = (env.object_pos()[0, 1] - y0) * direction
            assert 0.1 < moved < 0.25, moved
        else:
            assert fell_at is not None and fell_at < 13, fell_at
            assert peak_speed > 1.0, peak_speed


def _chattering_step_share(seed: int) -> float:
    """The scripted push-turn-grasp from push-grasp's start `seed`: the share of its control
    steps in which some arm joint's velocity changed sign between at least 4 of the 7 pairs
    of consecutive 5 ms physics steps, above 0.3 rad/s both times (a servo switching between
    its torque limits every physics step)."""
    cfg = task_config("push-grasp")
    env = BoxEnv(cfg, 1, seed=seed, nthread=1, record=True)
    env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
    env.reset(np.array([0]))
    step, chattering = env.step, []

    def recording_step(action):
        result = step(action)
        chattering.append(env.servo_chatter()[0])
        return result

    env.step = recording_step
    push_turn_grasp(env)
    assert len(chattering) > 200
    return float(np.mean(chattering))


def test_the_arm_servos_do_not_chatter_with_the_real_reflected_inertias(monkeypatch):
    """With Franka's reflected rotor inertias (robots/panda.toml) no servo chatters along the
    scripted solution. With Menagerie's 0.1 kg m^2 on every joint, joints 1 and 3 switched
    between +-87 Nm every physics step (+-1.2 rad/s) in about a third of its steps."""
    assert _chattering_step_share(1) == 0.0
    menagerie = {**sim_params(), "armature": [0.1] * 7}
    monkeypatch.setattr(scene, "sim_params", lambda: menagerie)
    assert _chattering_step_share(1) > 0.1


@pytest.mark.parametrize(
    ("delta_r", "arm_object_collision", "touches"),
    [(0.0, True, True), (0.3, True, False), (0.0, False, False)],
)
def test_the_arms_links_collide_with_the_box_at_the_real_table_only(
    delta_r, arm_object_collision, touches
):
    """The box put where the elbow (panda_link4) is: at the real table the link and the box
    touch, the box is pushed out and the reflex's load sees it (the hand touches nothing); in
    stage 1 (Delta_R 0.3) the arm passes through it as through the table, and so it did
    everywhere before `arm_object_collision`."""
    env = make_env(stage=1 if delta_r else 3, delta_r=delta_r)
    if not arm_object_collision:
        cfg = env.cfg.replace(scene=dataclasses.replace(env.cfg.scene, arm_object_collision=False))
        env = BoxEnv(cfg, 1, seed=0, nthread=1)
        env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
        env.reset(np.array([0]))
    data = mujoco.MjData(env.model)
    data.qpos[:] = env._qpos[0]
    mujoco.mj_kinematics(env.model, data)
    q = env._qpos[0].copy()
    q[env._obj_qadr : env._obj_qadr + 3] = data.body("panda_link4").xpos
    env._qpos[0] = q
    env.batch.forward(stage=1)
    start = env.object_pos()[0].copy()
    hold = env.arm_q().copy()
    loads = []
    for _ in range(4):
        env.physics_step(hold, np.full(1, 0.04))
        loads.append(float(env.contact_load()[0]))
    hand_contacts, _ = env.hand_object_contact()
    assert hand_contacts[0] == 0
    if touches:
        assert max(loads) > 1.0, loads  # 9 N at the first step here
        assert np.linalg.norm(env.object_pos()[0, :2] - start[:2]) > 1e-3
    else:
        assert max(loads) == 0.0, loads


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_the_tip_and_grasp_script_pivots_the_box_onto_its_side_and_lifts_it(seed):
    """Pivot-grasp is feasible in stage 3 under the reflex: the script tips the box about its
    far bottom edge onto its side and lifts it from above across its 6 cm. At the success the
    box's z axis (its 6 cm) is horizontal and its centre near the goal (0.05 m), the env's own
    success test (held between both pads, within limits) agreeing. Seed 1 is one of the 7 of
    64 starts it fails from (docs/RESULTS.md, section 28)."""
    cfg = task_config("pivot-grasp")
    env = BoxEnv(cfg, 1, seed=seed, nthread=1, help_starts=False)
    env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
    env.reset(np.array([0]))
    run = tip_and_grasp(env)
    assert run["success"] and run["tilt_deg"] >= 88
    assert abs(env._object_rot()[0][2, 2]) < 0.2  # on its side, not flat
    assert np.linalg.norm(env.object_pos()[0] - env.goal[0]) < 0.05


def test_pivot_grasp_demo_starts_are_tip_and_grasp_states():
    """Pivot-grasp's "demo" place restores states along successful tip-and-grasp rollouts:
    every demo start is a recorded state with its rollout's box, and some start with the
    box tipped onto its side (its z axis within 30 deg of horizontal), which no ordinary
    or other pre-grasp start has."""
    cfg = task_config("pivot-grasp")
    pc = dataclasses.replace(cfg.privileges, pregrasp_start_fraction=1.0, pregrasp_demo_episodes=3)
    cfg = cfg.replace(privileges=pc)
    n = 48
    env = BoxEnv(cfg, n, seed=1, nthread=1, help_starts=True)
    env.set_privileges(3, 0.0, cfg.privileges.alpha_min, 0)
    env.reset(np.arange(n))
    demo = env.start_place == START_PLACES.index("demo")
    assert demo.any() and not demo.all()
    ids, rows, states = _demo_rows(env)
    np.testing.assert_allclose(env._qpos[ids], states.qpos[rows], atol=1e-12)
    np.testing.assert_allclose(env.half_size[ids], states.half_size[rows], atol=1e-12)
    on_side = np.abs(env._object_rot()[:, 2, 2]) < np.sin(np.radians(30))
    assert (demo & on_side).any() and not (~demo & on_side).any()
