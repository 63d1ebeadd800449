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
Foot skating: of Ours' four paws, each and together, beside the dog mocap's own (all its episodes, pooled by their
contact frames; the figure of episode 0 alone, a dog standing still, was 1.1 %).

Held-out styles (``DogCodeConfig.test_styles``: walking styles of human-vr-tracks none of whose clips is in D^H):
Table 1's rows for IK and Ours and the synchrony of Ours, with and without planting, on all their clips, beside the
test clips' figures; and Ours / IK over the clips that walk alone in both sets (the held-out styles are mostly walks,
the test clips mostly standing and sitting, which score differently), checked the same way. Transitions: the jerk of the front legs (the upper arm, forearm, hand and paw tip points, world,
m/s^3 by third differences) over the second before and after each switch of R between standing and sitting (its arm
weight crossing 0.5), for Ours and the networks alone, against the dog mocap's own switches (its hips crossing 0.3 m
above the lowest paw, in its clips named sit, sit_stand and sit_walk), both at 20 fps in the time they play in (the
mocap's every third frame: the real dog's speed, not slowed down).

With ``motionhub eval run dogcode-table1 --write-cards``, each checkpoint's model card gets its rows of the table
(``evaluation.json``, the card's Evaluation section and its ``model-index`` metadata; the weights are not touched).
"""

from __future__ import annotations

import datetime
import json
import logging

import numpy as np

from eval.gmm import DOG_GMMS, load_dog_gmms, score_plot
from eval.metrics import foot_skating
from eval.registry import SuiteResult, register_suite
from eval.synchrony import limb_synchrony
from hub.constants import DATASET_REPO_IDS
from hub.datasets.dog_mocap import world_positions as dog_world_positions
from hub.datasets.frames import episode_frames, read_frames
from hub.dog import FRONT_LEGS, PAW_TIPS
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
ROWS = DOG_GMMS  # Table 1's rows and the GMM each is scored by
METHODS = {"IK": None, "Ours": "ours", "NoCB": "nocb", "NoR": "nor", "NoRNoCB": "nornocb"}
METHOD_ABOUT = {
    "IK": "the retarget R alone (front legs), the neutral body, the head by IK",
    "Ours": "Dog Code",
    "NoCB": "Dog Code without the shared codebook",
    "NoR": "Dog Code without the retarget R",
    "NoRNoCB": "Dog Code without R and without the codebook",
}
SIDES = ("left", "right")  # the human's feet, and the front paws they drive (PAW_TIPS[:2])
SIT_HIPS_M = 0.3  # a dog mocap switch between standing and sitting: its hips cross this height above the lowest paw
PAPER_RATIOS = {"half_pose": 0.59, "half_pose_window": 0.56, "full_pose": 0.63, "full_pose_window": 0.68}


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
    gmms = load_dog_gmms(store)
    models, revisions = _checkpoints(store, dog_root, human_root)
    ours = models["Ours"]
    cfg = DogCodeConfig.from_dict(ours.config)
    mappers = {m: Mapper(models.get(m), skeleton, ours.neutral_pose.numpy().astype(np.float64)) for m in METHODS}
    unplanted = Mapper(ours, skeleton, plant=False)
    clips = load_human(human_root, cfg, split="test")
    if not clips:
        raise MotionhubError(f"none of the test clips {cfg.test_clips} is in {human_root}")
    mapped = {
        m: [mapper.map(c.positions, c.rotations, c.fps, body=c.body) for c in clips] for m, mapper in mappers.items()
    }
    mapped["Ours, networks only"] = [unplanted.map(c.positions, c.rotations, c.fps) for c in clips]
    worlds = {m: [_world(skeleton, d) for d in mapped[m]] for m in ("IK", "Ours", "Ours, networks only")}
    scale = mappers["IK"].retargeter.scale
    mocap_worlds, sitting_episodes = _dog_mocap(dog_root, skeleton)
    figures = [
        table_figures(gmms, clips, mapped, names, cfg),
        synchrony_figures(clips, mapped, worlds, skeleton, cfg.fps, scale),
        skating_figures(worlds, mocap_worlds, skeleton, cfg.fps),
        transition_figures(clips, mapped, worlds, sitting_episodes, skeleton, cfg.fps),
    ]
    results = {"checkpoints": revisions, **{k: v for f in figures for k, v in f[0].items()}}
    rows = [r for f in figures for r in f[1]]
    checks = {k: v for f in figures for k, v in f[2].items()}
    style_clips = load_human(human_root, cfg, split="styles")
    if style_clips:
        held = _held_out_styles(style_clips, mappers, unplanted, gmms, names, skeleton, cfg, scale)
        results["held_out_styles"] = {**held, "styles": sorted(cfg.test_styles)}
        rows += _held_out_rows(results["held_out_styles"]) + _ratio_rows(results, held)
        checks.update(_held_out_checks(held, results["ratios_ours_over_ik"], results["walks_ratios_ours_over_ik"]))
    drawn, series, plots = _report(clips[0], mapped, gmms, skeleton, names, cfg.fps)
    return SuiteResult(
        "dogcode-table1", results, rows, drawn, series, cfg.fps, revisions, checks, _evaluations(results), plots=plots
    )


def _checkpoints(store: HubStore, dog_root, human_root) -> tuple[dict, dict]:
    """Each method's checkpoint (IK has none), and the revisions of the checkpoints and the datasets."""
    revisions = {
        DATASET_REPO_IDS["dog-mocap"]: content_revision(dog_root),
        DATASET_REPO_IDS["human-vr-tracks"]: content_revision(human_root),
    }
    models = {}
    for method, variant in METHODS.items():
        if variant is not None:
            models[method], revisions[repo_id(variant)] = load_checkpoint(store, repo_id(variant))
    return models, revisions


def table_figures(gmms: dict, clips: list, mapped: dict, names: list[str], cfg: DogCodeConfig) -> tuple:
    """Table 1 on the test clips, Ours / IK per row (all clips, and their walks), and the paper's ratios."""
    table = _table(gmms, mapped, names, METHODS)
    frames = sum(len(c.positions) for c in clips)
    results = {
        "table": table,
        "test_clips": [c.clip for c in clips],
        "test_frames_20fps": frames,
        "test_seconds": frames / cfg.fps,
        "human_frames_at_60fps": int(round(frames / cfg.fps * 60)),
        "ratios_ours_over_ik": {row: table[row]["Ours"] / table[row]["IK"] for row in ROWS},
        "walks_ratios_ours_over_ik": _walk_ratios(gmms, clips, mapped, names),
        "paper_ratios_ours_over_ik": PAPER_RATIOS,
    }
    rows = [(f"{row}: {m}", round(v, 2), "Mahalanobis") for row, vals in table.items() for m, v in vals.items()]
    checks = {f"{row}: Ours < IK": table[row]["Ours"] < table[row]["IK"] for row in ROWS}
    checks |= {
        f"{row}: NoR and NoRNoCB > Ours": min(table[row]["NoR"], table[row]["NoRNoCB"]) > table[row]["Ours"]
        for row in ROWS
    }
    return results, rows, checks


def synchrony_figures(clips: list, mapped: dict, worlds: dict, skeleton: Skeleton, fps: float, scale: float) -> tuple:
    """The human feet against the front paws they drive, for Ours, IK and Ours without planting."""
    paws = [skeleton.index(n) for n in PAW_TIPS[:2]]
    sync = {
        m: {side: _synchrony(clips, mapped[m], worlds[m], side, paw, fps, scale) for side, paw in zip(SIDES, paws)}
        for m in worlds
    }
    keys = {"Ours": "synchrony_ours", "IK": "synchrony_ik", "Ours, networks only": "synchrony_ours_networks_only"}
    results = {key: sync[m] for m, key in keys.items()}
    rows = [
        (
            f"synchrony {side} foot -> front paw ({m}): precision / recall",
            f"{s['precision']:.2f} / {s['recall']:.2f}",
            "within 100 ms",
        )
        for m in keys
        for side, s in sync[m].items()
    ]

    def at_least(m: str, level: float) -> bool:
        return all(min(s["precision"], s["recall"]) >= level for s in sync[m].values())

    checks = {
        "synchrony >= 0.9 (precision and recall, both feet)": at_least("Ours", 0.9),
        "synchrony >= 0.95 (precision and recall, both feet)": at_least("Ours", 0.95),
        "synchrony of the networks alone >= 0.8 (precision and recall, both feet)": at_least(
            "Ours, networks only", 0.8
        ),
    }
    return results, rows, checks


def skating_figures(worlds: dict, mocap_worlds: list, skeleton: Skeleton, fps: float) -> tuple:
    """Paw skating of Ours (with and without planting; each paw) beside the dog mocap's (all its episodes, 60 fps)."""
    paws = [skeleton.index(n) for n in PAW_TIPS]
    ours, networks = (pooled_skating([w[:, paws] for w in worlds[m]], fps) for m in ("Ours", "Ours, networks only"))
    mocap = pooled_skating([w[:, paws] for w in mocap_worlds], 60)
    per_paw = {name: pooled_skating([w[:, [paw]] for w in worlds["Ours"]], fps) for name, paw in zip(PAW_TIPS, paws)}
    mocap_per_paw = {name: pooled_skating([w[:, [paw]] for w in mocap_worlds], 60) for name, paw in zip(PAW_TIPS, paws)}
    results = {
        "foot_skating": {
            "ours": ours,
            "ours_networks_only": networks,
            "dog_mocap": mocap,
            "ours_per_paw": per_paw,
            "dog_mocap_per_paw": mocap_per_paw,
        }
    }
    unit = "fraction of contact frames"
    rows = [
        ("paw skating, Ours", round(ours, 4), unit),
        ("paw skating, Ours (networks only)", round(networks, 4), unit),
        ("paw skating, dog mocap", round(mocap, 4), unit),
    ]
    rows += [(f"paw skating, Ours, {name}", round(v, 4), unit) for name, v in per_paw.items()]
    checks = {"paw skating of each paw <= 2x the dog mocap's": all(v <= 2 * mocap for v in per_paw.values())}
    return results, rows, checks


def transition_figures(
    clips: list, mapped: dict, worlds: dict, sitting_episodes: list, skeleton: Skeleton, fps: float
) -> tuple:
    """The front legs' jerk around each standing <-> sitting switch, Ours and its networks alone, against the dog
    mocap's own switches (every third frame: 20 fps in the real dog's time)."""
    front_points = [skeleton.index(n) for leg in FRONT_LEGS.values() for n in leg[1:]]
    mapped_jerk, networks_jerk = (
        [
            {"clip": clip.clip, **j}
            for clip, dog, world in zip(clips, mapped[m], worlds[m])
            for j in transition_jerk(world[:, front_points], _crossings(dog.sitting, 0.5), fps)
        ]
        for m in ("Ours", "Ours, networks only")
    )
    mocap_jerk = [
        {"episode": e, **j}
        for e, world, hips in sitting_episodes
        for j in transition_jerk(world[::3][:, front_points], _crossings(hips[::3], SIT_HIPS_M), 20)
    ]
    results = {"transitions": {"ours": mapped_jerk, "ours_networks_only": networks_jerk, "dog_mocap": mocap_jerk}}
    if not (mapped_jerk and mocap_jerk):
        return results, [], {}
    rows = [
        (
            f"front-leg jerk around a switch, {label} ({j['clip']} at {j['time_s']:.1f} s): mean / peak",
            f"{j['mean_jerk']:.1f} / {j['peak_jerk']:.1f}",
            "m/s^3",
        )
        for label, jerks in (("Ours", mapped_jerk), ("Ours, networks only", networks_jerk))
        for j in jerks
    ]
    means, peaks = [j["mean_jerk"] for j in mocap_jerk], [j["peak_jerk"] for j in mocap_jerk]
    rows.append(
        (
            f"front-leg jerk around a switch, dog mocap ({len(mocap_jerk)} switches): mean / peak range",
            f"{min(means):.1f}-{max(means):.1f} / {min(peaks):.1f}-{max(peaks):.1f}",
            "m/s^3",
        )
    )
    within = all(j["peak_jerk"] <= max(peaks) for j in mapped_jerk)
    return results, rows, {"front-leg jerk around each switch within the dog mocap's range (peak)": within}


def _ratio_rows(results: dict, held: dict) -> list[tuple]:
    """Ours / IK per row on the test clips and the held-out styles, all clips and their walks."""
    walks = [r for r in (results["walks_ratios_ours_over_ik"], held["walks_ratios_ours_over_ik"]) if r]
    return [
        (
            f"Ours / IK {row}: test clips, held-out styles (all; walks)",
            f"{results['ratios_ours_over_ik'][row]:.3f}, {held['ratios_ours_over_ik'][row]:.3f}; "
            + ", ".join(f"{r[row]:.3f}" for r in walks),
            "ratio",
        )
        for row in ROWS
    ]


def _evaluations(results: dict) -> dict:
    """Each checkpoint's card gets its own rows (``eval run --write-cards``)."""
    table = results["table"]
    return {
        repo_id(variant): {
            "table": {row: {"method": table[row][method], "IK": table[row]["IK"]} for row in ROWS},
            "test_clips": results["test_clips"],
            "test_seconds": results["test_seconds"],
            "date": datetime.date.today().isoformat(),
            "synchrony": results["synchrony_ours"] if method == "Ours" else None,
            "synchrony_networks_only": results["synchrony_ours_networks_only"] if method == "Ours" else None,
            "held_out_styles": _held_out_card(results.get("held_out_styles"), method),
        }
        for method, variant in METHODS.items()
        if variant is not None
    }


def _report(first, mapped: dict, gmms: dict, skeleton: Skeleton, names: list[str], fps: float) -> tuple:
    """The first test clip: the human with its trackers and every method's dog beside it, their scores and Ours'
    sitting state."""
    drawn = [
        {
            "path": "world/human",
            "label": "human input (VR trackers green)",
            "skeleton": _canonical(),
            "positions": pose_fk(_canonical(), first.body)[0],
            "fps": fps,
            "trackers": first.positions,
        }
    ]
    for k, m in enumerate(METHODS):
        drawn.append(
            {
                "path": f"world/dog/{m}",
                "label": m,
                "about": METHOD_ABOUT[m],
                "skeleton": skeleton,
                "positions": _world(skeleton, mapped[m][0]) + np.array([0.0, -1.0 - k, 0.0]),
                "fps": fps,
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
    return drawn, series, plots


def pooled_skating(feet: list[np.ndarray], fps: float, height: float = 0.05) -> float:
    """``foot_skating`` over several clips' feet (T, F, 3) pooled by their contact frames (clips are not joined: a
    join would be a jump)."""
    contacts = [int((f[..., 2] < height).sum()) for f in feet]
    sliding = sum(foot_skating(f, fps, height=height) * c for f, c in zip(feet, contacts))
    return float(sliding / max(sum(contacts), 1))


def _dog_mocap(dog_root, skeleton: Skeleton) -> tuple[list[np.ndarray], list[tuple[int, np.ndarray, np.ndarray]]]:
    """The dog mocap's world positions (T, J, 3) per episode, and its clips named for sitting (motion_imitation's
    ``sit``, ``sit_stand``, ``sit_walk``; the switches are found by the hips, whatever the name says): (episode, world
    positions, hips height above the lowest paw)."""
    frames = read_frames(dog_root)
    meta = json.loads((dog_root / "meta/motionhub.json").read_text())
    hips, paws = skeleton.index("Hips"), [skeleton.index(n) for n in PAW_TIPS]
    worlds, sitting = [], []
    for e in meta["episodes"]:
        ep = episode_frames(frames, e["episode_index"])
        world = dog_world_positions(ep, skeleton)
        worlds.append(world)
        if e.get("source_task", e["task"]).startswith("sit"):
            sitting.append((e["episode_index"], world, world[:, hips, 2] - world[:, paws, 2].min(axis=1)))
    return worlds, sitting


def _crossings(values: np.ndarray, level: float) -> np.ndarray:
    """Frames where ``values`` crosses ``level`` (either way), each kept only 1 s (20 frames) after the previous."""
    above = np.asarray(values) > level
    frames = np.flatnonzero(above[1:] != above[:-1]) + 1
    kept: list[int] = []
    for f in frames:
        if not kept or f - kept[-1] >= 20:
            kept.append(int(f))
    return np.array(kept, dtype=int)


def transition_jerk(points: np.ndarray, switches: np.ndarray, fps: float, half_window_s: float = 1.0) -> list[dict]:
    """The jerk (m/s^3; third differences, mean norm over the points) of points (T, P, 3) over ``half_window_s``
    before and after each switch frame: its mean and its peak frame, and the switch's time (s)."""
    jerk = np.linalg.norm(np.diff(points, n=3, axis=0), axis=-1).mean(-1) * fps**3  # (T - 3,)
    half, out = int(round(half_window_s * fps)), []
    for f in switches:
        a, b = max(f - half, 0), min(f + half, len(jerk))
        if b - a >= 4:
            out.append({"time_s": f / fps, "mean_jerk": float(jerk[a:b].mean()), "peak_jerk": float(jerk[a:b].max())})
    return out


def _table(gmms: dict, mapped: dict, names: list[str], methods) -> dict[str, dict[str, float]]:
    """Table 1: each row's GMM score of each method's mapped clips, averaged over all their frames."""
    return {
        row: {
            m: float(np.mean(np.concatenate([gmms[row].score_motion(d.poses, names) for d in mapped[m]])))
            for m in methods
        }
        for row in ROWS
    }


def _held_out_styles(clips, mappers, unplanted, gmms, names, skeleton, cfg, scale) -> dict:
    """Table 1's rows for IK and Ours and Ours' synchrony (with and without planting) on the held-out styles' clips."""
    paws = [skeleton.index(n) for n in PAW_TIPS[:2]]
    mapped = {m: [mappers[m].map(c.positions, c.rotations, c.fps) for c in clips] for m in ("IK", "Ours")}
    mapped["Ours, networks only"] = [unplanted.map(c.positions, c.rotations, c.fps) for c in clips]
    table = _table(gmms, mapped, names, ("IK", "Ours"))
    sync = {}
    for m in ("Ours", "Ours, networks only"):
        worlds = [_world(skeleton, d) for d in mapped[m]]
        sync[m] = {
            side: _synchrony(clips, mapped[m], worlds, side, paw, cfg.fps, scale)
            for side, paw in zip(("left", "right"), paws)
        }
    frames = sum(len(c.positions) for c in clips)
    return {
        "clips": len(clips),
        "seconds": frames / cfg.fps,
        "table": table,
        "ratios_ours_over_ik": {row: table[row]["Ours"] / table[row]["IK"] for row in ROWS},
        "walks_ratios_ours_over_ik": _walk_ratios(gmms, clips, mapped, names),
        "synchrony_ours": sync["Ours"],
        "synchrony_ours_networks_only": sync["Ours, networks only"],
    }


def _walk_ratios(gmms: dict, clips: list, mapped: dict, names: list[str]) -> dict[str, float] | None:
    """Ours / IK of each row over the clips that walk (their names say ``walk``): the held-out styles are mostly walks,
    the test clips mostly not, so these compare like with like."""
    walks = [k for k, c in enumerate(clips) if "walk" in c.clip.rsplit("/", 1)[-1]]
    if not walks:
        return None
    table = _table(gmms, {m: [mapped[m][k] for k in walks] for m in ("IK", "Ours")}, names, ("IK", "Ours"))
    return {row: table[row]["Ours"] / table[row]["IK"] for row in ROWS}


def _held_out_card(held: dict | None, method: str) -> dict | None:
    """What Ours' card shows of the held-out styles (the table, as the card's other rows: method and IK)."""
    if held is None or method != "Ours":
        return None
    table = {row: {"method": v["Ours"], "IK": v["IK"]} for row, v in held["table"].items()}
    return {"styles": held["styles"], "clips": held["clips"], "seconds": held["seconds"], "table": table}


def _held_out_rows(held: dict) -> list[tuple[str, float | str, str]]:
    styles = ", ".join(held["styles"])
    rows = [
        (f"held-out styles ({styles}) {row}: {m}", round(v, 2), "Mahalanobis")
        for row, vals in held["table"].items()
        for m, v in vals.items()
    ]
    for label, key in (("Ours", "synchrony_ours"), ("Ours, networks only", "synchrony_ours_networks_only")):
        rows += [
            (
                f"held-out styles: synchrony {side} foot -> front paw ({label}): precision / recall",
                f"{s['precision']:.2f} / {s['recall']:.2f}",
                "within 100 ms",
            )
            for side, s in held[key].items()
        ]
    return rows


def _held_out_checks(held: dict, test_ratios: dict, test_walk_ratios: dict | None) -> dict[str, bool]:
    sync = held["synchrony_ours"]
    left, right = sync["left"], sync["right"]
    checks = {
        f"held-out styles {row}: Ours / IK <= 1.1 x the test clips'": held["ratios_ours_over_ik"][row]
        <= 1.1 * test_ratios[row]
        for row in ROWS
    }
    if held["walks_ratios_ours_over_ik"] and test_walk_ratios:
        checks.update(
            {
                f"held-out styles' walks {row}: Ours / IK <= 1.1 x the test walks'": held["walks_ratios_ours_over_ik"][
                    row
                ]
                <= 1.1 * test_walk_ratios[row]
                for row in ROWS
            }
        )
    checks["held-out styles: synchrony >= 0.9 (precision and recall, both feet)"] = all(
        min(s["precision"], s["recall"]) >= 0.9 for s in sync.values()
    )
    checks["held-out styles: left and right synchrony within 0.05"] = all(
        abs(left[k] - right[k]) <= 0.05 for k in ("precision", "recall")
    )
    return checks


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
