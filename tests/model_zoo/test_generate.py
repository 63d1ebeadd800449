"""ADHERENT's generator: the joypad's Bezier knots and facing clamps against hand-computed values, the blend at its
ends, the stop rule, the footstep extractor on a hand-built two-step sequence, command scripts, and a real walk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from model_zoo.mann.joypad import FACING_CAPS, WalkCommand, blend, desired_trajectory, sticks_from_velocity


def test_bezier_knots_and_velocities_against_hand_computed_values():
    t = np.arange(7) / 6
    forward = desired_trajectory(WalkCommand((0.0, -1.0)))  # P1 = (0.4, 0), P2 = (0.4, 0): x = 0.4 (2t - t^2)
    assert forward.walking_type == "forward"
    assert np.allclose(forward.positions, np.column_stack([0.4 * (2 * t - t**2), np.zeros(7)]))
    assert np.isclose(forward.positions[1, 0], 0.4 * 11 / 36) and np.allclose(forward.velocities, [0.4, 0.0])
    back = desired_trajectory(WalkCommand((0.0, 1.0)))  # a = 0.6, c = -0.6: x = -0.24 (2t - t^2)
    assert back.walking_type == "backward" and np.allclose(back.positions[:, 0], -0.24 * (2 * t - t**2))
    right = desired_trajectory(WalkCommand((1.0, 0.0)))  # P1 = (0.016, 0), P2 = (0, -0.36)
    assert right.walking_type == "sideways"
    assert np.allclose(right.positions[3], [0.008, -0.09]) and np.allclose(right.positions[-1], [0.0, -0.36])
    step = right.positions[4] - right.positions[3]
    assert np.allclose(right.velocities[3], 0.4 * step / np.linalg.norm(step))  # along knot i -> i + 1
    assert np.allclose(right.velocities[-1], right.velocities[-2])  # the last repeats
    half = desired_trajectory(WalkCommand((0.0, -0.5)))  # the stick is normalised: the same curve as a full push
    assert np.allclose(half.positions, forward.positions)
    idle = desired_trajectory(WalkCommand((0.05, 0.0)))
    assert idle.walking_type == "idle" and not idle.positions.any() and not idle.velocities.any()
    assert np.allclose(idle.facings, [1.0, 0.0])
    # an idle motion stick with the facing stick pushed turns on the spot, to the 20 deg cap at the horizon
    on_the_spot = desired_trajectory(WalkCommand((0.05, 0.0), (1.0, 0.0)))
    assert on_the_spot.walking_type == "turn-in-place" and not on_the_spot.positions.any()
    assert not on_the_spot.velocities.any() and np.allclose(
        on_the_spot.facings[-1], [np.cos(-np.pi / 9), np.sin(-np.pi / 9)]
    )
    assert np.allclose(np.arctan2(on_the_spot.facings[:, 1], on_the_spot.facings[:, 0]), -np.pi / 9 * t)


@pytest.mark.parametrize(
    "motion, facing, angle",
    [
        ((0.0, -1.0), (1.0, 0.0), -FACING_CAPS["forward"]),  # facing right, clamped to 20 deg
        ((0.0, -1.0), (-0.1, -1.0), math.atan2(0.1, 1.0)),  # inside the cone: as commanded
        ((0.0, 1.0), (-1.0, 0.0), FACING_CAPS["backward"]),  # 6 deg walking backward
        ((1.0, 0.0), (1.0, 0.0), -FACING_CAPS["sideways_same"]),  # sideways right facing right: 10 deg
        ((1.0, 0.0), (-1.0, 0.0), FACING_CAPS["sideways_opposite"]),  # sideways right facing left: 15 deg
    ],
)
def test_facing_clamps_per_walking_type(motion, facing, angle):
    d = desired_trajectory(WalkCommand(motion, facing))
    angles = np.arctan2(d.facings[:, 1], d.facings[:, 0])
    assert np.allclose(angles, angle * np.arange(7) / 6)  # linear from straight ahead
    assert np.allclose(np.linalg.norm(d.facings, axis=1), 1.0)


def test_blend_is_the_network_at_t0_and_the_user_at_t1():
    rng = np.random.default_rng(0)
    network, user = rng.normal(size=(7, 2)), rng.normal(size=(7, 2))
    b = blend(network, user, 1.5)
    assert np.allclose(b[0], network[0]) and np.allclose(b[-1], user[-1])
    w = 0.5**1.5  # a larger tau keeps the middle knots nearer the network
    assert np.allclose(b[3], (1 - w) * network[3] + w * user[3]) and w < 0.5
    assert np.allclose(blend(network, user, 1.3)[3], (1 - 0.5**1.3) * network[3] + 0.5**1.3 * user[3])


def test_a_velocity_command_is_the_stick_along_it():
    assert sticks_from_velocity((0.3, 0.0)).motion == pytest.approx((0.0, -1.0))
    assert sticks_from_velocity((0.0, 0.2)).motion == pytest.approx((-1.0, 0.0))  # left is the stick's -x
    assert sticks_from_velocity((0.0, 0.0)).idle
    d = desired_trajectory(sticks_from_velocity((0.3, 0.0), facing_deg=10.0))
    assert np.isclose(np.degrees(np.arctan2(d.facings[-1, 1], d.facings[-1, 0])), 10.0)


def _pose(x: float, y: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([x, y, z]), np.eye(3)


def test_footstep_extractor_on_a_hand_built_two_step_sequence():
    """Left stands while the right swings (lifts at step 2, lands at step 10 0.3 m ahead), then the left swings
    (lifts at 13, lands at 20 0.6 m ahead); the walk ends at step 25."""
    from model_zoo.mann.footsteps import DOUBLE_SUPPORT_S, FootstepExtractor

    ex, dt = FootstepExtractor(), 0.02
    for k in range(26):
        right_z = 0.02 if 2 <= k < 10 else 0.0
        left_z = 0.02 if 13 <= k < 20 else 0.0
        right_x = 0.3 if k >= 10 else 0.0
        left_x = 0.6 if k >= 20 else 0.0
        support = 0 if k < 10 else 4 if k < 20 else 1  # left, then right, then left (another vertex)
        ex.update(k * dt, support, [_pose(left_x, 0.1, left_z), _pose(right_x, -0.1, right_z)])
    steps = ex.finish(25 * dt)
    assert [s.foot for s in steps] == ["right", "left", "right", "left"]
    right0, left0, right1, left1 = steps
    assert right0.activation == 0.0 and right0.deactivation == pytest.approx(2 * dt)  # lifted at step 2
    assert left0.activation == 0.0 and left0.deactivation == pytest.approx(13 * dt)
    assert right1.activation == pytest.approx(10 * dt) and np.allclose(right1.position, [0.3, -0.1, 0.0])
    assert right1.deactivation == pytest.approx(25 * dt)  # the last footstep of each foot ends at the final time
    assert left1.activation == pytest.approx(20 * dt) and left1.deactivation == pytest.approx(25 * dt)
    assert np.isclose(left1.yaw, 0.0) and DOUBLE_SUPPORT_S == 0.04


def test_a_pending_footstep_ends_after_double_support_and_close_steps_merge():
    from model_zoo.mann.footsteps import FootstepExtractor

    ex, dt = FootstepExtractor(), 0.02
    for k in range(20):  # the feet never differ in height: nothing lifts; the right steps in place at 10
        support = 0 if k < 10 else 4 if k < 15 else 5
        ex.update(k * dt, support, [_pose(0.0, 0.1, 0.0), _pose(0.01 * (k >= 15), -0.1, 0.0)])
    steps = ex.finish(19 * dt)
    # the first right footstep was pending: ends at the right's next activation... merged with it (1 cm apart)
    rights = [s for s in steps if s.foot == "right"]
    assert len(rights) == 1 and rights[0].deactivation == pytest.approx(19 * dt)
    left = next(s for s in steps if s.foot == "left")
    assert left.deactivation == pytest.approx(19 * dt)


def test_command_scripts_from_json_and_csv_and_their_errors(tmp_path):
    from hub.errors import InputError
    from model_zoo.mann.commands import commands_at, parse_script, read_script

    script = parse_script('[{"t": 0, "motion": [0, -1]}, {"t": 2, "velocity": [0, 0.3], "facing_deg": 5}]')
    held = commands_at(script, np.array([0.0, 1.99, 2.0, 10.0]))
    assert held[0].motion == (0.0, -1.0) and held[1] == held[0] and held[2].motion == pytest.approx((-1.0, 0.0))
    csv = tmp_path / "course.csv"
    csv.write_text("t,motion_x,motion_y,facing_x,facing_y\n0,0,-1,0,0\n\n3,1,0,0.5,0\n")
    assert [c.motion for c in read_script(csv).commands] == [[0.0, -1.0], [1.0, 0.0]]
    bad = {
        '[{"t": 0, "motion": [0, -1.5]}]': "commands.0.motion.1",
        '[{"t": 0, "motion": [0, -1], "speed": 2}]': "commands.0.speed",
        '{"commands": []}': "commands",
        '[{"t": 1, "motion": [0, -1]}, {"t": 1, "motion": [0, 1]}]': "commands[1].t",
        '[{"t": 0}]': "either motion",
        '[{"t": 0, "motion": [0, -1], "velocity": [0, 0]}]': "either motion",
        '[{"t": NaN, "motion": [0, -1]}]': "commands.0.t",
    }
    for text, where in bad.items():
        with pytest.raises(InputError, match=f".*{where.replace('[', '.').replace(']', '.')}"):
            parse_script(text)
    csv.write_text("t,motion_x,motion_y\n0,0,-1\n1,nan,0\n")
    with pytest.raises(InputError, match=r"course.csv:3: .*motion_x"):
        read_script(csv)
    csv.write_text("t,speed\n0,1\n")
    with pytest.raises(InputError, match=r"course.csv:1: the header"):
        read_script(csv)


@pytest.fixture(scope="module")
def walker(real_store):
    """A MANN trained one tiny epoch on the test store's iCub retargets, and the iCub: the loop, not the quality."""
    from hub.robots.icub import ICub, adherent_urdf
    from model_zoo.mann.configuration import preset
    from model_zoo.mann.data import load_episodes, split_samples
    from model_zoo.mann.inference import NumpyMANN
    from model_zoo.mann.training import fit

    episodes = load_episodes(real_store.dataset_dir("motionhub/icub-retargets"))
    cfg = preset("budget", hidden=32, gating_hidden=8, epochs=1, batch_size=256)
    model, _ = fit(cfg, *split_samples(episodes, cfg))
    return NumpyMANN(model), ICub(adherent_urdf())


