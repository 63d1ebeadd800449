"""Imitation from Videos, stages 1-2: 2D tracking (section III.A) and 3D lifting (Tables I-II), as the paper measures.

Tracking: 2D MPJPE (mean Euclidean pixel error of eq. 1's joints; we report the mean distance, not its square) of
detections corrupted by ``detections.corrupt`` (seed fixed), at 30 fps (every other frame of the 60 fps mocap, a
common video rate): raw (a missing detection holds the last one), then the Kalman filter's forward pass and the
RTS-smoothed result, each with position-only association (lambda = 0) and with position + direction. On the held-out
clips' held-out views and on BADJA's densely labelled ``rs_dog`` (201 frames, noise added to the human labels,
errors only where a label exists; its frame rate is not published, 30 fps assumed). On real detector output without
ground truth (the Auburn horses' DeepLabCut tracks at 15 fps, the T-LEAP cows at an assumed 30 fps), each in its own
keypoint set: frames with swaps undone, points bridged, and the coefficient of variation of 2D limb lengths before
and after (lower = steadier limbs).

Lifting: root-relative MPJPE (mm), P-MPJPE (mm) and MPJVE (mm per frame at 60 fps, VideoPose3D's
``mean_velocity_error``) of every lifting checkpoint on the held-out clips under held-out cameras (``data.py``),
from the clean projected 2D: the STGNet ablation over N = 1..4 (Table I) and STGNet against VideoPose3D (Table II),
each averaged with the mirrored input's prediction where its config's ``test_flip`` says so (VideoPose3D's
test-time augmentation), and STGNet without that average beside them.
End to end: ``rs_dog`` tracked and lifted (bone-length CV, paw contact heights), and a DeepLabCut CSV written from a
corrupted held-out view lifted by ``lift_file`` against its ground truth.
"""

from __future__ import annotations

import datetime
import logging
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from eval.metrics import mpjpe, mpjve, p_mpjpe
from eval.registry import SuiteResult, register_suite
from hub.constants import DATASET_REPO_IDS
from hub.errors import RepoNotFoundError
from hub.formats import read_dlc, read_tleap_csv
from hub.paths import shared_data_dir
from hub.rerun_views import Plot
from hub.store import HubStore, content_revision
from model_zoo.lifting.cameras import off_axis_deg
from model_zoo.lifting.configuration import VARIANTS, LiftingConfig
from model_zoo.lifting.data import View, held_out_views, leaving_views, load_clips, split
from model_zoo.lifting.detections import corrupt
from model_zoo.lifting.inference import lift_views
from model_zoo.lifting.keypoints import load_map, to_video_dog, video_dog
from model_zoo.lifting.method import repo_id
from model_zoo.lifting.pipeline import bone_length_cv, lift_file, lift_keypoints, read_keypoints
from model_zoo.lifting.tracking import TrackerConfig, position_only, track
from model_zoo.registry import load_checkpoint

__all__ = ["lifting_suite", "tracking_stages", "real_tracking", "write_dlc_csv"]

log = logging.getLogger("motionhub")
VIDEO_FPS = 30
TRACKING_SEED = 7


def _pixel_error(xy: np.ndarray, truth: np.ndarray) -> float:
    err = np.linalg.norm(xy - truth, axis=-1)
    return float(np.nanmean(err))


def _hold_last(xy: np.ndarray) -> np.ndarray:
    out = xy.copy()
    for f in range(1, len(out)):
        gap = np.isnan(out[f, :, 0])
        out[f, gap] = out[f - 1, gap]
    return out


