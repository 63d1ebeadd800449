"""Imitation from Videos stages 1-2: keypoint maps, the Kalman tracker, Hungarian association, the lifters, ``motionhub lift``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from api.cli.main import main as cli
from hub.constants import DATASET_REPO_IDS
from hub.errors import ConfigError
from hub.formats import read_badja, read_dlc, read_stanford_extra, read_tleap_csv
from hub.formats.keypoints2d import STANFORD_EXTRA_NAMES
from hub.metrics import mpjpe
from hub.skeleton import Skeleton
from model_zoo.lifting.cameras import Cameras
from model_zoo.lifting.configuration import preset
from model_zoo.lifting.data import held_out_views, load_clips, sample_batch, split
from model_zoo.lifting.detections import DetectorNoise, corrupt
from model_zoo.lifting.keypoints import load_map, shipped_maps, to_video_dog, video_dog
from model_zoo.lifting.modeling import INPUT_FEATURES, Lifter
from model_zoo.lifting.tracking import (
    TrackerConfig,
    kalman_step,
    position_only,
    process_noise,
    rts,
    track,
    transition,
)
from model_zoo.lifting.training import loss_terms
from model_zoo.registry import method, train_into_store
from tests.conftest import copy_store, shared_path

VIDEO = "video2d"


@pytest.fixture(scope="module")
def dog_clips(real_store):
    return load_clips(real_store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"]))


def _view(clips, seed: int = 3):
    cfg = preset("budget", test_cameras=1)
    return held_out_views(clips[2:3], cfg, seed=seed)[0]


# ---- keypoint set and maps ----


def test_video_dog_set_is_a_tree_with_mirror_pairs():
    kp = video_dog()
    skeleton, order = kp.tree()
    assert kp.num_joints == 16 and len(kp.edges) == 15 and sorted(order) == list(range(16))
    assert skeleton.names[0] == "withers" and all(p < j for j, p in enumerate(skeleton.parents) if p >= 0)
    perm = kp.mirror_permutation()
    assert all(
        kp.names[perm[k]] == n.replace("left", "@").replace("right", "left").replace("@", "right")
        for k, n in enumerate(kp.names)
    )


def test_shipped_maps_name_real_body_parts():
    """Every name a shipped map reads exists in its source: the files (BADJA, StanfordExtra, horses, cows) and the dog mocap."""
    assert set(shipped_maps()) == {"badja", "stanford_extra", "mann_dog", "horse_auburn", "cow_tleap"}
    badja = read_badja(shared_path(f"{VIDEO}/badja/joint_annotations/rs_dog.json"))
    stanford, sizes = read_stanford_extra(shared_path(f"{VIDEO}/stanford_extra/StanfordExtra_sample.json"))
    horse = read_dlc(next(shared_path(f"{VIDEO}/horse_dlc_gait_auburn").glob("*.h5")))
    cow = read_tleap_csv(shared_path(f"{VIDEO}/cow_tleap_lameness/03_2023_keypoints/001.csv"))
    for name, parts in (
        ("badja", badja.bodyparts),
        ("stanford_extra", stanford.bodyparts),
        ("horse_auburn", horse.bodyparts),
        ("cow_tleap", cow.bodyparts),
    ):
        m = load_map(name)
        assert m.source_names() <= set(parts), name
        assert {a for e in m.source_edges for a in e} <= set(parts), name
    # StanfordExtra's names follow keypoint_definitions.csv row by row
    rows = list(csv.DictReader(shared_path(f"{VIDEO}/stanford_extra/keypoint_definitions.csv").open()))
    assert len(rows) == len(STANFORD_EXTRA_NAMES) == 24
    for row, name in zip(rows, STANFORD_EXTRA_NAMES):
        words = row["Name"].lower().replace("middle joint", "middle").replace(":", "").replace("base of ", "")
        assert all(w in words.replace(" leg", "") or w in ("base", "start", "end", "tip") for w in name.split("_")), (
            row["Name"],
            name,
        )
    assert sizes.shape == (25, 2) and (stanford.xy[..., 0] <= sizes[:, None, 0]).all(
        where=np.isfinite(stanford.xy[..., 0])
    )
    # BADJA: (row, col) flipped to (x, y); rs_dog is dense, 201 frames; upper legs (front) lie nearer the nose than lower
    xy, _ = to_video_dog(badja, load_map("badja"))
    assert xy.shape == (201, 16, 2) and badja.frame_numbers.tolist() == list(range(201))
    k = video_dog().names.index
    front, rear = np.nanmean(xy[:, k("front_left_paw"), 0]), np.nanmean(xy[:, k("rear_left_paw"), 0])
    nose = np.nanmean(xy[:, k("nose"), 0])
    assert abs(front - nose) < abs(rear - nose)


def test_mann_map_reads_the_dog_skeleton(real_store):
    root = real_store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])
    names = set(Skeleton.from_json(root / "meta" / "skeleton.json").names)
    assert load_map("mann_dog").source_names() <= names


# ---- the tracker ----


def _least_squares_quadratic(t: np.ndarray, z: np.ndarray, at: float) -> float:
    return float(np.polyval(np.polyfit(t, z, 2), at))


def test_kalman_without_process_noise_is_least_squares():
    """Closed form: with Q = 0, no acceleration decay and a diffuse prior, the filtered position at frame f is the
    least-squares quadratic through frames 0..f, and the RTS-smoothed one the least-squares quadratic through all."""
    rng = np.random.default_rng(0)
    dt, T = 1 / 30, 40
    t = np.arange(T) * dt
    z = 3.0 + 20 * t - 40 * t**2 + rng.normal(0, 0.5, T)
    F, Q = transition(dt, tau=1e12), process_noise(dt, 0.0)
    x, P = np.zeros((1, 2, 3)), np.diag([1e10, 1e10, 1e10])[None]
    xf, Pf, xp, Pp = [], [], [], []
    for f in range(T):
        x, P = np.einsum("ab,jxb->jxa", F, x), F @ P @ F.T + Q
        xp.append(x), Pp.append(P)
        x, P = kalman_step(x, P, np.array([[z[f], 0.0]]), np.array([0.25]), np.array([True]))
        xf.append(x), Pf.append(P)
        if f >= 3:
            assert x[0, 0, 0] == pytest.approx(_least_squares_quadratic(t[: f + 1], z[: f + 1], t[f]), abs=1e-5)
    smoothed = rts(np.stack(xf), np.stack(Pf), np.stack(xp), np.stack(Pp), F)
    fit = np.polyval(np.polyfit(t, z, 2), t)
    np.testing.assert_allclose(smoothed[:, 0, 0, 0], fit, atol=1e-5)


def test_tracker_bridges_gaps_and_smooths(dog_clips):
    view = _view(dog_clips)
    truth = view.pixels[::2]
    noisy = corrupt(truth, (), np.random.default_rng(1), DetectorNoise(swap=0.0, blur=0.0))
    out = track(noisy.xy, noisy.confidence, 30)
    assert np.isfinite(out.xy[5:-5]).all() and out.bridged >= int(noisy.dropped[5:-5].sum()) // 2
    raw = np.nanmean(np.linalg.norm(noisy.xy - truth, axis=-1))
    assert np.nanmean(np.linalg.norm(out.xy - truth, axis=-1)) < raw


def _still_joints(frames: int = 60) -> np.ndarray:
    """Two joints at rest 100 px apart on x, and a third fixing the body's size (the bounding box)."""
    return np.tile([[0.0, 0.0], [100.0, 0.0], [50.0, 100.0]], (frames, 1, 1))