def test_the_stop_rule_holds_the_yaw_when_the_input_does_not_change(walker):
    from model_zoo.mann.features import DT, Y_SLICES
    from model_zoo.mann.generator import WalkGenerator

    net, robot = walker
    on_the_spot = WalkCommand((0.0, 0.0), (1.0, 0.0))  # not idle: the idle rule leaves it alone
    for rule in (True, False):
        g = WalkGenerator(net, robot, stop_rule=rule)
        x = g.prepare(on_the_spot)
        assert np.allclose(x[:12], 0.0)  # a still history at the start
        g.prepare(on_the_spot)  # the same state again: the normalised input has not moved
        y, omega = net.predict(x)
        y[Y_SLICES["yaw_rate"]] = 1.0
        r = g.apply(y, omega)
        assert r.stopped == rule and np.isclose(r.yaw, 0.0 if rule else DT)


def test_the_idle_rule_holds_the_yaw_while_both_sticks_are_idle(walker):
    from model_zoo.mann.features import DT, Y_SLICES
    from model_zoo.mann.generator import WalkGenerator

    net, robot = walker
    for command, held in ((WalkCommand(), True), (WalkCommand((0.0, 0.0), (-1.0, 0.0)), False)):
        for rule in (True, False):
            g = WalkGenerator(net, robot, stop_rule=False, idle_rule=rule)
            y, omega = net.predict(g.prepare(command))  # the first step: no stop rule can hold it, the input is new
            y[Y_SLICES["yaw_rate"]] = 1.0
            r = g.apply(y, omega)
            assert r.stopped == (rule and held) and np.isclose(r.yaw, 0.0 if rule and held else DT)
    g = WalkGenerator(net, robot, stop_rule=False)  # after the sticks have left idle once, the stop rule's alone
    g.step(WalkCommand((0.0, -1.0)))
    y, omega = net.predict(g.prepare(WalkCommand()))
    y[Y_SLICES["yaw_rate"]] = 1.0
    assert not g.apply(y, omega).stopped