def tracking_stages(
    clips: list[np.ndarray], fps: float, seed: int = TRACKING_SEED, cfg: TrackerConfig | None = None
) -> dict:
    """Mean 2D error (px) of each stage over clean (T, 16, 2) clips corrupted with a fixed seed (module docstring)."""
    cfg = cfg or TrackerConfig()
    forward = replace(cfg, smooth=False)
    configs = {
        "filtered_position_only": position_only(forward),
        "filtered_position_direction": forward,
        "smoothed_position_only": position_only(cfg),
        "smoothed_position_direction": cfg,
    }
    rng = np.random.default_rng(seed)
    stages: dict[str, list[float]] = {"raw": [], **{k: [] for k in configs}}
    weights, swaps_injected, swaps_undone = [], 0, 0
    for truth in clips:
        noisy = corrupt(truth, video_dog().mirror_pairs, rng)
        stages["raw"].append(_pixel_error(_hold_last(noisy.xy), truth))
        for name, config in configs.items():
            result = track(noisy.xy, noisy.confidence, fps, config)
            stages[name].append(_pixel_error(result.xy, truth))
        weights.append(np.isfinite(truth[..., 0]).sum())
        swapped = noisy.swapped.any(1)
        swaps_injected += int(swapped.sum())
        swaps_undone += int((swapped & (result.assignment != np.arange(truth.shape[1])).any(1)).sum())
    out = {k: round(float(np.average(v, weights=weights)), 3) for k, v in stages.items()}
    out["frames_with_swaps_injected"] = swaps_injected
    out["of_which_reassigned"] = swaps_undone
    out["clips"] = len(clips)
    return out


def real_tracking(files: list[Path], map_name: str, fps: float, reader) -> dict:
    """Tracking of real detector output in its own keypoint set: swaps, bridged points, 2D limb-length CV."""
    edges_named = load_map(map_name).source_edges
    swaps = bridged = frames = 0
    before, after = [], []
    for path in files:
        points = reader(path)
        index = {n: k for k, n in enumerate(points.bodyparts)}
        edges = tuple((index[a], index[b]) for a, b in edges_named)
        likelihood = points.likelihood if points.likelihood is not None else np.ones(points.xy.shape[:2])
        result = track(points.xy, likelihood, fps)
        usable = np.where((likelihood >= TrackerConfig().min_confidence)[..., None], points.xy, np.nan)
        before.append(np.nanmean(bone_length_cv(usable, edges)))
        after.append(np.nanmean(bone_length_cv(result.xy, edges)))
        swaps, bridged, frames = swaps + result.swaps, bridged + result.bridged, frames + points.num_frames
    return {
        "clips": len(files),
        "frames": frames,
        "fps_assumed": fps,
        "frames_with_swaps_undone": swaps,
        "points_bridged": bridged,
        "limb_length_cv_before": round(float(np.mean(before)), 4),
        "limb_length_cv_after": round(float(np.mean(after)), 4),
    }


def write_dlc_csv(xy: np.ndarray, likelihood: np.ndarray, names: tuple[str, ...], path: Path) -> None:
    """A DeepLabCut video-analysis CSV (scorer / bodyparts / coords header, x, y, likelihood per body part)."""
    scorer = "motionhub_projected_mocap"
    lines = [
        ",".join(["scorer"] + [scorer] * 3 * len(names)),
        ",".join(["bodyparts"] + [n for n in names for _ in range(3)]),
        ",".join(["coords"] + ["x", "y", "likelihood"] * len(names)),
    ]
    for f in range(len(xy)):
        cells = []
        for j in range(len(names)):
            x, y = xy[f, j]
            cells += ["" if np.isnan(x) else f"{x:.3f}", "" if np.isnan(y) else f"{y:.3f}", f"{likelihood[f, j]:.4f}"]
        lines.append(",".join([str(f), *cells]))
    path.write_text("\n".join(lines) + "\n")


def lifting_figures(lifted: list[tuple[np.ndarray, np.ndarray]], views: list[View]) -> dict:
    """MPJPE and P-MPJPE (mm) and MPJVE (mm per frame at 60 fps) of root-relative joints, and the root's error (cm
    and % of the camera's distance to the root), of ``lifted`` (pose, root) pairs of ``views``."""
    r = video_dog().root
    truth = [v.camera_points - v.camera_points[:, r : r + 1] for v in views]
    pred, gt = np.concatenate([p for p, _ in lifted]), np.concatenate(truth)
    root_true = np.concatenate([v.camera_points[:, r] for v in views])
    root_error = np.linalg.norm(np.concatenate([root for _, root in lifted]) - root_true, axis=-1)
    return {
        "mpjpe_mm": round(1000 * mpjpe(pred, gt, root=r), 2),
        "p_mpjpe_mm": round(1000 * p_mpjpe(pred, gt), 2),
        "mpjve": round(1000 * float(np.mean([mpjve(p, t, 60) / 60 for (p, _), t in zip(lifted, truth)])), 3),
        "root_error_cm": round(100 * float(root_error.mean()), 2),
        "root_error_pct_of_distance": round(
            100 * float(root_error.mean() / np.linalg.norm(root_true, axis=-1).mean()), 2
        ),
    }


