import numpy as np
import pytest

from hub.demo import DEMO_DOG_CLIPS, DEMO_HUMAN_CLIPS, demo_dog, demo_human, dog_skeleton
from hub.errors import MotionValueError, SourceFormatError
from hub.formats import read_bvh
from hub.formats.units import detect_units
from hub.motion import Motion
from hub.skeleton import Skeleton, infer_left_right
from tests.conftest import shared_path


def test_skeleton_json_round_trip(tmp_path):
    sk = read_bvh(shared_path("quadruped/ai4animation_mann_dog_bvh/D1_003_KAN01_001.bvh.gz")).skeleton
    sk.to_json(tmp_path / "skeleton.json")
    assert Skeleton.from_json(tmp_path / "skeleton.json") == sk


def test_skeleton_json_errors_name_the_file(tmp_path):
    path = tmp_path / "skeleton.json"
    path.write_text('{"format": "motionhub.skeleton/1", "joints": [{"name": "a"}]}')
    with pytest.raises(SourceFormatError, match="skeleton.json: skeleton entry is missing 'parent'"):
        Skeleton.from_json(path)
    path.write_text("{")
    with pytest.raises(SourceFormatError, match="skeleton.json:1: invalid JSON"):
        Skeleton.from_json(path)


def test_skeleton_rejects_bad_structure():
    with pytest.raises(MotionValueError, match="parents must be -1 for joint 0"):
        Skeleton(("a", "b"), (-1, 1), np.zeros((2, 3)))
    with pytest.raises(MotionValueError, match="not unique"):
        Skeleton(("a", "a"), (-1, 0), np.zeros((2, 3)))


def test_left_right_maps_of_the_sources():
    assert ("LeftUpLeg", "RightUpLeg") in dog_skeleton().left_right
    assert infer_left_right(
        [
            "UpperArm_L",
            "UpperArm_R",
            "thigh.L",
            "thigh.R",
            "lfemur",
            "rfemur",
            "LHipJoint",
            "RHipJoint",
            "left_hip",
            "right_hip",
            "lowerback",
        ]
    ) == (
        ("UpperArm_L", "UpperArm_R"),
        ("thigh.L", "thigh.R"),
        ("lfemur", "rfemur"),
        ("LHipJoint", "RHipJoint"),
        ("left_hip", "right_hip"),
    )


def test_mann_dog_rest_frame_mirror_axis(dog_bvh_dir):
    sk = read_bvh(dog_bvh_dir / "D1_003_KAN01_001.bvh.gz").skeleton
    assert sk.mirror_axis() == 0  # BVH z (the side axis of the rest pose) is our x after the axis change


def test_units_detected_for_every_bvh_source():
    cases = {
        "quadruped/ai4animation_mann_dog_bvh/D1_003_KAN01_001.bvh.gz": "cm",
        "human/bandai_namco/dataset-1/dataset-1_bow_normal_001.bvh": "cm",
        "human/bandai_namco/dataset-1/dataset-1_dash_active_001.bvh": "cm",  # its Hips OFFSET is -452 cm: the rest pose misleads
        "human/cmu_subject131/131_02.bvh": "cmu",
        "human/reactidle/002_genuine.bvh": "m",
        "human/sparseposer_skeletons/male_184_97.txt": "m",
    }
    for relative, unit in cases.items():
        assert read_bvh(shared_path(relative)).meta["units"] == unit, relative
    assert detect_units(np.array([[0, 0, 0], [0, 1700.0, 0]]), ("a", "b"))[0] == "mm"


@pytest.mark.parametrize("clip", DEMO_DOG_CLIPS)
def test_demo_dog_clips_are_deterministic_and_valid(clip):
    a, b = demo_dog(clip), demo_dog(clip)
    assert np.array_equal(a.rotations, b.rotations) and np.array_equal(a.root_positions, b.root_positions)
    pos = a.positions()
    toes = [a.skeleton.index(n) for n in ("LeftHand_end", "RightHand_end", "LeftFoot_end", "RightFoot_end")]
    assert np.abs(pos[:, toes, 2].min(axis=1)).max() < 1e-9  # the lowest paw touches the ground every frame
    assert a.skeleton.names[:4] == ("Hips", "Spine", "Spine1", "Neck") and len(a.skeleton.names) == 27
    assert a.meta["source"] == "demo"


def test_demo_dog_skeleton_is_the_mann_dogs():
    """The procedural dog stands in for the MANN mocap: the topology and bone lengths read from the real BVH (its rest
    pose is its own, standing, and its root sits at the origin where the BVH's ROOT OFFSET is ignored anyway)."""
    real = read_bvh(shared_path("quadruped/ai4animation_mann_dog_bvh/D1_007_KAN01_001.bvh.gz")).skeleton
    demo = dog_skeleton()
    assert demo.names == real.names and demo.parents == real.parents
    assert np.allclose(demo.bone_lengths()[1:], real.bone_lengths()[1:], atol=1e-3)  # to the millimetre, as written


@pytest.mark.parametrize("clip", DEMO_HUMAN_CLIPS)
def test_demo_human_clips_are_valid(clip):
    m = demo_human(clip)
    pos = m.positions()
    head = pos[:, m.skeleton.index("Head_end"), 2]
    assert 1.6 < head.max() < 1.85
    if clip == "sit_down":
        assert pos[-1, 0, 2] < 0.65  # seated hips
    if clip == "arm_raise":
        assert pos[:, m.skeleton.index("RightHand_end"), 2].max() > head.max()


def test_demo_dog_paw_raise_lifts_a_front_paw_while_sitting():
    m = demo_dog("paw_raise")
    pos = m.positions()
    raised = (pos[:, m.skeleton.index("LeftHand_end"), 2] > 0.15) & (pos[:, 0, 2] < 0.35)
    assert raised.mean() > 0.2  # SOURCES' paw-raise criterion (front toe > 15 cm, hips < 35 cm)


def test_motion_rejects_nan_and_bad_shapes():
    m = demo_dog("walk", seconds=0.2)
    rot = m.rotations.copy()
    rot[3, 2, 0] = np.nan
    with pytest.raises(MotionValueError, match="rotations has NaN or infinite values \\(first at frame 3\\)"):
        Motion(m.skeleton, 60, m.root_positions, rot)
    with pytest.raises(MotionValueError, match=r"rotations must be \(T, 27, 4\)"):
        Motion(m.skeleton, 60, m.root_positions, rot[:, :5])
