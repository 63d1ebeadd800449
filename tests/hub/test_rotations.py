import numpy as np
import pytest
import torch

from hub import rotations as R
from hub import rotations_torch as RT
from hub.errors import MotionValueError

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "xyz", "xzy", "yxz", "yzx", "zxy", "zyx"]


@pytest.fixture
def quats() -> np.ndarray:
    q = np.random.default_rng(0).normal(size=(500, 4))
    return R.quat_canonical(q / np.linalg.norm(q, axis=-1, keepdims=True))


def test_numpy_conversions_round_trip_to_1e9(quats):
    m = R.quat_to_matrix(quats)
    assert np.abs(R.matrix_to_quat(m) - quats).max() < 1e-9
    assert np.abs(R.rot6d_to_matrix(R.matrix_to_rot6d(m)) - m).max() < 1e-9
    assert np.abs(R.matrix_to_quat(R.rot6d_to_matrix(R.quat_to_rot6d(quats))) - quats).max() < 1e-9
    raw = np.random.default_rng(1).normal(size=(500, 6))  # not orthonormal
    assert np.array_equal(R.rot6d_orthonormal(raw), R.matrix_to_rot6d(R.rot6d_to_matrix(raw)))
    assert np.abs(R.axis_angle_to_matrix(R.matrix_to_axis_angle(m)) - m).max() < 1e-9
    assert np.abs(R.axis_angle_to_quat(R.quat_to_axis_angle(quats)) - quats).max() < 1e-9
    for order in ORDERS:
        assert np.abs(R.euler_to_matrix(R.matrix_to_euler(m, order), order) - m).max() < 1e-9, order
        assert np.abs(R.euler_to_quat(R.matrix_to_euler(m, order), order) - quats).max() < 1e-9, order


def test_torch_conversions_round_trip_and_match_numpy(quats):
    q = torch.tensor(quats, dtype=torch.float64)
    m = RT.quat_to_matrix(q)
    assert np.abs(m.numpy() - R.quat_to_matrix(quats)).max() < 1e-12
    assert (RT.matrix_to_quat(m) - q).abs().max() < 1e-9
    assert (RT.rot6d_to_matrix(RT.matrix_to_rot6d(m)) - m).abs().max() < 1e-9
    assert (RT.axis_angle_to_matrix(RT.matrix_to_axis_angle(m)) - m).abs().max() < 1e-9
    assert np.abs(RT.matrix_to_axis_angle(m).numpy() - R.matrix_to_axis_angle(m.numpy())).max() < 1e-9
    for order in ORDERS:
        angles = RT.matrix_to_euler(m, order)
        assert (RT.euler_to_matrix(angles, order) - m).abs().max() < 1e-9, order
        assert np.abs(angles.numpy() - R.matrix_to_euler(m.numpy(), order)).max() < 1e-9, order


def test_bvh_channel_order_is_intrinsic():
    """Zrotation Xrotation Yrotation means R = Rz Rx Ry (SOURCES.md, verified)."""
    a, b, c = 0.3, -0.7, 1.1
    rz = R.euler_to_matrix(np.array([a, 0, 0]), "ZXY")
    rx = R.euler_to_matrix(np.array([b, 0, 0]), "XYZ")
    ry = R.euler_to_matrix(np.array([c, 0, 0]), "YXZ")
    assert np.abs(R.euler_to_matrix(np.array([a, b, c]), "ZXY") - rz @ rx @ ry).max() < 1e-12


def test_quat_multiply_matches_matrix_product(quats):
    a, b = quats[:250], quats[250:]
    assert np.abs(R.quat_to_matrix(R.quat_multiply(a, b)) - R.quat_to_matrix(a) @ R.quat_to_matrix(b)).max() < 1e-12
    t = RT.quat_multiply(torch.tensor(a), torch.tensor(b)).numpy()
    assert np.abs(t - R.quat_multiply(a, b)).max() < 1e-12


def test_torch_conversions_have_finite_gradients_at_identity():
    v = torch.zeros(3, 3, dtype=torch.float64, requires_grad=True)
    RT.axis_angle_to_matrix(v).sum().backward()
    assert torch.isfinite(v.grad).all()


def test_unknown_rotation_order_is_rejected():
    with pytest.raises(MotionValueError, match="unknown rotation order 'ZZY'"):
        R.euler_to_matrix(np.zeros(3), "ZZY")
    with pytest.raises(MotionValueError, match="mixes upper and lower"):
        RT.euler_to_matrix(torch.zeros(3), "ZxY")


def test_shape_errors_name_the_shape():
    with pytest.raises(MotionValueError, match=r"\(\.\.\., 4\), got \(3, 3\)"):
        R.quat_to_matrix(np.zeros((3, 3)))