def test_the_input_is_the_history_in_the_local_frame_and_the_blended_future(walker):
    """prepare's vectorised x against the features' and the joypad's own definitions, after the history buffer has
    been compacted."""
    from model_zoo.mann.features import X_SLICES, Y_SLICES, to_local, trajectory_length
    from model_zoo.mann.generator import HISTORY, HISTORY_SPARE, WalkGenerator
    from model_zoo.mann.joypad import TAU, blend, desired_trajectory

    net, robot = walker
    g = WalkGenerator(net, robot)
    command = WalkCommand((0.3, -1.0), (0.5, -1.0))
    results = [g.step(command) for _ in range(HISTORY_SPARE + 20)]
    history = g._history[g._end - HISTORY : g._end]
    assert np.allclose(history[:, :2], [r.base_position[:2] for r in results[-HISTORY:]])
    assert np.allclose(history[:, 2:4], [r.facing for r in results[-HISTORY:]])
    x, past, f = g.prepare(command), history[::10], g.facing[None]
    for block, columns in (("positions", slice(0, 2)), ("facings", slice(2, 4)), ("velocities", slice(4, 6))):
        world = past[:, columns] - (past[-1, :2] if block == "positions" else 0.0)
        assert np.allclose(x[X_SLICES[f"past_{block}"]], to_local(world[None], f)[0].ravel())
    desired, present = desired_trajectory(command), {"positions": (0, 0), "facings": (1, 0), "velocities": (0.4, 0)}
    for block in ("positions", "facings", "velocities"):
        network = np.vstack([present[block], g._prediction[Y_SLICES[f"future_{block}"]].reshape(6, 2)])
        expected = blend(network, getattr(desired, block), TAU[block])[1:]
        if block == "facings":
            expected /= np.linalg.norm(expected, axis=1, keepdims=True)
        assert np.allclose(x[X_SLICES[f"future_{block}"]], expected.ravel())
    positions = np.concatenate([x[X_SLICES["past_positions"]], x[X_SLICES["future_positions"]]]).reshape(1, 12, 2)
    assert np.isclose(x[X_SLICES["trajectory_length"]][0], trajectory_length(positions)[0])