def _focal_settings(model) -> tuple[bool, ...]:
    """Whether the focal length is given: both for a camera-aware lifter, only not for one from before the rays."""
    return (True, False) if model.rays else (False,)


PROTOCOLS = {
    "ours": "held-out clips under held-out camera sectors",
    "paper": "held-out clips under cameras of the whole training range (the paper's protocol)",
}


def _setting(protocol: str, given: bool) -> str:
    return f"{protocol}_focal_{'given' if given else 'unknown'}"


def protocol_lifts(model, views: dict[str, list[View]]) -> dict[str, list]:
    """The lifts of each protocol's views, with the focal length given and left out (a checkpoint from before the
    camera rays reads no focal length: only the latter), by setting (``ours_focal_given``, ...)."""
    return {
        _setting(protocol, given): lift_views(model, vs, None, given)
        for protocol, vs in views.items()
        for given in _focal_settings(model)
    }


def protocol_figures(lifts: dict[str, list], views: dict[str, list[View]]) -> dict:
    """``lifting_figures`` of each setting's lifts (``protocol_lifts``)."""
    return {setting: lifting_figures(lifted, views[setting.split("_focal_")[0]]) for setting, lifted in lifts.items()}


def off_axis_figures(lifted: list[tuple[np.ndarray, np.ndarray]], views: list[View], bins: int = 10) -> dict:
    """Root-relative MPJPE (mm) by how far off the optical axis the dog is (the true root's angle), in ``bins``
    equal shares of the frames: each share's angles and error, the median share's error and the last share's."""
    r = video_dog().root
    angle = np.concatenate([off_axis_deg(v.camera_points[:, r]) for v in views])
    error = np.concatenate(
        [
            np.linalg.norm((p - p[:, r : r + 1]) - (v.camera_points - v.camera_points[:, r : r + 1]), axis=-1).mean(1)
            for (p, _), v in zip(lifted, views)
        ]
    )
    edges = np.quantile(angle, np.linspace(0, 1, bins + 1))
    which = np.clip(np.searchsorted(edges, angle, side="right") - 1, 0, bins - 1)
    per_bin = [1000 * float(error[which == k].mean()) for k in range(bins)]
    return {
        "angle_edges_deg": np.round(edges, 1).tolist(),
        "mpjpe_mm": np.round(per_bin, 1).tolist(),
        "median_share_mm": round(float(np.median(per_bin)), 1),
        "last_share_mm": round(per_bin[-1], 1),
        "last_over_median": round(per_bin[-1] / float(np.median(per_bin)), 3),
    }


def _lift_as_video(model, view: View, focal_given: bool):
    """``view`` at 30 fps through what ``motionhub lift`` does (tracking, the camera, the guard): empty points are
    undetected (likelihood 0), the others detected (1)."""
    pixels = view.pixels[::2]
    seen = np.isfinite(pixels[..., 0]).astype(np.float64)
    return lift_keypoints(
        model, pixels, seen, tuple(view.size), VIDEO_FPS, TrackerConfig(), view.user_camera(focal_given)
    )


