"""Writing the dog mocap dataset: lerobot's plain add_frame loop against motionhub's fast path.

Both write with lerobot 0.6.1 itself (see ``hub/datasets/lerobot_io.py``). The episodes
(features already computed) are written twice in the same run, then the two datasets are
compared: identical data tables, both load with ``LeRobotDataset`` and pass ``validate``.

    python benchmarks/bench_dataset_write.py [--clips 8] [--repeats 3]

Goal (issue 3): the fast path at least 3x the plain loop's frames/s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

from hub.datasets.dog_mocap import dog_mocap_spec, read_clips_csv  # noqa: E402
from hub.datasets.lerobot_io import write_episodes  # noqa: E402
from hub.datasets.validate import validate_dataset  # noqa: E402
from hub.paths import shared_data_dir  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--source",
        type=Path,
        default=(shared_data_dir() or Path("../shared/data")) / "quadruped/ai4animation_mann_dog_bvh",
    )
    parser.add_argument("--clips", type=int, default=8, help="how many clips (each also mirrored)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    import logging

    import datasets

    logging.getLogger("lerobot.utils.import_utils").setLevel(logging.ERROR)  # torchcodec (video) is irrelevant here

    datasets.disable_progress_bars()  # the plain path's per-row map would print a bar per episode
    clips = [r["clip"] for r in read_clips_csv(args.source)][: args.clips]
    spec = dog_mocap_spec(args.source, clips=clips)
    make = spec.make_episodes()
    episodes = [episode for unit in spec.units for _, episode in make(unit)]
    frames = sum(e.length for e in episodes)
    width = sum(ft["shape"][0] for ft in spec.features.values())
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"command: python {' '.join(sys.argv)}")
    print(f"episodes: {len(episodes)}, frames: {frames}, values per frame: {width}")
    work = Path(tempfile.mkdtemp(prefix="mh-bench-"))
    rates: dict[str, list[float]] = {"plain": [], "fast": []}
    try:
        for r in range(args.repeats):
            for mode in ("plain", "fast"):
                root = work / f"{mode}-{r}"
                t = time.perf_counter()
                write_episodes(
                    root, spec.repo_id, spec.fps, spec.features, iter(episodes), robot_type=spec.robot_type, mode=mode
                )
                rates[mode].append(frames / (time.perf_counter() - t))
        plain, fast = statistics.median(rates["plain"]), statistics.median(rates["fast"])
        print(f"plain add_frame/save_episode: {plain:,.0f} frames/s (median of {args.repeats})")
        print(f"fast save_episode(episode_data): {fast:,.0f} frames/s (median of {args.repeats})")
        print(f"speed-up: {fast / plain:.2f}x   [goal >= 3x]")
        a, b = (
            pq.read_table(p)
            for p in (work / "plain-0/data/chunk-000/file-000.parquet", work / "fast-0/data/chunk-000/file-000.parquet")
        )
        features_a, features_b = (json.loads(t.schema.metadata[b"huggingface"])["info"]["features"] for t in (a, b))
        print(
            f"data tables identical: {a.equals(b)}; arrow schemas identical: {a.schema.equals(b.schema)}; "
            f"HF features metadata identical: {features_a == features_b} (the plain path adds a datasets fingerprint)"
        )
        stats = [json.loads((work / f"{m}-0/meta/stats.json").read_text()) for m in ("plain", "fast")]
        worst = max(
            float(np.abs(np.asarray(stats[0][k][s], float) - np.asarray(stats[1][k][s], float)).max())
            for k in stats[0]
            for s in stats[0][k]
        )
        print(f"meta/stats.json: largest difference between the two {worst:.3g}")
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        for mode in ("plain", "fast"):
            spec.skeleton.to_json(work / f"{mode}-0/meta/skeleton.json")
            (work / f"{mode}-0/meta/motionhub.json").write_text(json.dumps({"kind": spec.kind, "name": spec.name}))
            ds = LeRobotDataset(spec.repo_id, root=work / f"{mode}-0")
            ok = validate_dataset(work / f"{mode}-0").ok
            print(
                f"{mode}: LeRobotDataset loads {len(ds)} frames, {ds.num_episodes} episodes; validate {'OK' if ok else 'FAILED'}"
            )
    finally:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