def test_eq10_direction_cost_prefers_the_observation_along_the_tracks_motion():
    """Two observations at the same chi-square distance from a moving track's prediction: the one along its motion
    costs less by lambda (1 - cos); a track that has not moved has no direction to compare."""
    from model_zoo.lifting.tracking import _costs

    cfg = TrackerConfig()
    last, pred = np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([[10.0, 0.0], [0.0, 0.0]])  # track 0 moves along +x
    z = np.array([[13.0, 0.0], [7.0, 0.0]])  # 3 px ahead of the prediction, 3 px behind it
    args = (np.ones(2, bool), np.zeros(2), pred, last, np.ones(2))
    cost = _costs(z, *args, cfg)
    assert cost[1, 0] == pytest.approx(cost[0, 0])  # both 9 px^2 / S and both along +x from the last position
    cost = _costs(np.array([[13.0, 0.0], [10.0, 3.0]]), *args, cfg)  # ahead, and 3 px to the side
    side = 1 - 10 / np.hypot(10, 3)
    assert cost[1, 0] - cost[0, 0] == pytest.approx(cfg.direction_weight * side)
    assert _costs(np.array([[13.0, 0.0], [10.0, 3.0]]), *args, position_only(cfg)).tolist()[0][0] == pytest.approx(9)
    still = _costs(np.array([[3.0, 0.0], [-3.0, 0.0]]), np.ones(2, bool), np.zeros(2), last, last, np.ones(2), cfg)
    assert still[0, 1] == pytest.approx(still[1, 1]) == pytest.approx(9)  # no motion, no direction term


def test_position_only_is_the_same_tracker_without_the_direction_term():
    cfg = TrackerConfig(jerk=99.0)
    assert position_only(cfg) == TrackerConfig(jerk=99.0, direction_weight=0.0)


def test_a_swap_whose_tracks_do_not_fit_their_new_detections_is_undone():
    """Both joints' detections jump toward each other (each nearer the other's track than its own): the Hungarian
    step would swap them, but neither track fits the detection it would get, so the cycle is undone."""
    from model_zoo.lifting.tracking import _consistent_cycles

    xy = _still_joints()
    xy[30, 0], xy[30, 1] = [60.0, 0.0], [40.0, 0.0]
    tracked = track(xy, None, 30.0, TrackerConfig(smooth=False))
    assert tracked.swaps == 0 and (tracked.assignment == np.arange(3)).all()
    assert tracked.outliers[30, :2].all()  # both jumps are refused by the gate instead
    assert np.allclose(tracked.xy[30, :2], [[0.0, 0.0], [100.0, 0.0]], atol=1.0)
    perm = np.array([1, 0, 3, 4, 2])  # a swap and a 3-cycle
    assert _consistent_cycles(perm, np.array([True, False, True, True, True])).tolist() == [0, 1, 3, 4, 2]
    assert _consistent_cycles(perm, np.ones(5, bool)).tolist() == perm.tolist()


def test_a_track_restarts_where_the_detector_insists():
    """A confident detection refused ``reacquire`` frames in a row restarts the track from it (the track, not the
    detector, was wrong); one refusal alone is an outlier bridged by the prediction."""
    xy = _still_joints()
    xy[20, 0] = [40.0, 40.0]  # one wild detection
    xy[30:, 0] = [60.0, 30.0]  # the joint really is elsewhere from frame 30
    cfg = TrackerConfig(smooth=False)
    tracked = track(xy, None, 30.0, cfg)
    assert tracked.outliers[20, 0] and np.allclose(tracked.xy[20, 0], [0.0, 0.0], atol=1.0)
    assert (
        tracked.outliers[30 : 30 + cfg.reacquire - 1, 0].all() and not tracked.outliers[30 + cfg.reacquire :, 0].any()
    )
    assert np.allclose(tracked.xy[30 + cfg.reacquire :, 0], [60.0, 30.0], atol=1.0)
    held = track(xy, None, 30.0, TrackerConfig(smooth=False, reacquire=10_000))
    # without it the bridged track takes the jump late, with the velocity it has gathered, and overshoots
    assert np.abs(held.xy[32:37, 0] - [60.0, 30.0]).max() > 20.0


def test_fill_missing_interpolates_in_time_then_copies_along_the_skeleton():
    from hub.errors import InputError
    from model_zoo.lifting.inference import fill_missing

    dog = video_dog()
    t = np.arange(5, dtype=np.float64)
    xy = np.arange(16, dtype=np.float64)[None, :, None] + 10.0 * t[:, None, None] + np.zeros((5, 16, 2))  # moving
    xy[1:4, 3] = np.nan  # a gap in time: interpolated along the motion
    never = dog.paws[0]
    xy[:, never] = np.nan  # never seen: its skeleton neighbour's track
    filled, present = fill_missing(xy)
    assert np.allclose(filled[:, 3, 0], 3.0 + 10.0 * t) and not present[never] and present.sum() == 15
    neighbours = np.nonzero(dog.adjacency()[never])[0]
    assert any(np.allclose(filled[:, never], xy[:, k]) for k in neighbours)
    assert np.isfinite(filled).all() and np.isnan(xy[:, never]).all()  # the input is not changed
    with pytest.raises(InputError, match="no keypoint is seen"):
        fill_missing(np.full((4, 16, 2), np.nan))


def test_the_ground_fit_puts_a_dog_seen_from_a_pitched_camera_back_on_the_ground():
    """A dog walking on the ground, seen by a camera 1.2 m up pitched 25 degrees down: ``camera_to_world`` finds the
    ground and the pitch, and gives the joints' heights back with the paws at z = 0."""
    from model_zoo.lifting.inference import camera_to_world

    rng = np.random.default_rng(0)
    dog, frames = video_dog(), 120
    world = np.zeros((frames, 16, 3))
    world[..., 0] = 3.0 + np.linspace(0, 1.5, frames)[:, None] + rng.uniform(-0.3, 0.3, 16)  # ahead of the camera
    world[..., 1] = rng.uniform(-0.4, 0.4, 16)[None] + np.sin(np.linspace(0, 3, frames))[:, None] * 0.3
    world[..., 2] = rng.uniform(0.1, 0.6, 16)[None]
    paws = list(dog.paws)
    world[:, paws, 2] = np.where(rng.random((frames, len(paws))) < 0.3, 0.05, 0.0)  # lifted now and then
    pitch, height = np.radians(25.0), 1.2
    forward = np.array([np.cos(pitch), 0.0, -np.sin(pitch)])
    right = np.array([0.0, -1.0, 0.0])
    down = np.cross(forward, right)
    camera = np.stack([right, down, forward])  # rows: the camera's axes (x right, y down, z forward) in the world
    points = (world - [0.0, 0.0, height]) @ camera.T
    back, info = camera_to_world(points)
    assert info["camera_pitch_down_deg"] == pytest.approx(25.0, abs=0.5)
    assert np.allclose(info["ground_normal_camera"], camera @ [0.0, 0.0, 1.0], atol=0.01)
    assert np.abs(back[..., 2] - world[..., 2]).max() < 0.02  # heights above the ground
    assert np.abs(back[..., :2] - world[..., :2]).max() < 0.05  # forward and left of the camera