def leaving_figures(model, leaving: list[View], staying: list[View]) -> dict:
    """The dog that leaves the frame (``data.leaving_views``), lifted as a user's video: MPJPE (mm) on the frames
    where it is fully in view against that of the views that stay in view, the root error, and the frames with a
    point behind the camera (in the answer: none by ``inference.in_front``; the points it moved are counted)."""
    r = video_dog().root
    out = {"leaving_views": len(leaving), "staying_views": len(staying)}
    for given in _focal_settings(model):
        figures = {}
        for name, views in (("leaving", leaving), ("staying", staying)):
            errors, roots, distance, behind, moved, frames = [], [], [], 0, 0, 0
            for view in views:
                lifted = _lift_as_video(model, view, given)
                truth = view.camera_points[::2]
                full = np.isfinite(view.pixels[::2, :, 0]).all(1)
                errors.append(
                    np.linalg.norm(
                        (lifted.joints_camera - lifted.joints_camera[:, r : r + 1]) - (truth - truth[:, r : r + 1]),
                        axis=-1,
                    ).mean(1)[full]
                )
                roots.append(np.linalg.norm(lifted.root_camera - truth[:, r], axis=-1))
                distance.append(np.linalg.norm(truth[:, r], axis=-1))
                behind += int((lifted.joints_camera[..., 2] <= 0).any(1).sum())
                moved += lifted.summary["points_moved_in_front_of_the_camera"]
                frames += len(truth)
            figures[name] = {
                "mpjpe_fully_visible_frames_mm": round(1000 * float(np.concatenate(errors).mean()), 2),
                "root_error_pct_of_distance": round(
                    100 * float(np.concatenate(roots).mean() / np.concatenate(distance).mean()), 2
                ),
                "frames": frames,
                "frames_with_a_point_behind_the_camera": behind,
                "points_moved_in_front": moved,
            }
        figures["ratio"] = round(
            figures["leaving"]["mpjpe_fully_visible_frames_mm"] / figures["staying"]["mpjpe_fully_visible_frames_mm"], 3
        )
        out[f"focal_{'given' if given else 'unknown'}"] = figures
    return out


def _world_of_view(points_camera: np.ndarray, view: View) -> np.ndarray:
    return points_camera @ view.cameras.R[0] + view.cameras.centre[0]


LEGS = ("front_left", "front_right", "rear_left", "rear_right")


SLOT = 1.4  # m between the report's drawings, along Y (its camera looks from +X: left to right is +Y)


def _image_plane(xy: np.ndarray, y: float, px_per_m: float, centre: np.ndarray) -> np.ndarray:
    """(T, J, 2) pixels drawn upright in the plane x = 0, around Y = ``y``, the image's bottom (``centre[1]``) on the
    ground: image right -> +Y, image down -> -Z."""
    filled = np.where(np.isfinite(xy), xy, np.nan)
    return np.stack(
        [
            np.zeros(filled.shape[:2]),
            y + (filled[..., 0] - centre[0]) / px_per_m,
            (centre[1] - filled[..., 1]) / px_per_m,
        ],
        -1,
    )


def _drawn(view: View, pred: np.ndarray, noisy: np.ndarray, tracked: np.ndarray) -> tuple[list[dict], dict]:
    """The report, left to right: 2D raw and tracked drawn as the image (scaled to the dog's size), lifted and true
    3D, each starting in its slot (the 3D dogs shifted by the truth's first root position)."""
    skeleton, order = video_dog().tree()
    r = video_dog().root
    truth_world = _world_of_view(view.camera_points, view)
    lifted_world = _world_of_view(pred + view.camera_points[:, r : r + 1], view)
    start = truth_world[0, r] * [1, 1, 0]
    height = np.ptp(truth_world[..., 2]) or 0.5
    pixels = noisy[np.isfinite(noisy).all(-1)]
    px_per_m = max(float(np.ptp(np.percentile(pixels[:, 1], [1, 99]))), 1.0) / height
    centre = np.array([np.median(pixels[:, 0]), np.percentile(pixels[:, 1], 99)])
    plane = {"raw": -2 * SLOT, "tracked": -SLOT}
    items = [
        {
            "path": "world/raw_detections",
            "label": f"2D detections (noisy), as in the image: 1 m = {px_per_m:.0f} px",
            "skeleton": skeleton,
            "positions": _image_plane(noisy, plane["raw"], px_per_m, centre)[:, order],
            "fps": VIDEO_FPS,
        },
        {
            "path": "world/tracked",
            "label": "2D after tracking",
            "skeleton": skeleton,
            "positions": _image_plane(tracked, plane["tracked"], px_per_m, centre)[:, order],
            "fps": VIDEO_FPS,
        },
        {
            "path": "world/stgnet",
            "label": "lifted to 3D by STGNet",
            "skeleton": skeleton,
            "positions": lifted_world[:, order] - start,
            "fps": 60,
        },
        {
            "path": "world/truth",
            "label": "dog mocap (truth, held-out view)",
            "skeleton": skeleton,
            "positions": truth_world[:, order] - start + [0, SLOT, 0],
            "fps": 60,
        },
    ]
    err = np.linalg.norm(pred - (view.camera_points - view.camera_points[:, r : r + 1]), axis=-1) * 1000
    names = video_dog().names
    parts = {leg: [j for j, n in enumerate(names) if n.startswith(leg)] for leg in LEGS}
    parts["body"] = [j for j, n in enumerate(names) if not n.startswith(LEGS)]
    series = {f"metrics/joint_error/{part}": err[:, js].mean(axis=1) for part, js in parts.items()}
    return items, series


