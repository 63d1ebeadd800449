"""``motionhub eval run dogcode-table1``: Dog Code's Table 1, limb synchrony and foot skating.

On the held-out human clips (``DogCodeConfig.test_clips``: never used in training, named in the
output), each method maps the six trackers to dog motion: IK (R alone: its front legs, the neutral
standing body from the dog mocap, the head by IK), Ours, NoCB, NoR, NoRNoCB (the checkpoints
``motionhub/dogcode[-variant]`` of the store). The GMM-Mahalanobis scores of the ``datasets`` suite's
fits are averaged per frame (pose rows) or per window of 5 frames (window rows); "half pose" is the
front legs. Choice: mapped frames are 20 fps in the human's time, which is 60 fps in the dog's (the
dog data was slowed down x 3 for training), so windows of 5 mapped frames are scored against the
GMM of 5-frame windows of 60 fps dog mocap.

Synchrony: step events (lift-off, touch-down) of each human ankle against the dog front paw it
drives (the human's left foot -> the dog's left front paw), on each stretch of at least 1 s in which
the legs alone drive the paws (R's arm weight 0), matched within 100 ms, pooled over the clips, for
Ours, Ours without its planting stage (the networks only) and R alone (IK). Choice: a human foot is
down while within 5 cm of its low baseline, a paw within 5 cm x R's dog/human leg ratio (the same
lift for the dog's size), whatever their speed (height alone: the mapped paws may slide, which the
skating figure reports).
Foot skating: of Ours' four paws, beside the dog mocap's own.

With ``motionhub eval run dogcode-table1 --write-cards``, each checkpoint's model card gets its rows of the table
(``evaluation.json``, the card's Evaluation section and its ``model-index`` metadata; the weights are not touched).
"""

from __future__ import annotations

import datetime
import json
import logging

import numpy as np

from eval.gmm import PoseGMM, score_plot
from eval.metrics import foot_skating
from eval.registry import SuiteResult, register_suite
from eval.synchrony import limb_synchrony
from hub.constants import DATASET_REPO_IDS
from hub.datasets.dog_mocap import world_positions as dog_world_positions
from hub.datasets.frames import episode_frames, read_frames
from hub.dog import PAW_TIPS
from hub.errors import MotionhubError
from hub.kinematics import pose_fk
from hub.rerun_views import Plot
from hub.skeleton import Skeleton
from hub.store import HubStore, content_revision
from model_zoo.dogcode.configuration import DogCodeConfig
from model_zoo.dogcode.data import load_human
from model_zoo.dogcode.inference import Mapper, dog_motion_to_motion
from model_zoo.dogcode.method import repo_id
from model_zoo.dogcode.retargeter import human_joints
from model_zoo.registry import load_checkpoint

__all__ = ["dogcode_table1"]

log = logging.getLogger("motionhub.eval")
ROWS = {
    "half_pose": "dog-gmm-half-pose",
    "half_pose_window": "dog-gmm-half-window5-60fps",
    "full_pose": "dog-gmm-full-pose",
    "full_pose_window": "dog-gmm-full-window5-60fps",
}
METHODS = {"IK": None, "Ours": "ours", "NoCB": "nocb", "NoR": "nor", "NoRNoCB": "nornocb"}
METHOD_ABOUT = {
    "IK": "the retarget R alone (front legs), the neutral body, the head by IK",
    "Ours": "Dog Code",
    "NoCB": "Dog Code without the shared codebook",
    "NoR": "Dog Code without the retarget R",
    "NoRNoCB": "Dog Code without R and without the codebook",
}
PAPER_RATIOS = {"half_pose": 0.59, "half_pose_window": 0.56, "full_pose": 0.63, "full_pose_window": 0.68}


def _gmms(store: HubStore) -> dict[str, PoseGMM]:
    out = {}
    for row, name in ROWS.items():
        path = store.model_dir(f"motionhub/{name}")
        if not (path / "config.json").exists():
            raise MotionhubError(f"{path} is missing: fit the GMMs first with: motionhub eval run datasets")
        out[row] = PoseGMM.from_pretrained(path)
    return out


def _world(skeleton: Skeleton, dog) -> np.ndarray:
    motion = dog_motion_to_motion(dog, skeleton)
    return motion.positions()


