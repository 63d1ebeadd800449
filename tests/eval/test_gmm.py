"""The GMM-Mahalanobis score against sklearn's own fit, its invariances, and its storage."""

import numpy as np
import pytest
from sklearn.mixture import GaussianMixture

from eval.gmm import GMMConfig, PoseGMM, pose_features, windows_of
from hub.datasets.pose_features import pose_names
from hub.demo import dog_skeleton
from hub.errors import MotionValueError


@pytest.fixture(scope="module")
def fitted():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(loc=c, scale=s, size=(400, 6)) for c, s in ((0, 1), (5, 0.5), (-4, 2))])
    config = GMMConfig(part="full", n_components=3, feature_names=[f"f{i}" for i in range(6)], reg_covar=1e-6)
    return x, PoseGMM.fit(x, config)


def test_fit_recovers_a_known_mixture_and_its_mahalanobis_distances():
    """Against the generating mixture, not against sklearn: three isotropic clusters far apart; the fitted means are
    the true centres, and a sample k standard deviations from its centre along an axis is at distance k."""
    rng = np.random.default_rng(3)
    centres, scales = np.array([[0.0] * 4, [10.0] * 4, [-10.0, 10.0, -10.0, 10.0]]), np.array([1.0, 0.5, 2.0])
    x = np.concatenate([rng.normal(c, s, size=(4000, 4)) for c, s in zip(centres, scales)])
    gmm = PoseGMM.fit(x, GMMConfig(part="full", n_components=3, feature_names=list("abcd"), reg_covar=1e-6))
    order = [int(np.argmin(np.linalg.norm(gmm.means - c, axis=1))) for c in centres]
    assert sorted(order) == [0, 1, 2] and np.allclose(gmm.means[order], centres, atol=0.1)
    for c, s in zip(centres, scales):
        probes = c + np.array([[0, 0, 0, 0], [s, 0, 0, 0], [0, 0, -2 * s, 0]])
        assert np.allclose(gmm.score(probes), [0.0, 1.0, 2.0], atol=0.08)


def test_distances_match_sklearn_means_and_precisions(fitted):
    x, gmm = fitted
    ref = GaussianMixture(n_components=3, covariance_type="full", reg_covar=1e-6, random_state=0).fit(x)
    assert np.allclose(gmm.means, ref.means_)
    precisions = np.linalg.inv(ref.covariances_)
    d = x[:, None, :] - ref.means_[None]
    expected = np.sqrt(np.einsum("nki,kij,nkj->nk", d, precisions, d))
    assert np.allclose(gmm.distances(x), expected, rtol=1e-4, atol=1e-4)
    assert np.allclose(gmm.score(x), expected.min(axis=1), rtol=1e-4, atol=1e-4)


def test_pose_scores_ignore_frame_order_but_window_scores_do_not():
    rng = np.random.default_rng(1)
    t = np.linspace(0, 20, 2000)
    x = np.stack([np.sin(t), np.cos(t), np.sin(2 * t), np.cos(3 * t)], axis=1) + rng.normal(scale=0.05, size=(2000, 4))
    perm = rng.permutation(len(x))
    poses = PoseGMM.fit(x, GMMConfig(part="full", n_components=3, feature_names=list("abcd")))
    assert np.allclose(np.sort(poses.score(x)), np.sort(poses.score(x[perm])))
    w = windows_of(x, 5)
    windows = PoseGMM.fit(w, GMMConfig(part="full", window=5, n_components=3, feature_names=list("abcd") * 5))
    assert windows.score(windows_of(x[perm], 5)).mean() > 2 * windows.score(w).mean()


def test_save_and_load_exactly(fitted, tmp_path):
    x, gmm = fitted
    gmm.save_pretrained(tmp_path / "gmm")
    assert sorted(p.name for p in (tmp_path / "gmm").iterdir()) == ["README.md", "config.json", "model.safetensors"]
    again = PoseGMM.from_pretrained(tmp_path / "gmm")
    assert again.config == gmm.config
    assert np.array_equal(again.score(x), gmm.score(x))
    (tmp_path / "gmm" / "config.json").write_text('{"part": "full", "bogus": 1}')
    with pytest.raises(MotionValueError, match=r"unknown keys \['bogus'\]"):
        PoseGMM.from_pretrained(tmp_path / "gmm")


def test_features_and_bad_input(fitted):
    names = pose_names(dog_skeleton())
    half, half_names = pose_features(np.zeros((3, len(names))), names, "half")
    assert half.shape == (3, 48) and half_names[0] == "LeftShoulder.rot6d.0"
    assert pose_features(np.zeros((3, len(names))), names, "full")[0].shape == (3, 129)
    x, gmm = fitted
    with pytest.raises(MotionValueError, match=r"samples must be \(N, 6\)"):
        gmm.score(np.zeros((4, 5)))
    with pytest.raises(MotionValueError, match="NaN"):
        gmm.score(np.full((4, 6), np.nan))
    with pytest.raises(MotionValueError, match="empty sequence"):
        gmm.score(np.zeros((0, 6)))
    with pytest.raises(MotionValueError, match="front-leg joints"):
        pose_features(np.zeros((3, 4)), ["a", "b", "c", "d"], "half")