@register_suite("lifting")
def lifting_suite(store: HubStore) -> SuiteResult:
    """Tracking stages, real-detector tracking, the STGNet ablation and baseline, end-to-end lifts, the report."""
    root = store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])
    main, main_revision = load_checkpoint(store, repo_id("stgnet"))
    cfg = LiftingConfig.from_dict(main.config)
    _, test = split(load_clips(root), cfg)
    views = {"ours": held_out_views(test, cfg), "paper": held_out_views(test, cfg, held_out_cameras=False)}
    revisions = {DATASET_REPO_IDS["dog-mocap"]: content_revision(root), repo_id("stgnet"): main_revision}
    video = (shared_data_dir() or Path("/nonexistent")) / "video2d"
    models = {"stgnet": main, **_other_variants(store, revisions)}
    lifts = {variant: protocol_lifts(model, views) for variant, model in models.items()}
    protocols = {variant: protocol_figures(lifts[variant], views) for variant in models}
    headline = "ours_focal_given" if main.rays else "ours_focal_unknown"
    lifted = {variant: figures.get(headline, figures["ours_focal_unknown"]) for variant, figures in protocols.items()}
    ours = views["ours"]
    main_lifted = {given: lifts["stgnet"][_setting("ours", given)] for given in _focal_settings(main)}
    view = ours[0]
    noisy = corrupt(view.pixels[::2], video_dog().mirror_pairs, np.random.default_rng(TRACKING_SEED))
    results = {
        "tracking": tracking_figures(ours, video),
        "ablation": {_modules(v): m for v, m in lifted.items() if v.startswith("stgnet")},
        "baseline": {v: lifted[v] for v in ("stgnet", "videopose3d") if v in lifted},
        "headline": headline,
        "protocols": protocols,
        "protocol_meaning": PROTOCOLS,
        "off_axis": {f"focal_{'given' if g else 'unknown'}": off_axis_figures(p, ours) for g, p in main_lifted.items()},
        "leaving_the_frame": leaving_figures(main, *leaving_views(test, cfg)),
        "stgnet_without_flip": lifting_figures(lift_views(main, ours, False, main.rays), ours),  # what the average adds
        "test_flip": cfg.test_flip,
        "end_to_end": end_to_end_figures(main, view, noisy, video),
        "test_clips": sorted(cfg.test_clips),
        "held_out_views": len(ours),
        "test_frames": int(sum(len(v.pixels) for v in ours)),
        "paper": {"stgnet": {"mpjpe_mm": 23.948, "mpjve": 3.247}, "videopose3d": {"mpjpe_mm": 22.275, "mpjve": 4.395}},
        "mpjve_unit": "mm per frame at 60 fps (VideoPose3D's mean_velocity_error)",
    }
    first = main_lifted[main.rays][0][0]
    drawn, series = _drawn(view, first, noisy.xy, track(noisy.xy, noisy.confidence, VIDEO_FPS).xy)
    date = datetime.date.today().isoformat()
    evaluations = {
        repo_id(v): {**m, "setting": headline, "test_clips": results["test_clips"], "date": date}
        for v, m in lifted.items()
    }
    plots = [Plot("metrics/joint_error", "STGNet mean joint error per leg, root-relative", "mm", "lower is better")]
    rows = _tracking_rows(results["tracking"]) + _lifting_rows(results) + _end_to_end_rows(results["end_to_end"])
    checks = _checks(results["tracking"], lifted, results)
    return SuiteResult("lifting", results, rows, drawn, series, 60, revisions, checks, evaluations, plots=plots)


def _modules(variant: str) -> str:
    """Table I's N of an STGNet variant (``stgnet`` is N = 4)."""
    return str(int(variant[-1]) if variant.startswith("stgnet-n") else 4)