def test_the_feet_and_the_facing_are_pinocchio_fk_of_the_generated_joints(walker):
    """The compiled placement (``kernels.place_feet``) against pinocchio and numpy: the footsteps' poses are the foot
    frames in the world for the step's joints, yaw and base; the facing the unit bisector of the yaw's heading and
    the chest's z axis on the ground."""
    import pinocchio as pin

    from hub.robots.icub import foot_vertices
    from hub.rotations import quat_to_matrix
    from model_zoo.mann.generator import WalkGenerator, yaw_quaternion

    net, robot = walker
    g, started = WalkGenerator(net, robot), 0
    for _ in range(50):
        r = g.step(WalkCommand((0.5, -1.0), (0.3, -1.0)))
        root = robot.placements(np.zeros(32), [robot.base_id])[0]
        rot = quat_to_matrix(yaw_quaternion(np.array([r.yaw]))[0]) @ root.rotation.T  # the URDF root in the world
        origin = r.base_position - rot @ root.translation
        pin.forwardKinematics(robot.model, robot.data, robot.to_q(r.joints))
        frames = [pin.updateFramePlacement(robot.model, robot.data, f) for f in g._frames]
        vertices = np.concatenate([(foot_vertices() @ f.rotation.T + f.translation) @ rot.T for f in frames[1:]])
        vertices += origin  # the support vertex is the lowest, on the ground
        assert r.support_vertex == np.argmin(vertices[:, 2]) and abs(vertices[r.support_vertex, 2]) < 1e-9
        chest = rot[:2] @ frames[0].rotation[:, 2]
        bisector = np.array([np.cos(r.yaw), np.sin(r.yaw)]) + chest / np.linalg.norm(chest)
        assert np.allclose(r.facing, bisector / np.linalg.norm(bisector))
        for step in r.footsteps:
            foot = frames[1 + ("left", "right").index(step.foot)]
            assert np.allclose(step.position, rot @ foot.translation + origin)
            assert np.allclose(step.rotation, rot @ foot.rotation)
        started += len(r.footsteps)
    assert started > 0


