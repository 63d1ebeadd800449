"""Retargeting every human source onto the canonical human, and the trackers."""

import numpy as np
import pytest

from hub.formats import read_asf_amc, read_bvh, read_deepmimic, read_h36m_expmap
from hub.human_body import SOURCE_MAPS, TRACKERS, _targets, canonical_human, retarget_to_canonical, tracker_poses
from hub.kinematics import forward_kinematics
from tests.conftest import shared_path

CASES = {
    "bandai": lambda: read_bvh(shared_path("human/bandai_namco/dataset-2/dataset-2_walk_normal_001.bvh")),
    "cmu-bvh": lambda: read_bvh(shared_path("human/cmu_subject131/131_01.bvh")),
    "cmu-asf": lambda: read_asf_amc(
        shared_path("human/cmu_subject14/14.asf"), shared_path("human/cmu_subject14/14_30.amc")
    ).slice(0, 1200),
    "h36m": lambda: read_h36m_expmap(shared_path("human/h36m_expmap/S7/sitting_2.txt")).slice(0, 1200),
    "reactidle": lambda: read_bvh(shared_path("human/reactidle/003_genuine.bvh"), root_offset="add"),
    "deepmimic": lambda: read_deepmimic(shared_path("human/deepmimic/motions/humanoid3d_walk.txt")),
}
LIMB_BONES = [f"{s}{b}" for s in ("Left", "Right") for b in ("ForeArm", "Hand", "Leg", "Foot", "Toe")] + ["Head"]


def _bone_angles(canon_pos, targets, skeleton, names):
    out = []
    for name in names:
        j = skeleton.index(name)
        p = skeleton.parents[j]
        a, b = canon_pos[:, j] - canon_pos[:, p], targets[:, j] - targets[:, p]
        ok = np.linalg.norm(b, axis=-1) > 0.02
        cos = np.sum(a * b, -1)[ok] / np.linalg.norm(a, axis=-1)[ok] / np.linalg.norm(b, axis=-1)[ok]
        out.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return np.concatenate(out)


@pytest.mark.parametrize("key", sorted(CASES))
def test_limb_bones_follow_the_source_exactly(key):
    motion = CASES[key]()
    canon = retarget_to_canonical(motion, SOURCE_MAPS[key])
    sk = canon.skeleton
    assert sk == canonical_human()
    pos, world = forward_kinematics(motion.skeleton, motion.rotations, motion.root_positions, motion.local_translations)
    targets = _targets(SOURCE_MAPS[key], sk, motion.skeleton, pos, world)
    angles = _bone_angles(canon.positions(), targets, sk, LIMB_BONES)
    assert np.percentile(angles, 99) < 0.5, key


@pytest.mark.parametrize("key", ["bandai", "deepmimic"])
def test_walkers_face_where_they_go_and_stand_on_the_floor(key):
    canon = retarget_to_canonical(CASES[key](), SOURCE_MAPS[key])
    sk = canon.skeleton
    pos, world = forward_kinematics(sk, canon.rotations, canon.root_positions)
    velocity = np.gradient(pos[:, 0, :2], axis=0)
    heading = velocity / np.linalg.norm(velocity, axis=1, keepdims=True)
    for joint in ("Hips", "Head"):
        forward = world[:, sk.index(joint), :2, 0]
        assert np.median(np.sum(forward * heading, axis=1)) > 0.9, joint
    toes = pos[:, [sk.index("LeftToe_end"), sk.index("RightToe_end")], 2].min(axis=1)
    assert abs(np.percentile(toes, 1)) < 1e-9 and np.median(toes) < 0.03
    assert 0.9 < np.median(pos[:, 0, 2]) < 1.05


def test_seated_sources_stay_seated():
    for key in ("cmu-asf", "h36m"):
        canon = retarget_to_canonical(CASES[key](), SOURCE_MAPS[key])
        hips = canon.positions()[:, 0, 2]
        assert np.percentile(hips, 20) < 0.7 and hips.max() > 0.85, (
            key
        )  # seated a fifth of the time or more, standing at some point


def test_trackers_are_rigid_offsets():
    canon = retarget_to_canonical(CASES["bandai"](), SOURCE_MAPS["bandai"])
    sk = canon.skeleton
    pos, world = forward_kinematics(sk, canon.rotations, canon.root_positions)
    t_pos, t_rot = tracker_poses(sk, pos, world)
    for k, tracker in enumerate(TRACKERS):
        j = sk.index(tracker.joint)
        local = np.einsum("tji,tj->ti", world[:, j], t_pos[:, k] - pos[:, j])
        assert np.abs(local - tracker.offset).max() < 1e-12 and np.array_equal(t_rot[:, k], world[:, j])
    head = sk.index("Head")
    assert np.median(t_pos[:, 0, 2] - pos[:, head, 2]) > 0.03  # the headset sits above the base of the skull
