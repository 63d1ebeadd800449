"""``motionhub demo``: the main job for a newcomer.

1. Builds each dataset that is missing from the hub store ($MOTIONHUB_HOME): from ../shared/data
   where present, otherwise from the procedural demo motions (and says so); validates it and
   prints its summary and how to load it with lerobot.
2. Shows the motion core: reads a clip (real or procedural), converts it to BVH and positions
   CSV under --out and reads the BVH back to check the round trip.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from api.cli.motion import summarize
from hub.constants import DATASET_REPO_IDS
from hub.datasets import DATASETS, dataset_spec
from hub.datasets.build import build_dataset
from hub.datasets.validate import validate_dataset
from hub.demo import DEMO_DOG_CLIPS, DEMO_HUMAN_CLIPS, demo_dog, demo_human
from hub.formats import read_bvh, write_bvh, write_positions_csv
from hub.paths import shared_data_dir
from hub.store import HubStore

log = logging.getLogger("motionhub.demo")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the newcomer demo", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="folder for the converted files (default out/demo)")
    p.add_argument("--home", type=Path, help="hub store folder (default: $MOTIONHUB_HOME or ~/.cache/motionhub)")
    p.set_defaults(handler=run_demo)


def _clips() -> list[tuple[str, object]]:
    data = shared_data_dir()
    dog = None if data is None else data / "quadruped/ai4animation_mann_dog_bvh/D1_007_KAN01_001.bvh.gz"
    if dog is not None and dog.exists():
        log.info("motion core: using real data from %s", data)
        return [("dog_walk_D1_007", read_bvh(dog)), ("human_walk_bandai", read_bvh(data / "human/bandai_namco/dataset-1/dataset-1_walk_normal_001.bvh"))]
    log.info("motion core: ../shared/data not found: using the procedural demo motions (not captured motion)")
    return [(f"demo_dog_{c}", demo_dog(c)) for c in DEMO_DOG_CLIPS] + [(f"demo_human_{c}", demo_human(c)) for c in DEMO_HUMAN_CLIPS]


def _datasets(store: HubStore) -> None:
    for name in DATASETS:
        repo_id = DATASET_REPO_IDS[name]
        root = store.dataset_dir(repo_id)
        if (root / "meta" / "info.json").exists():
            log.info("%s: already in %s (rebuild with: motionhub datasets build %s)", repo_id, store.root, name)
        else:
            log.info("%s: building (about a minute from the real data)", repo_id)
            root = build_dataset(dataset_spec(name), store)
        report = validate_dataset(root)
        log.info("%s: %s, validate %s", repo_id, root, "OK" if report.ok else "FAILED\n" + report.text())
        log.info('  load it: LeRobotDataset("%s", root="%s")', repo_id, root)


def run_demo(args: argparse.Namespace) -> int:
    store = HubStore(args.home)
    _datasets(store)
    for name, motion in _clips():
        s = summarize(motion)
        log.info("%s: %d frames at %s fps, %d joints + %d end sites, %s", name, s["frames"], s["fps"], s["joints"], s["end_sites"], s["units"])
        bvh, csv = args.out / f"{name}.bvh", args.out / f"{name}.positions.csv"
        write_bvh(motion, bvh)
        write_positions_csv(motion, csv)
        err = np.abs(read_bvh(bvh, units="cm").positions() - motion.positions()).max()
        log.info("  wrote %s and %s; BVH round trip max error %.2e m", bvh, csv, err)
    log.info("datasets in %s: %s", store.root, ", ".join(store.list_datasets()))
    return 0