@register_suite("dogcode-table1")
def dogcode_table1(store: HubStore) -> SuiteResult:
    """Dog Code Table 1 (IK, Ours, NoCB, NoR, NoRNoCB x half/full pose, per pose and window), synchrony, skating."""
    dog_root = store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])
    human_root = store.existing_dataset_dir(DATASET_REPO_IDS["human-vr-tracks"])
    skeleton = Skeleton.from_json(dog_root / "meta/skeleton.json")
    names = json.loads((dog_root / "meta/info.json").read_text())["features"]["observation.state"]["names"]
    gmms = _gmms(store)
    models, revisions = (
        {},
        {
            DATASET_REPO_IDS["dog-mocap"]: content_revision(dog_root),
            DATASET_REPO_IDS["human-vr-tracks"]: content_revision(human_root),
        },
    )
    for method, variant in METHODS.items():
        if variant is None:
            continue
        models[method], revisions[repo_id(variant)] = load_checkpoint(store, repo_id(variant))
    ours = models["Ours"]
    cfg = DogCodeConfig.from_checkpoint(ours.config)
    mappers = {m: Mapper(models.get(m), skeleton, ours.neutral_pose.numpy().astype(np.float64)) for m in METHODS}
    clips = load_human(human_root, cfg, mappers["IK"].retargeter, test=True)
    if not clips:
        raise MotionhubError(f"none of the test clips {cfg.test_clips} is in {human_root}")
    mapped = {
        m: [mapper.map(c.positions, c.rotations, c.fps, body=c.body) for c in clips] for m, mapper in mappers.items()
    }
    table = {
        row: {
            m: float(np.mean(np.concatenate([gmms[row].score_motion(d.poses, names) for d in mapped[m]])))
            for m in METHODS
        }
        for row in ROWS
    }
    frames = sum(len(c.positions) for c in clips)
    results: dict = {
        "table": table,
        "test_clips": [c.clip for c in clips],
        "test_frames_20fps": frames,
        "test_seconds": frames / cfg.fps,
        "human_frames_at_60fps": int(round(frames / cfg.fps * 60)),
        "checkpoints": revisions,
    }
    results["ratios_ours_over_ik"] = {row: table[row]["Ours"] / table[row]["IK"] for row in ROWS}
    results["paper_ratios_ours_over_ik"] = PAPER_RATIOS
    rows = [(f"{row}: {m}", round(v, 2), "Mahalanobis") for row, vals in table.items() for m, v in vals.items()]

    # Synchrony of the human feet with the dog's front paws (stretches driven by the legs), and foot skating.
    paws = [skeleton.index(n) for n in PAW_TIPS]
    unplanted = Mapper(models["Ours"], skeleton, plant=False)
    mapped["Ours, networks only"] = [unplanted.map(c.positions, c.rotations, c.fps) for c in clips]
    worlds = {m: [_world(skeleton, d) for d in mapped[m]] for m in ("IK", "Ours", "Ours, networks only")}
    scale = mappers["IK"].retargeter.scale
    sync = {
        m: {
            side: _synchrony(clips, mapped[m], worlds[m], side, paw, cfg.fps, scale)
            for side, paw in (("left", paws[0]), ("right", paws[1]))
        }
        for m in worlds
    }
    results["synchrony_ours"], results["synchrony_ik"], results["synchrony_ours_networks_only"] = (
        sync["Ours"],
        sync["IK"],
        sync["Ours, networks only"],
    )
    skate_ours, skate_networks = (
        foot_skating(np.concatenate([w[:, paws] for w in worlds[m]]), cfg.fps) for m in ("Ours", "Ours, networks only")
    )
    dog_frames = read_frames(dog_root)
    dog_world = dog_world_positions(episode_frames(dog_frames, 0), skeleton)
    skate_mocap = foot_skating(dog_world[:, paws], 60)
    results["foot_skating"] = {
        "ours": skate_ours,
        "ours_networks_only": skate_networks,
        "dog_mocap_episode_0": skate_mocap,
    }
    for method, key in (
        ("Ours", "synchrony_ours"),
        ("IK", "synchrony_ik"),
        ("Ours, networks only", "synchrony_ours_networks_only"),
    ):
        for side, s in results[key].items():
            rows.append(
                (
                    f"synchrony {side} foot -> front paw ({method}): precision / recall",
                    f"{s['precision']:.2f} / {s['recall']:.2f}",
                    "within 100 ms",
                )
            )
    rows += [
        ("paw skating, Ours", round(skate_ours, 4), "fraction of contact frames"),
        ("paw skating, Ours (networks only)", round(skate_networks, 4), "fraction of contact frames"),
        ("paw skating, dog mocap", round(skate_mocap, 4), "fraction of contact frames"),
    ]
    checks = {f"{row}: Ours < IK": table[row]["Ours"] < table[row]["IK"] for row in ROWS}
    checks.update(
        {
            f"{row}: NoR and NoRNoCB > Ours": min(table[row]["NoR"], table[row]["NoRNoCB"]) > table[row]["Ours"]
            for row in ROWS
        }
    )
    checks["synchrony >= 0.9 (precision and recall, both feet)"] = all(
        min(s["precision"], s["recall"]) >= 0.9 for s in sync["Ours"].values()
    )
    evaluations = {  # each checkpoint's card gets its own rows (eval run --write-cards)
        repo_id(variant): {
            "table": {row: {"method": table[row][method], "IK": table[row]["IK"]} for row in ROWS},
            "test_clips": results["test_clips"],
            "test_seconds": results["test_seconds"],
            "date": datetime.date.today().isoformat(),
            "synchrony": results["synchrony_ours"] if method == "Ours" else None,
            "synchrony_networks_only": results["synchrony_ours_networks_only"] if method == "Ours" else None,
        }
        for method, variant in METHODS.items()
        if variant is not None
    }

    first = clips[0]
    human_world = pose_fk(_canonical(), first.body)[0]
    drawn = [
        {
            "path": "world/human",
            "label": "human input (VR trackers green)",
            "skeleton": _canonical(),
            "positions": human_world,
            "fps": cfg.fps,
            "trackers": first.positions,
        }
    ]
    for k, m in enumerate(METHODS):
        world = _world(skeleton, mapped[m][0]) + np.array([0.0, -1.0 - k, 0.0])
        drawn.append(
            {
                "path": f"world/dog/{m}",
                "label": m,
                "about": METHOD_ABOUT[m],
                "skeleton": skeleton,
                "positions": world,
                "fps": cfg.fps,
            }
        )
    series = {
        f"metrics/{row}/{m}": gmms[row].score_motion(mapped[m][0].poses, names)
        for row in ("half_pose", "full_pose")
        for m in METHODS
    }
    series["metrics/sitting/Ours"] = mapped["Ours"][0].sitting
    plots = [score_plot(f"metrics/{row}", ROWS[row]) for row in ("half_pose", "full_pose")]
    plots.append(Plot("metrics/sitting", "Dog Code's sitting state", "1 = sitting", "", lanes=True))
    return SuiteResult(
        "dogcode-table1", results, rows, drawn, series, cfg.fps, revisions, checks, evaluations, plots=plots
    )