def _other_variants(store: HubStore, revisions: dict) -> dict:
    """The lifting checkpoints of the store besides the main STGNet (those not trained are left out)."""
    models = {}
    for variant in VARIANTS[1:]:
        try:
            models[variant], revisions[repo_id(variant)] = load_checkpoint(store, repo_id(variant))
        except RepoNotFoundError as exc:
            log.info("%s", exc)
    return models


def tracking_figures(views: list[View], video: Path) -> dict:
    """The tracking stages on the held-out views and BADJA's ``rs_dog``; real detector output where the data is."""
    tracking = {"projected_held_out": tracking_stages([v.pixels[::2] for v in views], VIDEO_FPS)}
    rs_dog = video / "badja" / "joint_annotations" / "rs_dog.json"
    if rs_dog.is_file():
        labels, _ = to_video_dog(read_keypoints(rs_dog), load_map("badja"))
        tracking["badja_rs_dog"] = tracking_stages([labels], VIDEO_FPS)
    horses = sorted((video / "horse_dlc_gait_auburn").glob("*.h5"))
    if horses:
        tracking["real_horse_auburn_dlc"] = real_tracking(horses, "horse_auburn", 15.0, read_dlc)
    cows = sorted((video / "cow_tleap_lameness" / "03_2023_keypoints").glob("*.csv"))
    if cows:
        tracking["real_cow_tleap"] = real_tracking(cows, "cow_tleap", 30.0, read_tleap_csv)
    return tracking


def end_to_end_figures(model, view: View, noisy, video: Path) -> dict:
    """A DeepLabCut CSV of the corrupted held-out ``view`` lifted by ``lift_file`` against its truth, and BADJA's
    ``rs_dog`` tracked and lifted (no 3D truth: its bone lengths and paw contacts)."""
    out = {}
    r = video_dog().root
    with tempfile.TemporaryDirectory() as tmp:
        csv_path = Path(tmp) / "projected_held_out_view.csv"
        write_dlc_csv(noisy.xy, noisy.confidence, video_dog().names, csv_path)
        result = lift_file(model, csv_path, tuple(view.size), VIDEO_FPS, camera=view.user_camera(True))
    truth = view.camera_points[::2]
    out["projected_dlc_csv"] = {
        "clip": view.clip,
        "frames": len(truth),
        "mpjpe_mm": round(1000 * mpjpe(result.joints_camera, truth, root=r), 2),
        "root_error_cm": round(100 * float(np.linalg.norm(result.root_camera - truth[:, r], axis=-1).mean()), 2),
        "bone_length_cv_mean": result.summary["bone_length_cv_mean"],
    }
    rs_dog = video / "badja" / "joint_annotations" / "rs_dog.json"
    if rs_dog.is_file():
        xy, likelihood = to_video_dog(read_keypoints(rs_dog), load_map("badja"))
        rs = lift_keypoints(model, xy, likelihood, (1280, 720), VIDEO_FPS, TrackerConfig())
        out["badja_rs_dog"] = {
            "image_size_assumed": [1280, 720],
            "bone_length_cv_mean": rs.summary["bone_length_cv_mean"],
            "paw_contact_height_std_cm": rs.summary["ground"]["paw_contact_height_std_cm"],
            "camera_pitch_down_deg": rs.summary["ground"]["camera_pitch_down_deg"],
        }
    return out


def _tracking_rows(tracking: dict) -> list[tuple]:
    rows = []
    for name, stages in tracking.items():
        if "raw" in stages:
            rows += [
                (f"tracking {name}: 2D error, {k.replace('_', ' ')}", v, "px")
                for k, v in stages.items()
                if k == "raw" or k.startswith(("filtered", "smoothed"))
            ]
            continue
        rows += [
            (
                f"tracking {name}: frames with swaps undone / points bridged",
                f"{stages['frames_with_swaps_undone']} / {stages['points_bridged']}",
                "count",
            ),
            (
                f"tracking {name}: 2D limb-length CV before / after",
                f"{stages['limb_length_cv_before']:.4f} / {stages['limb_length_cv_after']:.4f}",
                "",
            ),
        ]
    return rows


