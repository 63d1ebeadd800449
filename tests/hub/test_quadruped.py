"""Dog motion onto the Unitree quadrupeds (eqs. 24-25 of Imitation from Videos) on real held-out mocap clips."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eval.metrics import foot_skating
from hub.errors import InputError, MotionValueError, SourceFormatError
from hub.formats import read_amp_json, read_bvh, write_amp_json
from hub.robots.quadruped import JOINT_NAMES, ROBOTS, bounded_urdf, load_quadruped
from hub.robots.quadruped_retarget import DogKeypoints, QuadrupedRetargeter
from model_zoo.lifting.data import mann_to_video_dog
from model_zoo.lifting.keypoints import video_dog
from tests.conftest import shared_path

WALK, SIT_STAND = "D1_008_KAN01_002", "D1_005_KAN01_001"  # held out of lifting's training: walk, sit-stand
HKU = "quadruped/hku_imitation_from_video/datasets/video_motion_limp_aliengo/walk_turn.txt"


def _dog(clip: str, start: int, stop: int) -> DogKeypoints:
    motion = read_bvh(shared_path(f"quadruped/ai4animation_mann_dog_bvh/{clip}.bvh.gz"))
    return DogKeypoints.from_positions(motion.skeleton.names, motion.positions()[start:stop], motion.fps)


@pytest.fixture(scope="module")
def aliengo():
    shared_path(ROBOTS["aliengo"].urdf)
    return QuadrupedRetargeter(load_quadruped("aliengo"))


@pytest.fixture(scope="module")
def walk(aliengo):
    dog = _dog(WALK, 420, 720)  # the walking part (the clip starts lying down)
    return dog, aliengo.retarget(dog)


def test_the_three_robots_load_by_name_with_every_joint_bounded():
    shared_path(ROBOTS["aliengo"].urdf)
    for name in ROBOTS:
        robot = load_quadruped(name)
        assert robot.model.nq == 19 and robot.model.nv == 18
        assert np.isfinite(robot.lower).all() and np.isfinite(robot.upper).all() and (robot.lower < robot.upper).all()
        assert (robot.velocity_limit > 0).all() and (robot.effort_limit > 0).all()
        assert np.allclose(np.abs(robot.hips[:, 1]), robot.hips[0, 1]) and robot.hips[0, 0] > 0 > robot.hips[2, 0]
    aliengo = load_quadruped("aliengo")
    thigh = JOINT_NAMES.index("FL_thigh_joint")
    assert np.degrees([aliengo.lower[thigh], aliengo.upper[thigh]]) == pytest.approx([-120.0, 240.0])  # const.xacro
    assert aliengo.leg_length == pytest.approx(0.5) and aliengo.foot_radius == pytest.approx(0.0265)


def test_a_continuous_joint_without_limits_and_an_unknown_robot_are_refused(tmp_path):
    urdf = tmp_path / "r.urdf"
    urdf.write_text(
        '<robot name="r"><link name="a"/><link name="b"/><joint name="x_thigh_joint" type="continuous">'
        '<parent link="a"/><child link="b"/></joint></robot>'
    )
    with pytest.raises(SourceFormatError, match="x_thigh_joint"):
        bounded_urdf(urdf, {})
    assert 'lower="-1.0"' in bounded_urdf(urdf, {"thigh_joint": (-1.0, 2.0)})
    with pytest.raises(InputError, match="aliengo"):
        load_quadruped("spot")


def test_a_held_out_walk_on_aliengo_stays_in_limits_on_the_ground_and_tracks_its_keypoints(walk, aliengo):
    dog, result = walk
    joints, robot = result.motion.joint_angles, aliengo.robot
    assert result.converged.all()
    assert (joints >= robot.lower - 1e-9).all() and (joints <= robot.upper + 1e-9).all()
    assert result.velocity_exceedances() == []
    assert result.toes_world[..., 2].min() > -0.005
    assert np.median(result.keypoint_error) < 0.003 and result.keypoint_error.max() < 0.02
    # a walking AlienGo stands at 0.25-0.35 m (the HKU video retargets: 0.305-0.335 m)
    assert 0.25 < np.median(result.motion.root_positions[:, 2]) < 0.35
    assert foot_skating(result.toes_world, dog.fps) <= 2 * foot_skating(dog.toes, dog.fps) + 0.01


def test_each_robot_leg_follows_the_same_paw_of_the_skeleton(walk):
    """Leg by leg against the skeleton itself (not the keypoints the retargeter read): AlienGo's FL, FR, RL and RR
    toes go where the dog's left fore, right fore, left hind and right hind paws go (scaled by lambda), and stand on
    the side of the body they belong to."""
    dog, result = walk
    motion = read_bvh(shared_path(f"quadruped/ai4animation_mann_dog_bvh/{WALK}.bvh.gz"))
    names = ("LeftHand_end", "RightHand_end", "LeftFoot_end", "RightFoot_end")  # FL, FR, RL, RR
    paws = motion.positions()[420:720][:, [motion.skeleton.names.index(n) for n in names]] * result.scale
    apart = np.linalg.norm(result.toes_world[:, :, None, :2] - paws[:, None, :, :2], axis=-1)  # (T, robot, paw)
    assert ((apart.argmin(axis=2) == np.arange(4)).mean(axis=0) > 0.9).all()
    own, mirrored = np.median(apart[:, range(4), range(4)], axis=0), np.median(apart[:, range(4), [1, 0, 3, 2]], axis=0)
    assert (own < 0.6 * mirrored).all(), (own, mirrored)
    left = dog.left / np.linalg.norm(dog.left, axis=1, keepdims=True)
    side = np.median(np.einsum("tkj,tj->tk", result.toes_world - result.motion.root_positions[:, None], left), axis=0)
    assert side[0] > 0.05 and side[2] > 0.05 and side[1] < -0.05 and side[3] < -0.05, side


def test_the_result_does_not_depend_on_where_the_clip_starts(aliengo):
    dog = _dog(SIT_STAND, 0, 240)
    full = aliengo.retarget(dog).motion.joint_angles
    for start in np.random.default_rng(7).integers(1, 200, 10):
        part = aliengo.retarget(dog.slice(int(start))).motion.joint_angles
        assert np.degrees(np.abs(part - full[start:])).max() < 1.0, f"start offset {start}"


def test_a1_and_go1_take_the_same_dog_with_no_code_change(walk):
    dog, _ = walk
    for name in ("a1", "go1"):
        result = QuadrupedRetargeter(load_quadruped(name)).retarget(dog.slice(0, 120))
        robot = load_quadruped(name)
        assert result.converged.all(), name
        assert (result.motion.joint_angles >= robot.lower - 1e-9).all(), name
        assert (result.motion.joint_angles <= robot.upper + 1e-9).all(), name
        assert np.median(result.keypoint_error) < 0.005, name


def test_the_lifted_video_dog_points_retarget_like_the_skeleton(aliengo):
    motion = read_bvh(shared_path(f"quadruped/ai4animation_mann_dog_bvh/{WALK}.bvh.gz"))

    points = motion.positions()[420:540][:, mann_to_video_dog(motion.skeleton)]
    dog = DogKeypoints.from_positions(video_dog().names, points, motion.fps)
    assert dog.keypoint_set == "video-dog"
    result = aliengo.retarget(dog)
    assert result.converged.all() and result.toes_world[..., 2].min() > -0.005
    assert 0.25 < np.median(result.motion.root_positions[:, 2]) < 0.4


def test_bad_dog_input_names_what_is_wrong():
    with pytest.raises(MotionValueError, match="MANN dog skeleton"):
        DogKeypoints.from_positions(["a", "b"], np.zeros((5, 2, 3)), 30)
    with pytest.raises(MotionValueError, match="T >= 2"):
        DogKeypoints.from_positions(["a"], np.zeros((5, 2, 3)), 30)
    names = list(video_dog().names)
    positions = np.ones((4, len(names), 3))
    positions[2, 0, 0] = np.nan
    with pytest.raises(MotionValueError, match="frame 2"):
        DogKeypoints.from_positions(names, positions, 30)


def test_the_amp_file_reads_back_with_the_hku_layout(walk, tmp_path):
    _, result = walk
    hku = read_amp_json(shared_path(HKU), leg_order="FL_FR_RL_RR")
    for order in ("FL_FR_RL_RR", "FR_FL_RR_RL"):
        out = tmp_path / f"walk_{order}.txt"
        write_amp_json(result.motion, out, leg_order=order)
        back = read_amp_json(out, leg_order=order)
        assert np.abs(back.joint_angles - result.motion.joint_angles).max() < 1e-5
        assert np.abs(back.toe_positions - result.motion.toe_positions).max() < 1e-5
        data = json.loads(out.read_text())
        assert {len(f) for f in data["Frames"]} == {61} and set(data) >= {"LoopMode", "FrameDuration", "Frames"}
    # the same kind of values as the HKU video retargets: toes below the hips in the base frame, legs FL FR RL RR
    toes = result.motion.toe_positions.reshape(-1, 4, 3)
    hku_toes = hku.toe_positions.reshape(-1, 4, 3)
    assert np.sign(np.median(toes[..., :2], axis=0)).tolist() == np.sign(np.median(hku_toes[..., :2], axis=0)).tolist()
    assert abs(np.median(toes[..., 2]) - np.median(hku_toes[..., 2])) < 0.08
