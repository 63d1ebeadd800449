"""``motionhub datasets view NAME --episode K``: a Rerun recording of one episode.

The skeleton (from ``meta/skeleton.json``) moves on the ``frame`` and ``time`` timelines at the
dataset's own fps, labelled with what it is (each kind's ``view_label``); VR trackers are drawn as
green points, named, with their forward axes. Dog episodes are put back in the world with their root
trajectory. iCub episodes show the robot with its visual meshes (``icub-models``' iCubGazeboV2_5,
joints by name; collision geometry a hidden layer) moved by the stored joints and base pose, with the
source human 1 m to its left (each kind's ``view`` hook and ``view_offset``). Plots, series named
after the dataset's feature names: contacts as one lane per foot, the retarget's link-orientation
errors (legs; torso and arms), the root speed; a plot with nothing to show is left out. The text view
holds the dataset, episode, task, licence, frames, rerun-sdk version and a legend of the colours. The
layout is ``hub.rerun_views.layout``, the camera framed on what was drawn.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hub.constants import MOTIONHUB_META_FILE, SKELETON_FILE
from hub.datasets import dataset_kind
from hub.datasets.frames import episode_frames, read_frames
from hub.errors import NotFoundError
from hub.rerun_views import (
    COLOUR_NAMES,
    TRACKER_COLOUR,
    Plot,
    colour,
    eye_on,
    group_series,
    layout,
    log_label,
    log_plots,
    log_skeleton,
    robot_extent,
)
from hub.rotations import rot6d_to_matrix
from hub.skeleton import Skeleton

__all__ = ["record_episode"]


def _episode(root: Path, episode: int) -> tuple[dict, dict, dict]:
    info = json.loads((root / "meta" / "info.json").read_text())
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    if not 0 <= episode < info["total_episodes"]:
        raise NotFoundError(
            f"episode {episode} does not exist: the dataset has episodes 0..{info['total_episodes'] - 1}"
        )
    return info, meta, episode_frames(read_frames(root), episode)


PLOTS = (
    Plot("plots/contacts", "foot contacts", "lane per foot, raised = in contact", lanes=True),
    Plot("plots/orientation_error/legs", "retarget link orientation error, legs", "deg", "lower follows the human"),
    Plot(
        "plots/orientation_error/upper",
        "retarget link orientation error, torso and arms",
        "deg",
        "lower follows the human",
    ),
    Plot("plots/speed", "root speed", "m/s"),
)


def _signals(frames: dict, info: dict) -> dict[str, np.ndarray]:
    """Plot path -> values, series named after the dataset's feature names."""
    features, out = info["features"], {}
    for key in ("observation.foot_contacts", "observation.feet_contacts"):
        for k, name in enumerate(features.get(key, {}).get("names") or []):
            out[f"plots/contacts/{name.removesuffix('.contact')}"] = frames[key][:, k]
    if "retarget.orientation_error_deg" in frames:
        for k, name in enumerate(features["retarget.orientation_error_deg"]["names"]):
            group = "legs" if "Leg" in name or "Foot" in name else "upper"
            out[f"plots/orientation_error/{group}/{name}"] = frames["retarget.orientation_error_deg"][:, k]
    if "observation.root_trajectory" in frames:
        out["plots/speed/root"] = np.hypot(*frames["observation.root_trajectory"][:, 3:5].T)
    return out


def record_episode(root: str | Path, episode: int, out: str | Path, kinds: Mapping[str, str] | None = None) -> Path:
    """Write episode ``episode`` of the dataset at ``root`` (its kind one of ``kinds``: ``hub.datasets.dataset_kind``)
    to the Rerun file ``out``; returns it."""
    import rerun as rr

    root, out = Path(root), Path(out)
    info, meta, frames = _episode(root, episode)
    skeleton = Skeleton.from_json(root / SKELETON_FILE)
    fps = info["fps"]
    ep_meta = meta["episodes"][episode]
    kind = dataset_kind(meta["kind"], kinds)
    body = (
        frames["reference.mask"].reshape(-1) > 0.5
        if "reference.mask" in frames
        else np.ones(len(frames["frame_index"]), bool)
    )
    world = None
    if body.any():
        world = kind.world_positions(frames, skeleton) + np.asarray(kind.view_offset)
        world = np.where(body[:, None, None], world, np.nan)
    signals = _signals(frames, info)
    rec = rr.RecordingStream(f"motionhub_{meta['name']}", recording_id=f"{meta['name']}-episode-{episode}")
    out.parent.mkdir(parents=True, exist_ok=True)
    rec.save(out)  # the blueprint goes last: it is framed on what was drawn
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    legend, points = [], []
    if world is not None:
        log_skeleton(rec, "world/skeleton", list(skeleton.parents), world, fps, label=kind.view_label, rgb=colour(0))
        legend.append(f"| {COLOUR_NAMES[0]} | {kind.view_label} |")
        points.append(world.reshape(-1, 3))
    trackers = frames.get("observation.trackers")
    if trackers is not None:
        _log_trackers(rec, frames, [t["name"] for t in meta.get("trackers", [])], fps)
        legend.append("| green | VR trackers (points: position, arrows: forward axis) |")
        points.append(trackers.reshape(len(trackers), -1, 9)[..., :3].reshape(-1, 3))
    robots = kind.view(rec, root, frames, fps) if kind.view is not None else []
    for k, (path, base, label) in enumerate(robots, start=1):
        log_label(rec, f"{path}_label", np.asarray(base) + [0.0, 0.0, 0.7], fps, label, colour(k), None)
        legend.append(f"| {COLOUR_NAMES[k]} (label) | {label}: visual meshes, collision geometry a hidden layer |")
        points.append(robot_extent(base))
    grouped = group_series(list(PLOTS), signals)
    log_plots(rec, grouped, signals, fps)
    rec.log(
        "description",
        rr.TextDocument(
            f"# {meta['name']} episode {episode}\n\n- task: {ep_meta.get('task')}\n- clip: {ep_meta.get('clip')}\n"
            f"- source licence: {ep_meta.get('licence')}\n- {len(frames['frame_index'])} frames at {fps} fps\n"
            f"- rerun-sdk {rr.__version__}\n\n## What the 3D view shows\n\n| colour | what |\n|---|---|\n"
            + "\n".join(legend)
            + "\n",
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )
    blueprint = layout(
        text="description",
        text_name="description",
        space="world",
        eye=eye_on(np.concatenate(points) if points else np.zeros((0, 3))),
        hidden=[f"{path}/collision_geometries" for path, _, _ in robots],
        plots=grouped,
        space_name="motion",
    )
    rec.send_blueprint(blueprint, make_active=True, make_default=True)
    rec.flush()
    rec.disconnect()
    return out


def _log_trackers(rec, frames: dict, names: list[str], fps: float) -> None:
    import rerun as rr

    trackers = frames["observation.trackers"]
    for i in range(len(trackers)):
        rec.set_time("frame", sequence=i)
        rec.set_time("time", duration=i / fps)
        t = trackers[i].reshape(-1, 9).astype(np.float64)
        ok = frames["observation.tracker_mask"][i] > 0.5
        forward = rot6d_to_matrix(t[:, 3:])[:, :, 0] * 0.1
        rec.log(
            "world/trackers",
            rr.Points3D(t[ok, :3], radii=0.025, colors=[TRACKER_COLOUR], labels=[n for n, k in zip(names, ok) if k]),
        )
        rec.log("world/trackers/forward", rr.Arrows3D(origins=t[ok, :3], vectors=forward[ok], colors=[TRACKER_COLOUR]))