def test_hungarian_association_undoes_injected_swaps(dog_clips):
    """Left/right swaps of a projected real dog clip, with confident detections, are put back."""
    view = _view(dog_clips)
    truth = view.pixels[::2]
    noisy = corrupt(
        truth,
        video_dog().mirror_pairs,
        np.random.default_rng(2),
        DetectorNoise(jitter=0.003, dropout=0.0, occlusion=0.0, blur=0.0, swap=0.02),
    )
    assert noisy.swapped.any(1).sum() > 20
    swapped = noisy.swapped
    err_raw = np.linalg.norm(noisy.xy - truth, axis=-1)[swapped].mean()
    on = track(noisy.xy, noisy.confidence, 30, TrackerConfig(smooth=False))
    off = track(noisy.xy, noisy.confidence, 30, TrackerConfig(smooth=False, associate=False))
    err_on = np.linalg.norm(on.xy - truth, axis=-1)[swapped].mean()
    err_off = np.linalg.norm(off.xy - truth, axis=-1)[swapped].mean()
    assert on.swaps > 0 and off.swaps == 0
    assert err_on < 0.3 * err_raw and err_on < err_off


# ---- the lifters ----


@pytest.mark.parametrize("variant", ["stgnet", "videopose3d", "stgnet-n1"])
def test_presets_receptive_field_and_parameter_count(variant):
    for name in ("budget", "paper"):
        cfg = preset(name, variant)
        model = Lifter(cfg.to_dict())
        n, J, F = cfg.modules, 16, INPUT_FEATURES[cfg.camera_input]
        if cfg.model == "stgnet":
            w, c = J * cfg.joint_features, cfg.joint_features
            expected = n * c * c + 3 * F * J * w + n * 3 * w * w + 2 * w * (n + 1)
        else:
            w = cfg.channels
            expected = 3 * F * J * w + n * (3 * w * w + w * w) + 2 * w * (2 * n + 1)
        expected += w * 3 * J + 3 * J + w * 3 + 3  # the heads
        assert sum(p.numel() for p in model.parameters()) == expected
        assert model.receptive_field == cfg.receptive_field == 3 ** (n + 1)
    assert 15.5e6 < sum(p.numel() for p in Lifter(preset("paper", "stgnet").to_dict()).parameters()) < 16.1e6


def test_the_budget_seed_is_the_one_chosen_per_variant_unless_given():
    from model_zoo.lifting.configuration import BUDGET_SEEDS

    assert {v: preset("budget", v).seed for v in BUDGET_SEEDS} == BUDGET_SEEDS
    assert preset("budget", "stgnet-n1").seed == preset("paper", "stgnet").seed == preset("cpu-long").seed == 0
    assert preset("budget", "stgnet", seed=7).seed == 7  # --seed / --set seed= win
    assert preset("budget", modules=3).seed == 0  # N = 3 by override is the ablation's config, not STGNet's


def _random_heads(model: Lifter) -> Lifter:
    """The heads start at zero (every output 0); random ones make the outputs depend on the body (the root's small
    enough for the exponential of its depth factor to stay finite)."""
    for head, std in ((model.pose_head, 1.0), (model.root_head, 0.05)):
        torch.nn.init.normal_(head.weight, std=std)
        torch.nn.init.normal_(head.bias, std=std)
    return model


def _random_input(model: Lifter, windows: int, frames: int) -> torch.Tensor:
    """Random keypoints as the model reads them: rays of a body about 0.2 wide somewhere in the image, seen or not,
    the focal length given or not (or screen coordinates for a model from before the rays)."""
    xy = 0.1 * torch.randn(windows, frames, 16, 2) + 0.3 * torch.randn(windows, 1, 1, 2)
    if not model.rays:
        return xy
    seen = (torch.rand(windows, frames, 16, 1) < 0.9).float()
    given = (torch.rand(windows, 1, 1, 1) < 0.5).float().expand(-1, frames, 16, -1)
    return torch.cat([xy, seen, given], dim=-1)


@pytest.mark.parametrize("variant, size", [("stgnet", {"joint_features": 4}), ("videopose3d", {"channels": 32})])
def test_strided_training_form_equals_the_dilated_one(variant, size):
    torch.manual_seed(0)
    model = _random_heads(Lifter(preset("budget", variant, **size).to_dict())).eval()
    x = _random_input(model, 2, model.receptive_field + 6)
    assert model(x, dense=True)[0].abs().max() > 0.1
    for k in range(7):  # each window's strided pass is the dilated pass over that window
        window = x[:, k : k + model.receptive_field]
        pose, root = model(window)
        dense_pose, dense_root = model(window, dense=True)
        torch.testing.assert_close(pose, dense_pose, atol=1e-5, rtol=1e-4)
        torch.testing.assert_close(root, dense_root, atol=1e-5, rtol=1e-4)