def _lifting_rows(results: dict) -> list[tuple]:
    named = {f"STGNet N={n}": m for n, m in sorted(results["ablation"].items())}
    named |= {**results["baseline"], "stgnet without the mirrored-input average": results["stgnet_without_flip"]}
    rows = [
        (
            f"{name}: MPJPE / P-MPJPE / MPJVE ({results['headline'].replace('_', ' ')})",
            f"{m['mpjpe_mm']:.1f} / {m['p_mpjpe_mm']:.1f} / {m['mpjve']:.2f}",
            "mm, mm, mm/frame",
        )
        for name, m in named.items()
    ]
    for variant, figures in results["protocols"].items():
        rows += [
            (
                f"{variant} {setting.replace('_', ' ')}: MPJPE / MPJVE / root error",
                f"{m['mpjpe_mm']:.1f} / {m['mpjve']:.2f} / {m['root_error_pct_of_distance']:.1f}",
                "mm, mm/frame, % of distance",
            )
            for setting, m in figures.items()
        ]
    for setting, m in results["off_axis"].items():
        rows.append(
            (
                f"stgnet off-axis, {setting.replace('_', ' ')}: MPJPE median tenth / last tenth (> {m['angle_edges_deg'][-2]} deg)",
                f"{m['median_share_mm']:.1f} / {m['last_share_mm']:.1f}",
                "mm",
            )
        )
    for setting, m in results["leaving_the_frame"].items():
        if isinstance(m, dict):
            rows.append(
                (
                    f"stgnet leaving the frame, {setting.replace('_', ' ')}: MPJPE fully visible frames, leaving / staying; frames with a point behind",
                    f"{m['leaving']['mpjpe_fully_visible_frames_mm']:.1f} / {m['staying']['mpjpe_fully_visible_frames_mm']:.1f}; "
                    f"{m['leaving']['frames_with_a_point_behind_the_camera']}",
                    "mm; frames",
                )
            )
    return rows


def _end_to_end_rows(end_to_end: dict) -> list[tuple]:
    return [
        (f"end to end {k}: {key.replace('_', ' ')}", value, "")
        for k, m in end_to_end.items()
        for key, value in m.items()
        if isinstance(value, float)
    ]


def _checks(tracking: dict, lifted: dict, results: dict) -> dict[str, bool]:
    """The issue's goals (the cpu-long preset's figures; a budget checkpoint is held to the budget's 45 mm)."""
    held = tracking["projected_held_out"]
    checks = {
        "tracking: refined < raw (held-out views)": held["smoothed_position_direction"] < held["raw"],
        "tracking: position + direction < position only (held-out views, smoothed)": held["smoothed_position_direction"]
        < held["smoothed_position_only"],
    }
    main = results["protocols"]["stgnet"]
    if "ours_focal_given" in main:
        checks["lifting: STGNet MPJPE, focal given <= 30 mm (cpu-long goal)"] = (
            main["ours_focal_given"]["mpjpe_mm"] <= 30
        )
        checks["lifting: STGNet MPJPE, focal given <= 45 mm (budget goal)"] = main["ours_focal_given"]["mpjpe_mm"] <= 45
        checks["lifting: STGNet root error, focal given <= 10 % of the distance"] = (
            main["ours_focal_given"]["root_error_pct_of_distance"] <= 10
        )
    checks["lifting: STGNet MPJPE, focal unknown <= 40 mm (cpu-long goal)"] = (
        main["ours_focal_unknown"]["mpjpe_mm"] <= 40
    )
    off_axis = next(iter(results["off_axis"].values()))
    checks["lifting: off-axis last tenth <= 1.5 x the median tenth"] = off_axis["last_over_median"] <= 1.5
    leaving = next(v for v in results["leaving_the_frame"].values() if isinstance(v, dict))
    checks["lifting: leaving the frame, fully visible frames within 1.3 x staying"] = leaving["ratio"] <= 1.3
    checks["lifting: no frame with a point behind the camera"] = all(
        v[k]["frames_with_a_point_behind_the_camera"] == 0
        for v in results["leaving_the_frame"].values()
        if isinstance(v, dict)
        for k in ("leaving", "staying")
    )
    if "videopose3d" in lifted:
        checks["lifting: STGNet MPJVE below VideoPose3D's"] = lifted["stgnet"]["mpjve"] < lifted["videopose3d"]["mpjve"]
    return checks