def _synchrony(clips: list, dogs: list, worlds: list, side: str, paw: int, fps: float, scale: float) -> dict:
    """Step events of the human's ``side`` ankle against the dog paw ``paw`` over each stretch of at least 1 s where the
    legs alone drive the paws (events of one stretch are never joined to the next), pooled over the clips."""
    events = []
    for clip, dog, world in zip(clips, dogs, worlds):
        ankle = human_joints(clip.positions, clip.rotations)[f"{side}_ankle"]
        for a, b in _runs(dog.sitting == 0.0):
            if b - a >= fps:
                events.append(
                    limb_synchrony(
                        ankle[a:b],
                        fps,
                        world[a:b, paw],
                        fps,
                        tolerance_s=0.1,
                        source_baseline="low",
                        target_baseline="low",
                        speed=np.inf,
                        target_scale=scale,
                    )
                )
    matched, human_n, dog_n = (
        sum(getattr(e, k) for e in events) for k in ("matched", "source_events", "target_events")
    )
    lags = [e.median_lag_s for e in events if e.matched]
    return {
        "precision": matched / dog_n if dog_n else float("nan"),
        "recall": matched / human_n if human_n else float("nan"),
        "median_lag_s": float(np.median(lags)) if lags else float("nan"),
        "matched": int(matched),
        "human_events": int(human_n),
        "dog_events": int(dog_n),
    }


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of each run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return list(zip(edges[::2], edges[1::2]))


def _canonical():
    from hub.human_body import canonical_human

    return canonical_human()
