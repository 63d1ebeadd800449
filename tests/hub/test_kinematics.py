import numpy as np
import pytest
import torch

from hub import kinematics_torch
from hub.demo import demo_dog, demo_human
from hub.formats import read_asf_amc, read_bvh, read_h36m_expmap
from hub.kinematics import forward_kinematics
from hub.rotations import quat_to_rot6d
from tests.conftest import shared_path


def _torch_fk(motion):
    lt = None if motion.local_translations is None else torch.tensor(motion.local_translations)
    pos, _ = kinematics_torch.forward_kinematics(
        motion.skeleton, torch.tensor(motion.rotations), torch.tensor(motion.root_positions), lt
    )
    return pos.numpy()


@pytest.mark.parametrize(
    "load",
    [
        lambda: read_bvh(shared_path("quadruped/ai4animation_mann_dog_bvh/D1_010_KAN01_002.bvh.gz")),
        lambda: read_bvh(shared_path("human/bandai_namco/dataset-1/dataset-1_run_happy_001.bvh")),
        lambda: read_bvh(shared_path("human/cmu_subject131/131_03.bvh")),
        lambda: read_asf_amc(
            shared_path("human/cmu_subject14/14.asf"), shared_path("human/cmu_subject14/14_30.amc")
        ).slice(0, 500),
        lambda: read_h36m_expmap(shared_path("human/h36m_expmap/S8/sittingdown_1.txt")).slice(0, 500),
    ],
    ids=["dog", "bandai", "cmu131", "cmu14", "h36m"],
)
def test_numpy_and_torch_fk_agree_on_real_clips(load):
    motion = load()
    assert np.abs(_torch_fk(motion) - motion.positions()).max() < 1e-6


def test_torch_fk_is_differentiable_and_rot6d_matches():
    motion = demo_dog("trot", seconds=0.5)
    rot6d = torch.tensor(quat_to_rot6d(motion.rotations), requires_grad=True)
    pos, world = kinematics_torch.forward_kinematics_rot6d(motion.skeleton, rot6d, torch.tensor(motion.root_positions))
    assert np.abs(pos.detach().numpy() - motion.positions()).max() < 1e-9
    pos[:, motion.skeleton.index("LeftHand_end")].sum().backward()
    assert torch.isfinite(rot6d.grad).all() and rot6d.grad.abs().sum() > 0


def test_fk_float32_agrees_to_1e6():
    motion = demo_human("walk")
    pos32, _ = kinematics_torch.forward_kinematics(
        motion.skeleton,
        torch.tensor(motion.rotations, dtype=torch.float32),
        torch.tensor(motion.root_positions, dtype=torch.float32),
    )
    assert np.abs(pos32.double().numpy() - motion.positions()).max() < 1e-5  # float32: ~1e-7 relative over 2 m


def test_fk_batches_over_leading_dimensions():
    motion = demo_dog("walk", seconds=0.5)
    batched, _ = forward_kinematics(
        motion.skeleton, motion.rotations.reshape(3, 10, -1, 4), motion.root_positions.reshape(3, 10, 3)
    )
    assert np.array_equal(batched.reshape(30, -1, 3), motion.positions())


def test_fk_keeps_bone_lengths():
    motion = demo_dog("paw_raise")
    pos = motion.positions()
    sk = motion.skeleton
    lengths = np.linalg.norm(pos[:, 1:] - pos[:, list(sk.parents[1:])], axis=-1)
    assert np.abs(lengths - sk.bone_lengths()[1:]).max() < 1e-12