def test_videopose3d_blocks_are_residual():
    """Each block of VideoPose3D adds its two convolutions to the cropped input (Pavllo et al., fig. 2): with the
    blocks' last convolutions zeroed, a block is its input cropped, and the model is the input layer and the heads."""
    from model_zoo.lifting.modeling import _crop

    torch.manual_seed(0)
    model = _random_heads(Lifter(preset("budget", "videopose3d", channels=32).to_dict())).eval()
    for conv in model.pointwise:
        torch.nn.init.zeros_(conv.weight)  # BN of 0 in eval mode (running mean 0, bias 0) and ReLU: the block adds 0
    x = _random_input(model, 1, model.receptive_field + 4)
    pose, root = model(x, dense=True)
    h = model.features(x).permute(0, 2, 3, 1).reshape(1, -1, x.shape[1])
    h = model.act(model.bn_in(model._conv(None, h, 1, True)))
    for d in model.dilations:
        h = _crop(h, d, True)
    expected = model.pose_head(h).view(1, 16, 3, -1).permute(0, 3, 1, 2)
    expected = expected - expected[:, :, model.root : model.root + 1]
    # turned back from the virtual cameras, the root along its ray
    expected_pose, expected_root = model._from_virtual(expected, model.root_head(h).permute(0, 2, 1), x, True)
    torch.testing.assert_close(pose, expected_pose, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(root, expected_root, atol=1e-5, rtol=1e-4)


def test_the_graph_folding_is_exact():
    torch.manual_seed(0)
    model = Lifter(preset("budget", "stgnet", joint_features=4).to_dict()).eval()
    # eq. 15 then eq. 16 in sequence = the folded convolution
    h = torch.randn(2, 16 * 4, 20)
    graph = torch.einsum("ij,bjct->bict", model.adjacency, h.view(2, 16, 4, 20))
    graph = torch.einsum("dc,bjct->bjdt", model.gcn[0].weight, graph).reshape(2, 64, 20)
    sequential = torch.nn.functional.conv1d(graph, model.convs[0].weight, dilation=3)
    folded = torch.nn.functional.conv1d(h, model._graph_conv(model.convs[0], model.gcn[0]), dilation=3)
    torch.testing.assert_close(sequential, folded, atol=1e-5, rtol=1e-4)


@pytest.mark.parametrize("variant", ["stgnet", "videopose3d"])
def test_lifters_reduce_their_loss_on_real_projected_data(dog_clips, variant):
    torch.manual_seed(0)
    cfg = preset("budget", variant, modules=2, joint_features=8, channels=128)
    model = Lifter(cfg.to_dict()).train()
    batch = sample_batch(dog_clips, np.random.default_rng(0), cfg, 64)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    losses = []
    for _ in range(12):
        terms = loss_terms(model, batch)
        loss = terms["pose"] + terms["trajectory"] + terms["bone"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert np.isfinite(losses).all() and losses[-1] < 0.85 * losses[0] and np.all(np.diff(losses[:6]) < 0)


def test_virtual_cameras_keep_the_dog_in_front_and_the_held_out_sector_out(dog_clips):
    from model_zoo.lifting.cameras import HELD_OUT_AZIMUTH, sample_cameras

    rng = np.random.default_rng(0)
    target, facing = np.zeros((5000, 3)), np.zeros(5000)
    for held in (False, True):
        cams: Cameras = sample_cameras(rng, target, facing, held_out=held)
        azimuth = np.abs(np.degrees(np.arctan2(cams.centre[:, 1], cams.centre[:, 0])))
        inside = (azimuth >= np.degrees(HELD_OUT_AZIMUTH[0])) & (azimuth < np.degrees(HELD_OUT_AZIMUTH[1]))
        assert inside.all() if held else not inside.any()
    batch = sample_batch(dog_clips, rng, preset("budget"), 128)
    assert np.isfinite(batch.inputs).all() and (batch.root[..., 2] > 1.0).all()


def test_dense_batches_pair_each_supervised_frame_with_its_own_pixels(dog_clips):
    """With no jitter, a supervised frame's targets project (pinhole, square pixels) onto exactly the rays of the
    window frame a dense pass gives it, rf // 2 + i, up to each window's focal-length ratio; the neighbouring frame
    does not fit. Only the points flagged as seen count (the others are filled guesses)."""
    cfg = preset("budget", modules=2, outputs=8, jitter=0.0)
    batch = sample_batch(dog_clips, np.random.default_rng(3), cfg, 16)
    r, mid = video_dog().root, cfg.receptive_field // 2
    assert batch.inputs.shape[1:] == (cfg.receptive_field + 7, 16, 4) and batch.pose.shape[1:] == (8, 16, 3)
    joints = (batch.pose + batch.root[:, :, None]).astype(np.float64)
    screen = joints[..., :2] / joints[..., 2:]
    d_target = screen - screen[:, :, [r]]

    def misfit(shift: int) -> float:
        x = batch.inputs[:, mid + shift : mid + shift + 8].astype(np.float64)
        seen = (x[..., 2] * x[:, :, [r], 2])[..., None]  # the point and the root both seen
        d_input = (x[..., :2] - x[:, :, [r], :2]) * seen
        target = d_target * seen
        den = (target**2).sum((1, 2, 3))  # 0 for a window whose root is lost over these frames: it fits trivially
        scale = np.divide((d_input * target).sum((1, 2, 3)), den, out=np.zeros_like(den), where=den > 0)
        return float(np.abs(d_input - scale[:, None, None, None] * target).max())

    assert misfit(0) < 1e-4 and misfit(1) > 20 * misfit(0)


def test_training_loses_points_as_video_does(dog_clips):
    """Out of the image, a stretch per point and single frames: lost and flagged; with no loss rate only the points
    out of the image; the rays of a window without its focal length use the default one and say so."""
    from model_zoo.lifting.data import in_image, lose_points

    pixels = np.random.default_rng(0).uniform(-100, 1100, (64, 60, 16, 2))
    size = np.full((64, 2), 1000.0)
    inside = in_image(pixels, size[:, None, None])
    np.testing.assert_array_equal(lose_points(pixels, size, np.random.default_rng(1), 0.0), inside)
    kept = lose_points(pixels, size, np.random.default_rng(1), 0.5)
    assert not (kept & ~inside).any() and 0.5 * inside.mean() < kept.mean() < 0.9 * inside.mean()
    batch = sample_batch(dog_clips, np.random.default_rng(2), preset("budget", focal_unknown_rate=0.5), 64)
    seen, given = batch.inputs[..., 2], batch.inputs[:, 0, 0, 3]
    assert set(np.unique(seen)) == {0.0, 1.0} and 0.5 < seen.mean() < 0.99 and 0.2 < given.mean() < 0.8
    assert (batch.inputs[..., 3] == given[:, None, None]).all() and np.isfinite(batch.inputs).all()


def test_a_30_fps_lifter_trains_on_every_other_frame_and_lifts_60_fps_views(dog_clips):
    """``at_rate`` halves the mocap for a 30 fps model; the test views stay at 60 fps and are resampled, so a 30 fps
    lifter's prediction at the even frames is its prediction on the even frames alone."""
    from model_zoo.lifting.data import at_rate
    from model_zoo.lifting.inference import lift_pixels, lift_views

    half = at_rate(dog_clips[:2], 30)
    assert [len(c.points) for c in half] == [(len(c.points) + 1) // 2 for c in dog_clips[:2]]
    np.testing.assert_array_equal(half[0].points[1], dog_clips[0].points[2])
    with pytest.raises(ConfigError, match="divide"):
        at_rate(dog_clips[:1], 7)
    torch.manual_seed(0)
    model = Lifter(preset("budget", modules=1, joint_features=4, fps=30).to_dict()).eval()
    torch.nn.init.normal_(model.pose_head.weight, std=0.1)  # a head that answers something
    view = _view(dog_clips)
    ((lifted, _),) = lift_views(model, [view])
    alone, _ = lift_pixels(model, view.pixels[::2], tuple(view.size), 30, camera=view.user_camera())
    assert lifted.shape == view.camera_points.shape
    np.testing.assert_allclose(lifted[::2], alone, atol=1e-5)


def test_flip_averaging_makes_the_lifter_mirror_equivariant(dog_clips):
    """With ``test_flip`` the clip mirrored in the image (u -> W - u, left and right swapped) lifts to the mirror of
    the clip's lift (x negated, left and right swapped); a network alone is not."""
    from model_zoo.lifting.inference import lift_pixels

    torch.manual_seed(0)
    model = Lifter(preset("budget", modules=1, joint_features=4).to_dict()).eval()
    torch.nn.init.normal_(model.pose_head.weight, std=0.1)
    torch.nn.init.normal_(model.root_head.weight, std=0.1)
    view, perm = _view(dog_clips), video_dog().mirror_permutation()
    mirrored = view.pixels[:, perm] * [-1, 1] + [view.size[0], 0]

    def mirror(points: np.ndarray) -> np.ndarray:
        return points * [-1, 1, 1]

    for flip in (True, False):
        pose, root = lift_pixels(model, view.pixels, tuple(view.size), 60, flip)
        pose_m, root_m = lift_pixels(model, mirrored, tuple(view.size), 60, flip)
        gap = np.abs(mirror(pose_m[:, perm]) - pose).max()
        assert (gap < 1e-5) == flip, (flip, gap)
        assert np.abs(mirror(root_m) - root).max() < 1e-5 or not flip


def test_the_focal_length_reaches_the_network_and_old_checkpoints_read_screens(dog_clips):
    """The same pixels lifted with a wrong focal length, or none, differ from the right one's; a checkpoint from
    before the camera rays (a config.json without ``camera_input``) reads screen coordinates and no focal length."""
    from model_zoo.lifting.cameras import user_camera
    from model_zoo.lifting.configuration import LEGACY, LiftingConfig
    from model_zoo.lifting.inference import lift_pixels

    torch.manual_seed(0)
    cfg = preset("budget", modules=1, joint_features=4)
    model = _random_heads(Lifter(cfg.to_dict())).eval()
    view = _view(dog_clips)
    size = tuple(view.size)

    def lifted(m, camera):
        pose, root = lift_pixels(m, view.pixels, size, 60, camera=camera)
        return pose + root[:, None]

    right = lifted(model, view.user_camera())
    for other in (user_camera(size, focal_px=2 * view.cameras.K[0, 0, 0]), view.user_camera(focal_given=False)):
        assert np.abs(lifted(model, other) - right).max() > 1e-3
    old = {k: v for k, v in cfg.to_dict().items() if k not in LEGACY}
    assert LiftingConfig.from_dict(old).camera_input == "screen"
    legacy = _random_heads(Lifter(old)).eval()
    assert legacy.input_channels == 2 and not legacy.rays
    np.testing.assert_array_equal(lifted(legacy, view.user_camera()), lifted(legacy, view.user_camera(False)))


def test_a_camera_pan_turns_the_lift_with_it(dog_clips):
    """The network reads the rays in virtual cameras looking at the root: the same dog seen by the camera panned
    about its vertical axis (so it sits elsewhere in the image) lifts to the same 3D turned by the pan, root
    included; a virtual camera looks along its ray and keeps its x axis horizontal in the image."""
    from model_zoo.lifting.cameras import project, user_camera
    from model_zoo.lifting.inference import lift_pixels
    from model_zoo.lifting.modeling import virtual_cameras

    ray = torch.tensor([[0.4, -0.3], [0.0, 0.0]])
    R = virtual_cameras(ray)
    torch.testing.assert_close(R @ R.transpose(-1, -2), torch.eye(3).expand(2, 3, 3), atol=1e-6, rtol=0)
    direction = torch.cat([ray, torch.ones(2, 1)], -1)
    torch.testing.assert_close((R @ direction[..., None])[..., :2, 0], torch.zeros(2, 2), atol=1e-6, rtol=0)
    assert R[:, 0, 1].abs().max() < 1e-7
    torch.manual_seed(0)
    model = _random_heads(Lifter(preset("budget", modules=1, joint_features=4).to_dict())).eval()
    for head in (model.pose_head, model.root_head):
        head.weight.data *= 0.05
    view = _view(dog_clips)
    a = np.deg2rad(12.0)
    pan = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])  # about the camera's y axis
    panned = view.camera_points @ pan.T
    pixels = project(panned[None], view.cameras)[0]
    K = view.cameras.K[0]
    camera = user_camera(tuple(view.size), K[0, 0], principal=(K[0, 2], K[1, 2]))  # exactly the camera's
    lifted = []
    for xy in (view.pixels, pixels):
        pose, root = lift_pixels(model, xy, tuple(view.size), 60, camera=camera)
        lifted.append(pose + root[:, None])
    np.testing.assert_allclose(lifted[0] @ pan.T, lifted[1], atol=1e-4)
    assert np.abs(lifted[0] - lifted[1]).max() > 0.05


@pytest.fixture(scope="module")
def small_lifter(real_store):
    """A small camera-aware STGNet (N = 2) trained 400 steps on the training clips, the root weighted as the pose: it
    has learnt to read the depth from the rays."""
    from model_zoo.lifting.training import train

    cfg = preset(
        "budget",
        modules=2,
        joint_features=8,
        outputs=32,
        steps=400,
        lr_decay=0.3,
        weights=(1.0, 1.0, 1.0),
        test_clips=(),
    )
    model, _, _ = train(cfg, real_store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"]))
    return model


def _off_axis_wide_view(dog_clips):
    """A held-out-sector view through a 95 degree lens turned so that the dog is two thirds of the way to the edge."""
    from model_zoo.lifting.cameras import Cameras, focal_of_fov, half_fov, project, to_camera, turned
    from model_zoo.lifting.data import View

    view = _view(dog_clips)
    K = view.cameras.K.copy()
    K[:, 0, 0] = K[:, 1, 1] = focal_of_fov(view.size[0], 95.0)
    wide = Cameras(K, view.cameras.R, view.cameras.centre, view.cameras.size)
    wide = turned(wide, np.array([0.66 * half_fov(wide)[0]]))
    world = view.camera_points @ view.cameras.R[0] + view.cameras.centre[0]
    cam = to_camera(world[None], wide)
    return View(view.clip, view.mirrored, project(cam, wide)[0], cam[0], view.size, wide)


def test_the_right_focal_length_lifts_an_off_axis_wide_view_better(small_lifter, dog_clips):
    """The camera-aware checkpoint puts the dog of the off-axis view through a wide lens nearer where it is (the
    root, camera frame) with its focal length than with the focal length left out (the default's 60 degrees)."""
    from model_zoo.lifting.inference import lift_pixels

    view = _off_axis_wide_view(dog_clips)
    error = {}
    for given in (True, False):
        _, root = lift_pixels(small_lifter, view.pixels, tuple(view.size), 60, camera=view.user_camera(given))
        error[given] = float(np.linalg.norm(root - view.camera_points[:, video_dog().root], axis=-1).mean())
    assert error[True] < 0.7 * error[False], error


def test_no_point_is_answered_behind_the_camera_and_frames_say_how_much_they_rest_on(small_lifter, dog_clips):
    """A joint the network puts behind the camera is moved out along its ray; frames whose points are missing get a
    lower confidence than frames where every point is seen."""
    from model_zoo.lifting.inference import MIN_DEPTH, in_front
    from model_zoo.lifting.pipeline import lift_keypoints

    pose = np.zeros((2, 16, 3))
    pose[1, 3] = [0.5, 0.1, -3.0]
    moved, count = in_front(pose, np.array([[0.0, 0.0, 2.0], [0.2, 0.0, 2.0]]))
    assert count == 1 and moved[1, 3, 2] + 2.0 == pytest.approx(MIN_DEPTH)
    np.testing.assert_allclose(moved[1, 3, :2] + [0.2, 0.0], np.array([0.7, 0.1]) / 1.0 * MIN_DEPTH)
    np.testing.assert_array_equal(moved[0], pose[0])
    view = _view(dog_clips)
    pixels = view.pixels[::2].copy()
    pixels[40:80, :10] = np.nan  # ten of the sixteen points undetected for 40 frames
    seen = np.isfinite(pixels[..., 0]).astype(float)
    lifted = lift_keypoints(small_lifter, pixels, seen, tuple(view.size), 30, TrackerConfig(), view.user_camera())
    assert (lifted.joints_camera[..., 2] >= MIN_DEPTH - 1e-9).all()
    assert lifted.frame_confidence[50:70].max() < 0.5 < lifted.frame_confidence[:30].min()
    assert lifted.summary["frames_with_confidence_below_half"] >= 20


# ---- motionhub lift ----


@pytest.fixture(scope="module")
def lifting_store(real_store, tmp_path_factory):
    """A store with a small STGNet trained a few steps (the CLI's plumbing, not its accuracy)."""
    store = copy_store(real_store, tmp_path_factory.mktemp("lifting") / "store")
    m = method("lifting")
    cfg = m.config(
        "budget",
        "stgnet",
        {"steps": 3, "batch_size": 16, "joint_features": 4, "test_clips": ("D1_049_KAN01_001",), "test_cameras": 1},
    )
    train_into_store(m, store, "stgnet", cfg, "budget")
    return store


def _write_projected_dlc(dog_clips, path: Path) -> Path:
    from eval.suites.lifting import write_dlc_csv

    view = _view(dog_clips)
    noisy = corrupt(view.pixels[::2], video_dog().mirror_pairs, np.random.default_rng(4))
    write_dlc_csv(noisy.xy, noisy.confidence, video_dog().names, path)
    truth = path.with_name("truth.json")
    truth.write_text(json.dumps({"joints_3d_camera": view.camera_points[::2].tolist()}))
    return truth


def test_lift_cli_writes_tracked_2d_3d_and_confidence(lifting_store, dog_clips, tmp_path, capsys):
    dlc = tmp_path / "projected.csv"
    truth = _write_projected_dlc(dog_clips, dlc)
    view = _view(dog_clips)
    out = tmp_path / "dog.json"
    home = ["--home", str(lifting_store.root)]
    size = [str(int(view.size[0])), str(int(view.size[1]))]
    assert cli(["lift", str(dlc), "--image-size", *size, "--out", str(out), "--truth", str(truth), *home]) == 0
    printed = capsys.readouterr().out
    assert "bone-length CV" in printed
    doc = json.loads(out.read_text())
    # the printed MPJPE is the one of the lifted joints against the truth, and no better than it can be: a few-step
    # lifter sits between a perfect one (0) and one that puts every joint at the root
    r = video_dog().root
    lifted, true = (
        np.array(doc["joints_3d_camera"], dtype=float),
        np.array(json.loads(truth.read_text())["joints_3d_camera"]),
    )
    printed_mm = float(printed.split("MPJPE ")[1].split(" mm")[0])
    assert printed_mm == pytest.approx(1000 * mpjpe(lifted, true, root=r), abs=0.051)
    assert 5.0 < printed_mm < 1000 * mpjpe(np.repeat(true[:, [r]], 16, axis=1), true, root=None) * 1.1
    T = len(view.pixels[::2])
    assert doc["names"] == list(video_dog().names) and doc["fps"] == 30.0
    assert np.array(doc["keypoints_2d_tracked"], dtype=float).shape == (T, 16, 2)
    assert np.array(doc["joints_3d_camera"], dtype=float).shape == (T, 16, 3)
    assert np.array(doc["root_camera"], dtype=float).shape == (T, 3)
    assert np.array(doc["confidence"], dtype=float).shape == (T, 16)
    csv_out = tmp_path / "dog.csv"
    assert cli(["lift", str(dlc), "--image-size", *size, "--out", str(csv_out), *home]) == 0
    assert csv_out.read_text().splitlines()[0].startswith("frame,time_s,front_left_elbow_x")
    # BADJA's rs_dog, a real annotated clip, and a clip shorter than the receptive field (padded, not refused)
    rs = shared_path(f"{VIDEO}/badja/joint_annotations/rs_dog.json")
    assert cli(["lift", str(rs), "--image-size", "1280", "720", "--out", str(tmp_path / "rs.json"), *home]) == 0
    short = tmp_path / "short.csv"
    lines = dlc.read_text().splitlines()
    short.write_text("\n".join(lines[: 3 + 5]) + "\n")
    assert cli(["lift", str(short), "--image-size", *size, "--out", str(tmp_path / "short.json"), *home]) == 0
    assert len(json.loads((tmp_path / "short.json").read_text())["joints_3d_camera"]) == 5


def test_lift_cli_bad_input(lifting_store, dog_clips, tmp_path, capsys):
    dlc = tmp_path / "projected.csv"
    _write_projected_dlc(dog_clips, dlc)
    home = ["--home", str(lifting_store.root)]
    out = tmp_path / "x.json"

    def error(*args: str) -> str:
        assert cli(["lift", *args, "--out", str(out), *home]) == 1
        assert not out.exists()
        return capsys.readouterr().err

    assert "--image-size" in error(str(dlc))
    assert "--image-size must be two positive" in error(str(dlc), "--image-size", "0", "720")
    for focal in ("0", "-500", "nan", "inf"):
        assert "--focal-px" in error(str(dlc), "--image-size", "640", "480", "--focal-px", focal)
    assert "--fov-deg" in error(str(dlc), "--image-size", "640", "480", "--fov-deg", "180")
    assert "--principal-point" in error(str(dlc), "--image-size", "640", "480", "--principal-point", "700", "10")
    with pytest.raises(SystemExit):  # argparse: not allowed with
        cli(["lift", str(dlc), "--image-size", "640", "480", "--focal-px", "500", "--fov-deg", "60", "--out", str(out)])
    assert "not allowed with" in capsys.readouterr().err
    assert "unknown keypoint map 'zebra'" in error(str(dlc), "--image-size", "640", "480", "--keypoint-map", "zebra")
    mouse = shared_path(f"{VIDEO}/deeplabcut_examples/openfield-Pranav__m4s1__CollectedData_Pranav.csv")
    message = error(str(mouse), "--image-size", "640", "480")
    assert "none of the body parts" in message and mouse.name in message and "bodyparts" in message
    lines = dlc.read_text().splitlines()
    (tmp_path / "two.csv").write_text("\n".join(lines[:5]) + "\n")
    assert "at least 3 are needed" in error(str(tmp_path / "two.csv"), "--image-size", "640", "480")
    empty = lines[:3] + [",".join([row.split(",")[0]] + ["", "", "0.9"] * 16) for row in lines[3:20]]
    (tmp_path / "empty.csv").write_text("\n".join(empty) + "\n")
    assert "empty" in error(str(tmp_path / "empty.csv"), "--image-size", "640", "480")
    bad_map = tmp_path / "map.json"
    bad_map.write_text(json.dumps({"map": {"front_left_hoof": "Hoof"}}))
    assert "front_left_hoof" in error(str(dlc), "--image-size", "640", "480", "--keypoint-map", str(bad_map))
    assert "file not found" in error(str(tmp_path / "missing.csv"), "--image-size", "640", "480")


def test_lift_a_folder_one_output_each_resumable_and_a_bad_file_reported(lifting_store, dog_clips, tmp_path, capsys):
    """``motionhub lift DIR --out-dir OUT``: real BADJA, T-LEAP and DeepLabCut files and a corrupt one; the good ones
    lifted (onto AlienGo as well), the bad one named with its reason in the summary, exit 1; a rerun skips what is
    done and redoes an input that changed; nothing half-written is left."""
    import os
    import shutil

    inputs = tmp_path / "videos"
    inputs.mkdir()
    shutil.copy(shared_path(f"{VIDEO}/badja/joint_annotations/rs_dog.json"), inputs / "rs_dog.json")
    shutil.copy(shared_path(f"{VIDEO}/cow_tleap_lameness/03_2023_keypoints/001.csv"), inputs / "cow.csv")
    _write_projected_dlc(dog_clips, inputs / "projected.csv")
    (inputs / "truth.json").unlink()  # not a keypoint file: it would be one more failure
    (inputs / "broken.csv").write_text("scorer,x\nnot,a keypoint file\n")
    (inputs / "notes.txt").write_text("not a keypoint suffix: not an input")
    out = tmp_path / "out"
    args = ["lift", str(inputs), "--out-dir", str(out), "--image-size", "1920", "1080", "--robot", "aliengo"]
    home = ["--home", str(lifting_store.root)]
    assert cli([*args, *home]) == 1
    printed = capsys.readouterr().out
    assert "4 inputs: 3 lifted, 0 already done, 1 failed" in printed and "failed: " in printed
    summary = json.loads((out / "summary.json").read_text())
    assert [Path(f["file"]).name for f in summary["failed"]] == ["broken.csv"] and summary["failed"][0]["error"]
    assert sorted(p.name for p in out.iterdir()) == ["cow.json", "projected.json", "rs_dog.json", "summary.json"]
    doc = json.loads((out / "rs_dog.json").read_text())
    assert np.array(doc["joints_3d_camera"], dtype=float).shape == (201, 16, 3) and doc["robot"]["robot"] == "aliengo"
    written = {name: (out / name).stat().st_mtime_ns for name in ("cow.json", "projected.json", "rs_dog.json")}
    later = written["cow.json"] + 1  # the cow's input changed after its output was written (by a nanosecond)
    os.utime(inputs / "cow.csv", ns=(later, later))
    assert cli([*args, *home]) == 1
    assert "4 inputs: 1 lifted, 2 already done, 1 failed" in capsys.readouterr().out
    assert (out / "rs_dog.json").stat().st_mtime_ns == written["rs_dog.json"]
    assert (out / "cow.json").stat().st_mtime_ns > written["cow.json"]
    (inputs / "broken.csv").unlink()
    assert cli([*args, *home]) == 0 and "3 inputs: 0 lifted, 3 already done, 0 failed" in capsys.readouterr().out
    assert cli([*args, "--out", str(out / "x.json"), *home]) == 1
    assert "for one file or --out-dir" in capsys.readouterr().err
    assert cli(["lift", str(tmp_path / "none*.csv"), "--out-dir", str(out), "--image-size", "9", "9", *home]) == 1
    assert "no keypoint file" in capsys.readouterr().err


def test_lift_a_folder_on_ray_writes_what_the_serial_run_writes(lifting_store, dog_clips, tmp_path, capsys):
    """``motionhub lift DIR --out-dir OUT --ray --workers 2``: real BADJA, T-LEAP and DeepLabCut files and a corrupt
    one, on a local Ray: the same bytes as the in-process batch, the corrupt file reported with its reason."""
    import shutil

    pytest.importorskip("ray", reason='Ray is not installed (pip install -e ".[ray]"): the Ray test is skipped')
    inputs = tmp_path / "videos"
    inputs.mkdir()
    shutil.copy(shared_path(f"{VIDEO}/badja/joint_annotations/rs_dog.json"), inputs / "rs_dog.json")
    shutil.copy(shared_path(f"{VIDEO}/badja/joint_annotations/dog-agility.json"), inputs / "agility.json")
    shutil.copy(shared_path(f"{VIDEO}/cow_tleap_lameness/03_2023_keypoints/001.csv"), inputs / "cow.csv")
    _write_projected_dlc(dog_clips, inputs / "projected.csv")
    (inputs / "truth.json").unlink()
    (inputs / "broken.csv").write_text("scorer,x\nnot,a keypoint file\n")
    args = ["lift", str(inputs), "--image-size", "1920", "1080", "--robot", "go1", "--home", str(lifting_store.root)]
    assert cli([*args, "--out-dir", str(tmp_path / "serial")]) == 1
    capsys.readouterr()
    assert cli([*args, "--out-dir", str(tmp_path / "ray"), "--ray", "--workers", "2"]) == 1
    assert "5 inputs: 4 lifted, 0 already done, 1 failed" in capsys.readouterr().out
    written = [{p.name: p.read_bytes() for p in sorted((tmp_path / d).glob("[!s]*.json"))} for d in ("serial", "ray")]
    assert sorted(written[1]) == ["agility.json", "cow.json", "projected.json", "rs_dog.json"]
    assert written[0] == written[1]
    summary = json.loads((tmp_path / "ray" / "summary.json").read_text())
    assert [Path(f["file"]).name for f in summary["failed"]] == ["broken.csv"] and len(summary["workers"]) == 2


def test_lifting_checkpoint_loads_strict_with_card(lifting_store):
    path = lifting_store.model_dir("motionhub/lifting-stgnet")
    card = (path / "README.md").read_text()
    assert "license: cc-by-nc-4.0" in card and "Zhang et al." in card and "receptive field 243" in card
    model = method("lifting").load(path)
    assert model.receptive_field == 243 and model.config["joint_features"] == 4


def test_the_suite_writes_tracking_ablation_baseline_and_the_report(lifting_store, tmp_path):
    """The suite on the small store (a few-step STGNet and VideoPose3D, D1_049 held out): every figure, the report."""
    from rerun.experimental import RrdReader

    from eval.reports import write_report
    from eval.suites.lifting import lifting_suite
    from hub.rerun_views import layout_problems

    m = method("lifting")
    cfg = m.config(
        "budget",
        "videopose3d",
        {"steps": 3, "batch_size": 16, "channels": 32, "test_clips": ("D1_049_KAN01_001",), "test_cameras": 1},
    )
    train_into_store(m, lifting_store, "videopose3d", cfg, "budget")
    result = lifting_suite(lifting_store)
    tracking = result.results["tracking"]
    for name in ("projected_held_out", "badja_rs_dog"):
        stages = tracking[name]
        assert stages["smoothed_position_direction"] < stages["raw"], (name, stages)
        assert stages["frames_with_swaps_injected"] > 0
    for name in ("real_horse_auburn_dlc", "real_cow_tleap"):
        assert (
            tracking[name]["frames_with_swaps_undone"] > 0
            and tracking[name]["limb_length_cv_after"] < tracking[name]["limb_length_cv_before"]
        )
    assert set(result.results["ablation"]) == {"4"} and set(result.results["baseline"]) == {"stgnet", "videopose3d"}
    assert all(np.isfinite(v) for m_ in result.results["baseline"].values() for v in m_.values())
    figures = {"mpjpe_mm", "p_mpjpe_mm", "mpjve", "root_error_cm", "root_error_pct_of_distance"}
    assert result.results["test_flip"] and result.results["stgnet_without_flip"].keys() == figures
    # both protocols, with the focal length given and not; the error by off-axis angle; the dog leaving the frame
    protocols = result.results["protocols"]["stgnet"]
    assert set(protocols) == {f"{p}_focal_{f}" for p in ("ours", "paper") for f in ("given", "unknown")}
    assert all(m.keys() == figures for m in protocols.values())
    assert result.results["headline"] == "ours_focal_given"
    assert result.results["baseline"]["stgnet"] == protocols["ours_focal_given"]
    off_axis = result.results["off_axis"]["focal_given"]
    assert len(off_axis["mpjpe_mm"]) == 10 and off_axis["angle_edges_deg"] == sorted(off_axis["angle_edges_deg"])
    leaving = result.results["leaving_the_frame"]
    assert leaving["leaving_views"] > 0 and leaving["staying_views"] > 0
    for setting in ("focal_given", "focal_unknown"):
        for name in ("leaving", "staying"):
            assert leaving[setting][name]["frames_with_a_point_behind_the_camera"] == 0
            assert np.isfinite(leaving[setting][name]["mpjpe_fully_visible_frames_mm"])
    end_to_end = result.results["end_to_end"]["projected_dlc_csv"]
    assert end_to_end["frames"] > 0
    # few-step lifters: above a perfect lifter's 0 and below putting every joint at the root of the held-out views
    views = held_out_views(split(load_clips(lifting_store.dataset_dir(DATASET_REPO_IDS["dog-mocap"])), cfg)[1], cfg)
    r = video_dog().root
    at_root = 1000 * np.mean(
        [mpjpe(np.repeat(v.camera_points[:, [r]], 16, 1), v.camera_points, root=None) for v in views]
    )
    for name, figures in {**result.results["baseline"], "end to end": end_to_end}.items():
        assert 5.0 < figures["mpjpe_mm"] < 1.1 * at_root, (name, figures["mpjpe_mm"], at_root)
    assert set(result.evaluations) == {"motionhub/lifting-stgnet", "motionhub/lifting-videopose3d"}
    paths = write_report(result, tmp_path, command="motionhub eval run lifting")
    entities = RrdReader(str(paths["rrd"])).store().schema().entity_paths()
    for path in (
        "/world/truth/joints",
        "/world/stgnet/bones",
        "/world/raw_detections/joints",
        "/world/tracked/joints",
        "/metrics/joint_error/front_left",
        "/metrics/joint_error/body",
    ):
        assert path in entities, path
    assert layout_problems(paths["rrd"]) == []


# ---- resumable training, devices ----


def test_a_stopped_run_resumes_to_the_weights_of_a_run_never_stopped(real_store, tmp_path):
    """Stopped after step 3 of 6 (its state written every step here), resumed: the weights, the batch-norm statistics
    and the loss log are those of the run never stopped; a finished 3-step run resumed with 6 steps gets the 6-step
    weights; a resume with other settings, of nothing, or to fewer steps than done is refused."""
    from model_zoo.lifting.training import train
    from model_zoo.registry import TrainingRun

    root = real_store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])
    cfg = preset("budget", steps=6, batch_size=8, joint_features=4, channels=32, test_clips=())
    whole, whole_log, _ = train(cfg, root)

    def stop_after_three(step, total, loss):
        if step == 3:
            raise KeyboardInterrupt

    state = tmp_path / "stgnet.state.pt"
    with pytest.raises(KeyboardInterrupt):
        train(cfg, root, stop_after_three, TrainingRun(state, save_every_s=0))
    resumed, resumed_log, _ = train(cfg, root, None, TrainingRun(state, resume=True, save_every_s=0))
    a, b = whole.state_dict(), resumed.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a), [
        k for k in a if not torch.equal(a[k], b[k])
    ]
    assert resumed_log.steps == whole_log.steps and resumed_log.loss == whole_log.loss
    with pytest.raises(ConfigError, match="other settings.*learning_rate"):
        train(preset("budget", steps=6, batch_size=8, joint_features=4, channels=32, test_clips=(), learning_rate=1e-2),
              root, None, TrainingRun(state, resume=True))  # fmt: skip
    with pytest.raises(ConfigError, match="no stopped run"):
        train(cfg, root, None, TrainingRun(tmp_path / "none.pt", resume=True))
    # a finished run of 3 steps, resumed with 6: the weights of the 6-step run
    three = tmp_path / "three.pt"
    train(preset("budget", steps=3, batch_size=8, joint_features=4, channels=32, test_clips=()), root, None,
          TrainingRun(three, save_every_s=1e9))  # fmt: skip
    longer, _, _ = train(cfg, root, None, TrainingRun(three, resume=True, save_every_s=1e9))
    assert all(torch.equal(a[k], longer.state_dict()[k]) for k in a)
    with pytest.raises(ConfigError, match="past --steps 2"):
        train(preset("budget", steps=2, batch_size=8, joint_features=4, channels=32, test_clips=()), root, None,
              TrainingRun(three, resume=True))  # fmt: skip


