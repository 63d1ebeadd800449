"""``motionhub datasets view NAME --episode K``: a Rerun recording of one episode.

The skeleton (from ``meta/skeleton.json``) moves on the ``frame`` and ``time`` timelines at the
dataset's own fps; VR trackers are drawn as points with their forward axes. Dog episodes are
put back in the world with their root trajectory. iCub episodes show the robot with its meshes
(``icub-models``' iCubGazeboV2_5, joints by name) moved by the stored joints and base pose, with the
source human 1 m to its left (each kind's ``view`` hook and ``view_offset``), and plot the feet contacts and the link-orientation errors. The
recording holds a text document with the dataset, episode, task, licence and the rerun-sdk version.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hub.constants import MOTIONHUB_META_FILE, SKELETON_FILE
from hub.datasets import dataset_kind
from hub.datasets.frames import episode_frames, read_frames
from hub.errors import NotFoundError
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


def record_episode(root: str | Path, episode: int, out: str | Path) -> Path:
    """Write episode ``episode`` of the dataset at ``root`` to the Rerun file ``out``; returns it."""
    import rerun as rr
    import rerun.blueprint as rrb

    root, out = Path(root), Path(out)
    info, meta, frames = _episode(root, episode)
    skeleton = Skeleton.from_json(root / SKELETON_FILE)
    fps = info["fps"]
    ep_meta = meta["episodes"][episode]
    rec = rr.RecordingStream(f"motionhub_{meta['name']}", recording_id=f"{meta['name']}-episode-{episode}")
    blueprint = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="motion"), rrb.TimeSeriesView(origin="plots", name="signals")
        )
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    rec.save(out, default_blueprint=blueprint)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "description",
        rr.TextDocument(
            f"# {meta['name']} episode {episode}\n\n- task: {ep_meta.get('task')}\n- clip: {ep_meta.get('clip')}\n- source licence: {ep_meta.get('licence')}\n"
            f"- fps: {fps}\n- rerun-sdk {rr.__version__}\n",
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )
    bones = [(j, p) for j, p in enumerate(skeleton.parents) if p >= 0]
    body = (
        frames["reference.mask"].reshape(-1) > 0.5
        if "reference.mask" in frames
        else np.ones(len(frames["frame_index"]), bool)
    )
    has_body = bool(body.any())
    kind = dataset_kind(meta["kind"])
    world = kind.world_positions(frames, skeleton) + np.asarray(kind.view_offset) if has_body else None
    trackers = frames.get("observation.trackers")
    names = [t["name"] for t in meta.get("trackers", [])]
    for i in range(len(frames["frame_index"])):
        rec.set_time("frame", sequence=i)
        rec.set_time("time", duration=i / fps)
        if world is not None and body[i]:
            rec.log("world/skeleton/joints", rr.Points3D(world[i], radii=0.012))
            rec.log(
                "world/skeleton/bones", rr.LineStrips3D([[world[i, p], world[i, j]] for j, p in bones], radii=0.006)
            )
        if trackers is not None:
            t = trackers[i].reshape(-1, 9).astype(np.float64)
            ok = frames["observation.tracker_mask"][i] > 0.5
            forward = rot6d_to_matrix(t[:, 3:])[:, :, 0] * 0.1
            rec.log("world/trackers", rr.Points3D(t[ok, :3], radii=0.025, labels=[n for n, k in zip(names, ok) if k]))
            rec.log("world/trackers/forward", rr.Arrows3D(origins=t[ok, :3], vectors=forward[ok]))
        for key in ("observation.foot_contacts", "observation.feet_contacts"):
            for k, value in enumerate(frames.get(key, [[]] * (i + 1))[i]):
                rec.log(f"plots/contacts/{k}", rr.Scalars(float(value)))
        if "retarget.orientation_error_deg" in frames:
            rec.log(
                "plots/orientation_error_deg",
                rr.Scalars(frames["retarget.orientation_error_deg"][i].astype(np.float64)),
            )
        if "observation.root_trajectory" in frames:
            rec.log("plots/speed", rr.Scalars(float(np.hypot(*frames["observation.root_trajectory"][i, 3:5]))))
    if kind.view is not None:
        kind.view(rec, root, frames, fps)
    rec.flush()
    return out
