"""Metrics against hand-computed cases and independent computations."""

import numpy as np
import pytest
from scipy.spatial import procrustes

from eval.metrics import foot_skating, jitter, joint_rmse_deg, mpjpe, mpjve, n_mpjpe, p_mpjpe, per_joint_mpjpe
from eval.synchrony import limb_synchrony, step_events
from hub.errors import MotionValueError
from hub.rotations import axis_angle_to_matrix


@pytest.fixture
def poses() -> np.ndarray:
    return np.random.default_rng(1).normal(size=(50, 17, 3))


def test_mpjpe_of_a_1cm_shift_of_every_joint_but_the_root(poses):
    shifted = poses.copy()
    shifted[:, 1:] += np.array([0.01, 0.0, 0.0])
    assert mpjpe(shifted, poses) == pytest.approx(0.01 * 16 / 17)
    assert mpjpe(poses + 0.01, poses) == pytest.approx(0.0, abs=1e-12)  # root-relative
    assert mpjpe(poses + np.array([0.0, 0.03, 0.04]), poses, root=None) == pytest.approx(0.05)
    per_joint = per_joint_mpjpe(shifted, poses)
    assert per_joint[0] == 0 and np.allclose(per_joint[1:], 0.01)


def test_p_mpjpe_is_invariant_to_similarity_and_matches_scipy(poses):
    r = axis_angle_to_matrix(np.array([0.3, -1.2, 0.5]))
    moved = 2.5 * poses @ r.T + np.array([1.0, -2.0, 0.5])
    assert p_mpjpe(moved, poses) == pytest.approx(0.0, abs=1e-9)
    noisy = poses + np.random.default_rng(2).normal(scale=0.05, size=poses.shape)
    ours = p_mpjpe(noisy, poses)
    # scipy's procrustes standardises both sets; undo its scaling on one frame to compare the aligned error.
    for t in range(3):
        m1, m2, _ = procrustes(poses[t], noisy[t])
        norm = np.linalg.norm(poses[t] - poses[t].mean(axis=0))
        scipy_err = np.linalg.norm((m2 - m1) * norm, axis=-1).mean()
        assert p_mpjpe(noisy[t : t + 1], poses[t : t + 1]) == pytest.approx(scipy_err, rel=1e-6)
    assert 0 < ours < mpjpe(noisy, poses)


def test_p_mpjpe_fixes_reflections():
    a = np.random.default_rng(3).normal(size=(1, 10, 3))
    mirrored = a * np.array([1.0, -1.0, 1.0])
    assert p_mpjpe(mirrored, a) > 0.1  # a mirror image is not a rotation


def test_n_mpjpe_undoes_scale_only(poses):
    assert n_mpjpe(1.7 * poses, poses) == pytest.approx(0.0, abs=1e-12)
    r = axis_angle_to_matrix(np.array([0.0, 0.0, 0.5]))
    assert n_mpjpe(poses @ r.T, poses) > 0.1


def test_mpjve_in_metres_per_second(poses):
    drift = poses + np.arange(50)[:, None, None] * np.array([0.001, 0, 0])  # 1 mm per frame
    assert mpjve(drift, poses, fps=60) == pytest.approx(0.06)
    with pytest.raises(MotionValueError, match="empty sequence|T, J, 3"):
        mpjve(poses[:1], poses[:1], fps=60)


def test_joint_rmse_deg_hand_case_and_names():
    names = ["l_knee", "r_knee", "torso_yaw"]
    pred, target = np.zeros((4, 3)), np.zeros((4, 3))
    pred[:, 0] = np.radians(3.0)
    assert joint_rmse_deg(pred, target, names, joints=["l_knee"]) == pytest.approx(3.0)
    assert joint_rmse_deg(pred, target, names) == pytest.approx(np.sqrt(9 / 3))
    pred[:, 1] = 2 * np.pi + np.radians(1.0)  # wraps
    assert joint_rmse_deg(pred, target, names, joints=["r_knee"]) == pytest.approx(1.0)
    with pytest.raises(MotionValueError, match=r"unknown joints \['neck'\]; valid: l_knee, r_knee, torso_yaw"):
        joint_rmse_deg(pred, target, names, joints=["neck"])