def test_bf16_training_runs_under_autocast_and_keeps_float32_weights(real_store):
    from model_zoo.lifting.training import train

    root = real_store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])
    tiny = dict(steps=3, batch_size=8, joint_features=4, channels=32, test_clips=())
    plain, plain_log, _ = train(preset("budget", **tiny), root)
    half, half_log, _ = train(preset("budget", bf16=True, **tiny), root)
    assert all(p.dtype == torch.float32 for p in half.parameters())
    assert np.isfinite(half_log.loss).all() and half_log.loss != plain_log.loss  # the same batches, bfloat16 passes
    assert abs(half_log.loss[-1] - plain_log.loss[-1]) < 0.05 * plain_log.loss[-1]


def test_training_devices_and_resume_are_checked(lifting_store, capsys):
    """``--device cuda`` where torch sees no GPU, an unknown device, and ``--resume`` of a method that cannot: each a
    clear error before any training."""
    home = ["--home", str(lifting_store.root)]
    if not torch.cuda.is_available():
        assert cli(["models", "train", "lifting", "--steps", "2", "--device", "cuda", *home]) == 1
        assert "torch sees 0 CUDA GPUs here" in capsys.readouterr().err
    assert cli(["models", "train", "lifting", "--steps", "2", "--device", "tpu", *home]) == 1
    assert "use cpu, cuda or cuda:N" in capsys.readouterr().err
    assert cli(["models", "train", "dogcode", "--steps", "2", "--resume", *home]) == 1
    assert "dogcode trains on the CPU from the start only" in capsys.readouterr().err
    # the store's STGNet was trained a few steps with other settings: its kept state is not continued with these
    assert cli(["models", "train", "lifting", "--steps", "2", "--resume", *home]) == 1
    assert "the stopped run had other settings (joint_features" in capsys.readouterr().err
