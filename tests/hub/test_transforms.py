import numpy as np
import pytest

from hub.contacts import foot_contacts
from hub.demo import demo_dog, demo_human
from hub.formats import read_bvh
from hub.root_frame import to_root_centric
from hub.transforms import mirror, resample, window_bounds, windows
from tests.conftest import shared_path

DOG_WALKS = ["D1_007_KAN01_001", "D1_009_KAN01_001", "D1_009_KAN01_002"]


def _dog(clip: str):
    return read_bvh(shared_path(f"quadruped/ai4animation_mann_dog_bvh/{clip}.bvh.gz"))


def _same_rotations(a: np.ndarray, b: np.ndarray) -> float:
    """Largest quaternion difference up to sign."""
    return float(np.minimum(np.abs(a - b), np.abs(a + b)).max())


@pytest.mark.parametrize(
    "load",
    [lambda: _dog("D1_007_KAN01_001"), lambda: demo_dog("walk"), lambda: demo_human("walk")],
    ids=["dog", "demo-dog", "demo-human"],
)
def test_mirroring_twice_is_the_identity(load):
    motion = load()
    twice = mirror(mirror(motion))
    assert _same_rotations(twice.rotations, motion.rotations) < 1e-12
    assert np.abs(twice.root_positions - motion.root_positions).max() < 1e-12
    assert np.abs(twice.positions() - motion.positions()).max() < 1e-9


def test_mirror_reflects_the_dog_and_swaps_sides():
    motion = _dog("D1_047_KAN01_001")  # a turning clip
    mirrored = mirror(motion)
    sk = motion.skeleton
    expected = motion.positions()[:, sk.mirror_permutation()] * np.array([1.0, -1.0, 1.0])
    # The MANN skeleton is symmetric up to 1.5 mm (RightArm z 0.152 cm), which the leg chains carry.
    assert np.abs(mirrored.positions() - expected).max() < 0.01
    assert np.median(np.abs(mirrored.positions() - expected)) < 1e-3


def test_mirror_of_a_symmetric_skeleton_is_exact():
    motion = demo_human("arm_raise")
    sk = motion.skeleton
    expected = motion.positions()[:, sk.mirror_permutation()] * np.array([1.0, -1.0, 1.0])
    assert np.abs(mirror(motion).positions() - expected).max() < 1e-12


@pytest.mark.parametrize("clip", DOG_WALKS)
def test_resample_60_30_60_keeps_retained_frames_and_interpolates_within_1cm(clip):
    motion = _dog(clip)
    half = resample(motion, 30)
    back = resample(half, 60)
    assert half.fps == 30 and back.fps == 60
    n = back.num_frames
    assert n in (motion.num_frames, motion.num_frames - 1)
    ours, theirs = back.positions(), motion.positions()[:n]
    assert np.array_equal(back.rotations[::2], motion.rotations[:n:2])
    assert np.array_equal(ours[::2], theirs[::2])
    error = np.linalg.norm(ours[1::2] - theirs[1::2], axis=-1)
    assert np.median(error) < 0.01


def test_resample_to_a_non_multiple_rate_keeps_duration():
    motion = demo_human("walk", seconds=2.0)
    out = resample(motion, 25)
    assert out.fps == 25 and abs(out.duration - (out.num_frames - 1) / 25) < 1e-12
    assert out.duration <= motion.duration + 1e-9 and motion.duration - out.duration < 1 / 25


def test_windows_follow_dog_code_tau_and_overlap():
    assert window_bounds(160, 60, 10) == [(0, 60), (50, 110), (100, 160)]
    assert window_bounds(170, 60, 10) == [(0, 60), (50, 110), (100, 160), (110, 170)]
    assert window_bounds(170, 60, 10, cover_tail=False) == [(0, 60), (50, 110), (100, 160)]
    assert window_bounds(59, 60, 10) == []
    parts = windows(demo_dog("walk", seconds=2.0), 60, 10)
    assert all(p.num_frames == 60 for p in parts) and len(parts) == 3


def test_root_centric_frame_of_a_straight_walk():
    motion = demo_dog("walk")  # walks along +X
    pose = to_root_centric(motion)
    assert np.abs(pose.frame.heading).max() < 1e-6
    assert np.abs(pose.frame.origin[:, 2]).max() == 0.0
    assert np.abs(pose.hips_position[:, :2]).max() < 0.05  # hips near the smoothed origin
    assert np.allclose(pose.hips_position[:, 2], motion.positions()[:, 0, 2])


def test_root_centric_frame_follows_a_real_turn():
    motion = _dog("D1_047_KAN01_001")
    pose = to_root_centric(motion)
    world = motion.positions()
    forward = world[:, motion.skeleton.index("Neck"), :2] - world[:, 0, :2]
    neck = pose.positions[:, motion.skeleton.index("Neck")]
    assert np.mean(neck[:, 0] > np.abs(neck[:, 1])) > 0.95  # the neck is ahead of the hips in the frame
    assert np.ptp(np.unwrap(pose.frame.heading)) > np.pi / 2  # the clip turns
    assert np.linalg.norm(forward, axis=-1).min() > 0


def test_foot_contacts_alternate_in_a_walk():
    motion = demo_dog("walk")
    sk = motion.skeleton
    feet = [sk.index(n) for n in ("LeftHand_end", "RightHand_end", "LeftFoot_end", "RightFoot_end")]
    contacts = foot_contacts(motion.positions(), motion.fps, feet)
    assert contacts.shape == (motion.num_frames, 4)
    assert 0.3 < contacts.mean() < 0.95
    assert (np.diff(contacts.astype(int), axis=0) != 0).sum(axis=0).min() >= 4  # each foot lifts and lands


def test_foot_contacts_on_real_dog_sitting():
    motion = _dog("D1_003_KAN01_001")  # sits all clip long
    sk = motion.skeleton
    feet = [sk.index(n) for n in ("LeftFoot_end", "RightFoot_end")]
    assert foot_contacts(motion.positions(), motion.fps, feet).mean() > 0.9