def test_foot_skating_and_jitter_hand_cases():
    t = np.arange(60) / 60
    planted = np.zeros((60, 1, 3))
    sliding = planted.copy()
    sliding[:, 0, 0] = t * 1.0  # 1 m/s on the ground
    assert foot_skating(planted, 60) == 0.0
    assert foot_skating(sliding, 60) == pytest.approx(1.0)
    lifted = sliding.copy()
    lifted[:, 0, 2] = 0.2
    assert foot_skating(lifted, 60) == 0.0  # no contact frames
    cubic = np.zeros((60, 1, 3))
    cubic[:, 0, 0] = t**3  # jerk 6 m/s^3
    assert jitter(cubic, 60) == pytest.approx(6.0, rel=1e-6)


@pytest.mark.parametrize(
    "fn, args",
    [(mpjpe, ()), (p_mpjpe, ()), (n_mpjpe, ())],
)
def test_bad_input_is_named(fn, args):
    a = np.zeros((10, 23, 3))
    with pytest.raises(MotionValueError, match=r"\(10, 23, 3\).*\(10, 22, 3\)"):
        fn(a, np.zeros((10, 22, 3)), *args)
    b = a.copy()
    b[2, 3, 1] = np.nan
    with pytest.raises(MotionValueError, match=r"prediction has NaN or infinite values \(first at index \(2, 3, 1\)\)"):
        fn(b, a, *args)
    with pytest.raises(MotionValueError, match="empty sequence"):
        fn(np.zeros((0, 23, 3)), np.zeros((0, 23, 3)), *args)


def _stepping(fps: float, period: float, phase: float, seconds: float = 4.0) -> np.ndarray:
    """A paw that lifts 10 cm and moves 0.4 m forward in the first 40 % of each period, planted otherwise."""
    t = np.arange(int(seconds * fps)) / fps
    cycles = (t - phase) / period
    u = cycles % 1.0
    swing = u < 0.4
    z = np.where(swing, 0.1 * np.sin(np.pi * u / 0.4), 0.0)
    x = 0.4 * (np.floor(cycles) + np.where(swing, u / 0.4, 1.0))
    return np.stack([x, np.zeros_like(t), z], axis=1)


def test_step_events_and_synchrony_hand_case():
    paw = _stepping(60, 1.0, 0.0)
    events = step_events(paw, 60)
    assert len(events["lift_off"]) >= 3 and len(events["touch_down"]) >= 3
    same = limb_synchrony(paw, 60, paw, 60)
    assert (same.precision, same.recall, same.median_lag_s) == (1.0, 1.0, 0.0)
    late = limb_synchrony(paw, 60, _stepping(30, 1.0, 0.05), 30)
    # every source event is matched; the target, starting in stance, has one extra lift-off at 0.05 s
    assert (
        late.recall == 1.0
        and late.target_events == late.source_events + 1
        and late.median_lag_s == pytest.approx(0.05, abs=1 / 30)
    )
    off = limb_synchrony(paw, 60, _stepping(60, 1.0, 0.5), 60)
    assert off.precision == 0.0 and off.recall == 0.0  # half a period out of phase: nothing within 100 ms


def test_synchrony_target_scale_compares_lifts_of_the_same_size():
    human = _stepping(60, 1.0, 0.0) * np.array([1.0, 1.0, 2.0])  # a foot lifted 20 cm
    dog = _stepping(60, 1.0, 0.0) * np.array([0.48, 1.0, 0.96])  # the same step at 0.48 of the size
    scaled = limb_synchrony(
        human, 60, dog, 60, target_scale=0.48, speed=np.inf, tolerance_s=0.02
    )  # by height alone, as the Dog Code suite
    assert (scaled.precision, scaled.recall, scaled.median_lag_s) == (1.0, 1.0, 0.0)
    unscaled = limb_synchrony(human, 60, dog, 60, speed=np.inf, tolerance_s=0.02)
    assert unscaled.matched == 0  # the same 5 cm is crossed 2 frames later (and earlier) in the smaller lift


def test_synchrony_tolerance_is_inclusive_of_whole_frames():
    paw = _stepping(20, 1.0, 0.0)
    two_frames_late = _stepping(20, 1.0, 0.1)  # 2 frames at 20 fps: 100 ms, which 3.15 - 3.05 misses in floating point
    sync = limb_synchrony(paw, 20, two_frames_late, 20, tolerance_s=0.1)
    assert sync.recall == 1.0 and sync.median_lag_s == pytest.approx(0.1)
    assert limb_synchrony(paw, 20, _stepping(20, 1.0, 0.15), 20, tolerance_s=0.1).matched == 0