def test_the_start_rule_gives_a_standing_robot_the_start_velocities_when_the_stick_leaves_idle(walker):
    from model_zoo.mann.features import X_SLICES, Y_SLICES
    from model_zoo.mann.generator import WalkGenerator

    net, robot = walker
    forward = WalkCommand((0.0, -1.0))
    for rule in (True, False):
        g = WalkGenerator(net, robot, start_rule=rule)
        stand = np.zeros(103)  # a network that holds the posture, joint velocities 0.3, the base and future still
        stand[Y_SLICES["joints"]], stand[Y_SLICES["joint_velocities"]] = g.joints, 0.3
        stand[Y_SLICES["future_facings"]] = np.tile([1.0, 0.0], 6)
        g.prepare(WalkCommand())
        g.apply(stand, np.ones(4) / 4)
        g._history[: g._end, 0] -= np.linspace(1.0, 0.0, g._end)  # it came 1 m in the past second: not at rest
        moving = g.prepare(forward)  # not seen standing yet (its input changed), its base moved: no rule
        assert np.allclose(moving[X_SLICES["joint_velocities"]], 0.3)
        g = WalkGenerator(net, robot, start_rule=rule)
        for _ in range(3):
            g.prepare(WalkCommand())
            g.apply(stand, np.ones(4) / 4)  # from the second step on the input stays the same: standing
        x = g.prepare(forward)
        expected = net.start_joint_velocities if rule else np.full(32, 0.3)
        assert np.allclose(x[X_SLICES["joint_velocities"]], expected, atol=1e-6)
        assert np.allclose(x[X_SLICES["joints"]], stand[Y_SLICES["joints"]])  # the posture stays
        # a robot stalled under a sideways stick, asked forward: the walking type changes while it rests
        g = WalkGenerator(net, robot, start_rule=rule)
        for _ in range(3):
            g.prepare(WalkCommand((-1.0, 0.0)))
            g.apply(stand, np.ones(4) / 4)
        x = g.prepare(forward)
        assert np.allclose(x[X_SLICES["joint_velocities"]], expected, atol=1e-6)
        g.apply(stand, np.ones(4) / 4)
        assert np.allclose(g.prepare(forward)[X_SLICES["joint_velocities"]], 0.3)  # once per change of type
        # the start stands still (zero joint velocities) until the sticks leave idle, from the first step on
        idle, first = WalkGenerator(net, robot, start_rule=rule), WalkGenerator(net, robot, start_rule=rule)
        standing = np.zeros(32) if rule else net.start_joint_velocities
        assert np.allclose(idle.prepare(WalkCommand())[X_SLICES["joint_velocities"]], standing, atol=1e-6)
        assert np.allclose(first.prepare(forward)[X_SLICES["joint_velocities"]], net.start_joint_velocities, atol=1e-6)


