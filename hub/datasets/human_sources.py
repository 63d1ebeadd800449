"""The human source clips of ``../shared/data/human``, their sources and licences (``SOURCES.md``).

Shared by every dataset built from human motion (``human-vr-tracks``, ``icub-retargets``): each clip
has an id (its path under the source folder, no extension), a source key, a task and a loader.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from hub.datasets.spec import Source
from hub.formats import read_asf_amc, read_bvh, read_deepmimic, read_h36m_expmap, read_vr_csv
from hub.formats.vr_csv import VrTracks
from hub.motion import Motion

__all__ = ["Clip", "SOURCES", "source_clips", "ponton_clips", "BANDAI_FOLDERS"]

CMU_TERMS = (
    "CMU Graphics Lab Motion Capture Database terms: free to use and include in products; the data may not be resold"
)
CMU_CITE = "The data used in this project was obtained from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."
SOURCES: dict[str, Source] = {
    s.key: s
    for s in (
        Source(
            "bandai-namco",
            "Bandai-Namco-Research-Motiondataset 1 and 2 (BandaiNamcoResearchInc @ 74ead3b)",
            "CC BY-NC 4.0",
            "Kobayashi et al. Motion Capture Dataset for Practical Use of AI-based Motion Editing and Stylization. arXiv:2306.08861, 2023.",
        ),
        Source("cmu-131", "CMU mocap subject 131, cgspeed BVH (via yuki-koyama/bvh11 @ c907217)", CMU_TERMS, CMU_CITE),
        Source(
            "cmu-14",
            "CMU mocap subject 14 trial 30, original ASF/AMC (via szhou0202/cpsc478_Final_Proj @ 8e6ad1d)",
            CMU_TERMS,
            CMU_CITE,
        ),
        Source(
            "h36m",
            "Human3.6M, exponential-map release (via limaosen0/DMGNN @ 67048dd)",
            "Human3.6M research licence: research use only, no redistribution. NEVER publish a dataset or model containing it.",
            "Ionescu, Papava, Olaru, Sminchisescu. Human3.6M: Large Scale Datasets and Predictive Methods for 3D Human Sensing in Natural Environments. TPAMI 36(7), 2014.",
            publishable=False,
        ),
        Source(
            "reactidle",
            "ReActIdle genuine idle clips (Enekoassets/ReActIdle @ 90b0ac7)",
            "MIT",
            "Atxa Landa, Lazkano, Rodriguez, Rodriguez-Moreno, Irigoien. Evaluating Idle Animation Believability: a User Perspective. arXiv:2509.05023, 2025.",
        ),
        Source(
            "deepmimic",
            "DeepMimic reference motions (xbpeng/DeepMimic @ 1f915c5)",
            "MIT",
            "Peng, Abbeel, Levine, van de Panne. DeepMimic: Example-Guided Deep Reinforcement Learning of Physics-Based Character Skills. ACM TOG 37(4), 2018.",
        ),
        Source(
            "deepmimic-sie",
            "DeepMimic SIE clips (xbpeng/DeepMimic data/motions/sie)",
            "CC BY-NC 4.0 (c) 2021 Sony Interactive Entertainment",
            "Peng et al., DeepMimic, ACM TOG 37(4), 2018; clips (c) 2021 Sony Interactive Entertainment.",
        ),
        Source(
            "deepmimic-amass",
            "DeepMimic amass_* clips (xbpeng/DeepMimic data/motions/amass)",
            "not stated; retargeted from AMASS, whose licence restricts redistribution: not for publication",
            "Peng et al., DeepMimic, ACM TOG 37(4), 2018; Mahmood et al., AMASS, ICCV 2019.",
            publishable=False,
        ),
        Source(
            "kinematic-maze",
            "XR motion samples of the Kinematic Maze (cschell/kinematic-maze @ edefb66)",
            "CC BY-NC-SA 4.0 (collection); each excerpt also carries its source dataset's terms",
            "Schell, Nair, Schach, Foschum, Roth, Latoschik. Navigating the Kinematic Maze: Analyzing, Standardizing and Unifying XR Motion Datasets. IEEE VR 2024 workshops.",
        ),
        Source(
            "ponton",
            "J. L. Ponton's VR-locomotion takes (UPC-ViRVIG/AvatarGoVR @ a615f77; ReiyaItatani/MotionMatchingWithCollisionAvoidance @ 1dfa60e)",
            "CC BY-NC-SA 4.0 (share-alike: what is built from it carries this licence)",
            "Ponton, Yun, Andujar, Pelechano. Combining Motion Matching and Orientation Prediction to Animate Avatars for Consumer-Grade VR Devices. Computer Graphics Forum 41(8), 2022 (SCA).",
        ),
        Source("demo", "motionhub procedural demo motions (not captured motion)", "CC0-1.0", "motionhub hub/demo.py"),
    )
}

CMU_131_TASKS = {"131_01": "start-walk-stop", "131_02": "start-walk-stop", "131_03": "start-hop-stop"}
DEEPMIMIC_TASKS = {
    "humanoid3d_walk": "walk",
    "humanoid3d_jog": "jog",
    "humanoid3d_run": "run",
    "amass_humanoid3d_ready_to_walk_mirror": "idle-to-walk",
    "amass_humanoid3d_walk_to_ready_mirror": "walk-to-idle",
    "sie_humanoid3d_run_left00": "run-turn-left",
    "sie_humanoid3d_run_right00": "run-turn-right",
}
VR_TASKS = {
    "who_is_alyx": "vr-half-life-alyx",
    "liebers_labstudy21_bowling": "vr-bowling",
    "rmiller_ball22": "vr-ball-throw",
    "moore_cross_domain23": "vr-assembly",
    "boxrr_beatsaber23": "vr-beat-saber",
    "vr_net": "vr-gameplay",
    "liebers_beatsaber23": "vr-beat-saber",
}


class Clip:
    """One source clip: an id (path under the source folder, no extension), its source, task and loader."""

    def __init__(
        self, clip_id: str, source: str, task: str, load: Callable[[], Motion | VrTracks], mapping: str | None, **info
    ) -> None:
        self.id, self.source, self.task, self.load, self.mapping, self.info = clip_id, source, task, load, mapping, info


def _stem(path: Path) -> str:
    name = path.name
    for ext in (".gz", ".bvh", ".txt", ".csv", ".amc"):
        name = name.removesuffix(ext)
    return name


def _bandai_clips(root: Path, folders: tuple[str, ...]) -> list[Clip]:
    def labels(n: int, kind: str) -> list[str]:  # cfg/dataset-2_content_label.txt: "dataset-2_walk" per line
        return [line.split("_", 1)[1] for line in (root / "cfg" / f"dataset-{n}_{kind}_label.txt").read_text().split()]

    contents, styles = ({n: labels(n, kind) for n in (1, 2)} for kind in ("content", "style"))
    clips = []
    for folder in folders:
        for path in sorted((root / folder).glob("*.bvh*")):
            n = 1 if folder.startswith("dataset-1") else 2
            label = json.loads(path.with_name(_stem(path) + ".json").read_text())
            clips.append(
                Clip(
                    f"bandai_namco/{folder}/{_stem(path)}",
                    "bandai-namco",
                    contents[n][label["content"]],
                    lambda p=path: read_bvh(p),
                    "bandai",
                    style=styles[n][label["style"]],
                    file=str(path),
                )
            )
    return clips


BANDAI_FOLDERS = ("dataset-1", "dataset-2", "dataset-2-takes")


def source_clips(source: Path, bandai_folders: tuple[str, ...] = BANDAI_FOLDERS) -> list[Clip]:
    """Every clip of the human folder ``source``, in a fixed order; Bandai Namco's from ``bandai_folders``
    (``dataset-1-takes``, 39 backward and oblique takes, is used by icub-retargets alone: human-vr-tracks, Dog Code's
    D^H, stays as it was trained)."""
    clips: list[Clip] = []
    if (source / "bandai_namco").is_dir():
        clips += _bandai_clips(source / "bandai_namco", bandai_folders)
    for path in sorted((source / "cmu_subject131").glob("*.bvh")):
        clips.append(
            Clip(
                f"cmu_subject131/{path.stem}",
                "cmu-131",
                CMU_131_TASKS.get(path.stem, "walk"),
                lambda p=path: read_bvh(p),
                "cmu-bvh",
                file=str(path),
            )
        )
    for amc in sorted((source / "cmu_subject14").glob("*.amc")):
        clips.append(
            Clip(
                f"cmu_subject14/{amc.stem}",
                "cmu-14",
                "sit",
                lambda a=amc: read_asf_amc(a.with_name("14.asf"), a),
                "cmu-asf",
                file=str(amc),
            )
        )
    for path in sorted((source / "h36m_expmap").glob("S*/*.txt")):
        task = "sit-on-floor" if path.stem.startswith("sittingdown") else "sit"
        clips.append(
            Clip(
                f"h36m_expmap/{path.parent.name}/{path.stem}",
                "h36m",
                task,
                lambda p=path: read_h36m_expmap(p),
                "h36m",
                file=str(path),
            )
        )
    for path in sorted((source / "reactidle").glob("*.bvh")):
        clips.append(
            Clip(
                f"reactidle/{path.stem}",
                "reactidle",
                "idle",
                lambda p=path: read_bvh(p, root_offset="add"),
                "reactidle",
                file=str(path),
            )
        )
    for path in sorted((source / "deepmimic" / "motions").glob("*.txt")):
        if path.stem not in DEEPMIMIC_TASKS:
            continue
        key = (
            "deepmimic-sie"
            if path.stem.startswith("sie_")
            else "deepmimic-amass"
            if path.stem.startswith("amass_")
            else "deepmimic"
        )
        clips.append(
            Clip(
                f"deepmimic/{path.stem}",
                key,
                DEEPMIMIC_TASKS[path.stem],
                lambda p=path: read_deepmimic(p),
                "deepmimic",
                file=str(path),
            )
        )
    for path in sorted((source / "xr_motion_samples").glob("*.csv")):
        task = next((t for k, t in VR_TASKS.items() if path.name.startswith(k)), "vr")
        clips.append(
            Clip(
                f"xr_motion_samples/{path.stem}",
                "kinematic-maze",
                task,
                lambda p=path: read_vr_csv(p),
                None,
                file=str(path),
            )
        )
    return clips


PONTON_TASKS = {"locomotion_squat_vr_mid": "locomotion", "JL_mm_run": "run-stop"}


def ponton_clips(source: Path) -> list[Clip]:
    """Ponton's two VR-locomotion takes (``SOURCES.md`` section 11: side-steps, backward walking, starts and stops
    with bent knees; running with stops), used by icub-retargets alone (human-vr-tracks stays as Dog Code trained)."""
    return [
        Clip(f"ponton_xsens_vr/{stem}", "ponton", task, lambda p=path: read_bvh(p), "xsens", file=str(path))
        for stem, task in PONTON_TASKS.items()
        if (path := source / "ponton_xsens_vr" / f"{stem}.bvh.gz").is_file()
    ]