def test_a_generated_walk_document(walker):
    from model_zoo.mann.commands import parse_script
    from model_zoo.mann.walk import generate, walk_document

    net, robot = walker
    script = parse_script('[{"t": 0, "motion": [0, -1]}, {"t": 1, "velocity": [0, 0]}]')
    walk = generate(net, robot, script, 2.0)
    assert walk.joints.shape == (101, 32) and np.isfinite(walk.base_position).all()
    assert walk.walking_type[1] == "forward" and walk.walking_type[-1] == "idle"
    doc = walk_document(robot, walk, model="test", revision=None)
    assert doc["frames"] == 101 and len(doc["postural"]["com"]) == 201  # 100 Hz
    assert set(doc["postural"]["links"]) == {"root_link", "chest", "head", "l_foot", "r_foot"}
    assert 0.0 <= doc["zmp"]["fraction_inside"] <= 1.0 and doc["footsteps"] and doc["dcm_plan"]["omega"] > 0
    com = np.array(doc["postural"]["com"])
    assert 0.4 < com[0, 2] < 0.7 and np.isfinite(com).all()  # standing, the iCub's CoM is about half a metre up
    ends = [(s["activation"], s["deactivation"]) for s in doc["footsteps"]]
    assert all(a <= d <= 2.0 for a, d in ends)


def test_a_walk_as_bvh_reads_back_with_pinocchio_positions(walker, tmp_path):
    import pinocchio as pin

    from hub.formats import read_bvh
    from hub.robots.icub_bvh import write_icub_bvh
    from hub.rotations import quat_to_matrix
    from model_zoo.mann.walk import generate

    net, robot = walker
    walk = generate(net, robot, [WalkCommand((0.0, -1.0))] * 20, 0.4)
    write_icub_bvh(robot, walk.joints, walk.base_position, walk.base_quaternion, 50, tmp_path / "walk.bvh")
    back = read_bvh(tmp_path / "walk.bvh")
    t, knee = 15, robot.model.getJointId("l_knee")
    root = robot.placements(np.zeros(32), [robot.base_id])[0]
    rot = quat_to_matrix(walk.base_quaternion[t]) @ root.rotation.T
    origin = walk.base_position[t] - rot @ root.translation
    pin.forwardKinematics(robot.model, robot.data, robot.to_q(walk.joints[t]))
    expected = rot @ robot.data.oMi[knee].translation + origin
    assert back.num_frames == 21 and np.abs(back.positions()[t, back.skeleton.index("l_knee")] - expected).max() < 1e-4


def test_live_batched_steps_equal_single_steps(walker):
    """Several generators stepped through one ``predict_batch`` give what each gives alone (float32: the two paths
    round differently, which 20 autoregressive steps grow to about 1e-3)."""
    from model_zoo.mann.generator import WalkGenerator

    net, robot = walker
    commands = [WalkCommand((0.0, -1.0)), WalkCommand((1.0, 0.0), (1.0, 0.0)), WalkCommand()]
    alone = [WalkGenerator(net, robot) for _ in commands]
    together = [WalkGenerator(net, robot) for _ in commands]
    for _ in range(20):
        for g, c in zip(alone, commands):
            g.step(c)
        x = np.stack([g.prepare(c) for g, c in zip(together, commands)])
        y, omega = net.predict_batch(x)
        single = [net.predict(row) for row in x]
        assert np.allclose(y, [s[0] for s in single], atol=1e-4) and np.allclose(omega, [s[1] for s in single])
        for g, yi, wi in zip(together, y, omega):
            g.apply(yi, wi)
    for a, b in zip(alone, together):
        assert np.allclose(a.joints, b.joints, atol=1e-2) and np.allclose(a.base_position, b.base_position, atol=1e-2)


def _footstep(foot: str, x: float, y: float, start: float = 0.0, end: float | None = None):
    from model_zoo.mann.footsteps import Footstep

    return Footstep(foot, start, end, np.array([x, y, 0.0]), np.eye(3))


def test_the_support_polygon_and_the_zmp_distance_outside_it():
    """Two feet side by side: the hull of their boxes; a point inside is 0 m out, one beyond an edge its distance."""
    from hub.robots.icub import foot_vertices
    from model_zoo.mann.postural import _outside_distance, support_polygon

    steps = [_footstep("left", 0.0, 0.1), _footstep("right", 0.0, -0.1, end=1.0)]
    corners = foot_vertices()[:, :2]
    front, back = corners[:, 0].max(), corners[:, 0].min()
    polygon = support_polygon(steps, 0.5)
    assert len(polygon) >= 4 and np.isclose(polygon[:, 0].max(), front) and np.isclose(polygon[:, 0].min(), back)
    assert _outside_distance(np.array([0.5 * (front + back), 0.0]), polygon) == 0.0
    assert _outside_distance(np.array([front + 0.07, 0.0]), polygon) == pytest.approx(0.07)
    assert _outside_distance(np.array([0.5 * (front + back), 0.1 + corners[:, 1].max() + 0.03]), polygon) == (
        pytest.approx(0.03)
    )
    alone = support_polygon(steps, 1.5)  # the right foot has lifted: the left foot's box alone
    assert np.isclose(alone[:, 1].min(), 0.1 + corners[:, 1].min())
    assert _outside_distance(np.zeros(2), np.zeros((0, 2))) == float("inf")  # no support: in the air


def test_zmp_check_of_a_still_and_an_accelerating_com():
    """A CoM at rest over the feet has its ZMP under it; one accelerating forward at a has it a * h / g behind."""
    from model_zoo.mann.postural import GRAVITY, Postural, zmp_check

    fps, n, h = 100, 200, 0.55
    steps = [_footstep("left", 0.0, 0.1), _footstep("right", 0.0, -0.1)]
    still = np.tile([0.0, 0.0, h], (n, 1))

    def check(com):
        return zmp_check(Postural(fps, np.zeros((n, 32)), com, np.zeros((n, 4)), {}, com), steps)

    assert check(still)["fraction_inside"] == 1.0 and check(still)["worst_excursion_cm"] == 0.0
    aside = check(still + [0.0, 0.5, 0.0])  # 0.5 m to the left of the centre: out by 0.5 - the left box's edge
    assert aside["fraction_inside"] == 0.0 and np.allclose(aside["outside_m"], aside["outside_m"][0])
    assert 0.3 < aside["outside_m"][0] < 0.45
    a, t = 3.0, np.arange(n) / fps
    pushed = check(np.column_stack([0.5 * a * t**2, np.zeros(n), np.full(n, h)]))
    inner = slice(5, n - 5)  # the ends have no second difference
    assert np.allclose(pushed["zmp"][inner, 0], 0.5 * a * t[inner] ** 2 - h / GRAVITY * a, atol=1e-6)
    assert pushed["outside_m"][inner].max() > 0.1  # the CoM runs off the feet
    # a 5 mm step of the base (the leg odometry re-anchoring) is metres of raw c'' but nothing a controller tracks
    jumped = still.copy()
    jumped[n // 2 :, 0] += 0.005
    raw = check(jumped)
    assert raw["fraction_inside"] < 1.0 and raw["worst_excursion_cm"] > 5.0
    assert raw["controller"]["fraction_inside"] == 1.0 and raw["controller"]["com_sigma_s"] > 0
    assert check(still + [0.0, 0.5, 0.0])["controller"]["fraction_inside"] == 0.0  # low-passed, still beside the feet
