"""Batch work beyond one process: the serial in-process path against a local Ray, side by side in one run.

    python benchmarks/bench_scale.py [--home STORE] [--files 200] [--episodes 60] [--workers 2]

Needs a store with ``motionhub/dog-mocap`` and ``motionhub/lifting-stgnet`` (``motionhub datasets build dog-mocap``,
``motionhub models train lifting``) and ``../shared/data/human``.

1. Lifting: ``--files`` DeepLabCut CSVs made from the budget preset's held-out dog-mocap clips seen by held-out
   cameras (``held_out_views``, 10 s segments at 60 fps, many camera seeds), each cut to a length drawn uniformly in
   5-10 s (seed 0) and corrupted by the detector noise model; tracked, lifted and retargeted onto AlienGo
   (``hub.batch.run_batch`` with ``LiftWorker``, as ``motionhub lift DIR --out-dir OUT --robot aliengo``) in this
   process, then on a local Ray with ``--workers`` actors. Ray's start (``ray.init``) is timed apart from the batch;
   the two output folders are compared byte for byte.
2. An ``icub-retargets``-style build: ``--episodes`` / 2 walking clips (each also mirrored) of Bandai Namco and CMU
   131, ``build_dataset`` serial and with the Ray runner; the two datasets compared file by file (the card but for
   its build-time line).
3. A projection to a cluster from these figures (assumptions printed with it).

Ray's overhead per file: (Ray's batch wall time x workers - the serial wall time) / files, i.e. the worker time a
file costs on Ray beyond its own work (actor start and checkpoint load included), plus the one-off start.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from eval.suites.lifting import write_dlc_csv  # noqa: E402
from hub.batch import run_batch  # noqa: E402
from hub.constants import DATASET_REPO_IDS  # noqa: E402
from hub.datasets.build import build_dataset  # noqa: E402
from hub.datasets.icub_retargets import icub_retargets_spec, walking_clips  # noqa: E402
from hub.distributed import Runner, ordered_map, ray_connection  # noqa: E402
from hub.paths import shared_data_dir  # noqa: E402
from hub.store import HubStore  # noqa: E402
from model_zoo.lifting.batch import LiftOptions, lift_jobs, lift_worker  # noqa: E402
from model_zoo.lifting.configuration import preset  # noqa: E402
from model_zoo.lifting.data import held_out_views, load_clips, split  # noqa: E402
from model_zoo.lifting.detections import corrupt  # noqa: E402
from model_zoo.lifting.keypoints import video_dog  # noqa: E402

FPS = 60
SEGMENT_S = 10.0


def keypoint_files(store: HubStore, folder: Path, count: int) -> float:
    """``count`` projected held-out views of 5-10 s as DeepLabCut CSVs in ``folder``; their total seconds."""
    cfg = preset("budget")
    _, test = split(load_clips(store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])), cfg)
    rng, names, pairs = np.random.default_rng(0), video_dog().names, video_dog().mirror_pairs
    views, seed = [], 0
    while len(views) < count:
        views += [v for v in held_out_views(test, cfg, seed, segment=int(SEGMENT_S * FPS)) if len(v.pixels) >= 5 * FPS]
        seed += 1
    seconds = 0.0
    for k, view in enumerate(views[:count]):
        frames = int(rng.uniform(5, 10) * FPS)
        noisy = corrupt(view.pixels[:frames], pairs, rng)
        write_dlc_csv(noisy.xy, noisy.confidence, names, folder / f"view_{k:04d}.csv")
        seconds += len(noisy.xy) / FPS
    return seconds


def folder_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.name != "summary.json"}


def dataset_files(root: Path) -> dict[str, bytes]:
    files = {}
    for p in sorted(root.rglob("*")):
        if p.is_file():
            raw = p.read_bytes()
            if p.name == "README.md":
                raw = b"\n".join(line for line in raw.splitlines() if not line.startswith(b"- Build time:"))
            files[str(p.relative_to(root))] = raw
    return files


def bench_lifting(store: HubStore, work: Path, files: int, workers: int) -> dict:
    inputs = work / "keypoints"
    inputs.mkdir()
    seconds = keypoint_files(store, inputs, files)
    print(f"lifting: {files} files, {seconds / files:.1f} s of video each on average ({seconds / 60:.1f} min in all)")
    options = LiftOptions((1920.0, 1080.0), FPS, None, "aliengo")
    make = lift_worker(store.root, "motionhub/lifting-stgnet", options)
    t = time.perf_counter()
    serial = run_batch(lift_jobs(inputs, work / "serial"), make)
    serial_s = time.perf_counter() - t
    runner = Runner("local", workers)
    t = time.perf_counter()
    with ray_connection(runner):
        start_s = time.perf_counter() - t
        t = time.perf_counter()
        on_ray = run_batch(lift_jobs(inputs, work / "ray"), make, runner)
        ray_s = time.perf_counter() - t
    same = folder_bytes(work / "serial") == folder_bytes(work / "ray")
    assert not serial.failed and not on_ray.failed, (serial.failed, on_ray.failed)
    overhead_ms = (ray_s * workers - serial_s) / files * 1000
    print(f"  serial, in this process: {serial_s:6.1f} s  ({serial_s / files * 1000:.0f} ms a file)")
    print(
        f"  local Ray, {workers} workers:   {ray_s:6.1f} s  + {start_s:.1f} s to start Ray  "
        f"({serial_s / ray_s:.2f}x; {serial_s / (ray_s + start_s):.2f}x with the start)"
    )
    print(f"  Ray's overhead: {overhead_ms:.0f} ms a file of worker time; checkpoint loads: {len(on_ray.workers)}")
    print(f"  outputs identical byte for byte: {same} ({len(on_ray.written)} files)")
    return {"per_file_s": serial_s / files, "overhead_s": overhead_ms / 1000, "start_s": start_s, "seconds": seconds}


def bench_build(human: Path, work: Path, episodes: int, workers: int) -> None:
    clips = [c.id for c in walking_clips(human) if c.source in ("bandai-namco", "cmu-131")][: episodes // 2]
    timings, roots, fanned = {}, {}, {}
    for name, runner in (("serial", Runner()), ("ray", Runner("local", workers))):
        store = HubStore(work / f"store-{name}")
        t = time.perf_counter()
        spec = icub_retargets_spec(human, clips=clips)
        roots[name] = build_dataset(spec, store, runner=runner)
        timings[name] = time.perf_counter() - t
        frames = sum(e["frames"] for e in spec.episode_info)
        t = time.perf_counter()
        list(ordered_map(spec.make_episodes, spec.units, runner))
        fanned[name] = time.perf_counter() - t
    same = dataset_files(roots["serial"]) == dataset_files(roots["ray"])
    print(f"icub-retargets build: {len(clips)} clips, {len(spec.episode_info)} episodes, {frames} frames")
    print(
        f"  serial, in this process: {timings['serial']:6.1f} s   the clips' retargeting alone: {fanned['serial']:5.1f} s"
    )
    print(
        f"  local Ray, {workers} workers:   {timings['ray']:6.1f} s   the clips' retargeting alone: {fanned['ray']:5.1f} s"
        f"  ({timings['serial'] / timings['ray']:.2f}x and {fanned['serial'] / fanned['ray']:.2f}x, Ray's start "
        "included in both)"
    )
    print(
        f"  the rest (the LeRobot writer, validation, the card: serial by design) {timings['serial'] - fanned['serial']:.1f} s"
    )
    print(f"  datasets identical file by file (the card but for its build time): {same}")


def projection(lifting: dict, videos: int, cores: int) -> None:
    per_file = lifting["per_file_s"] + lifting["overhead_s"]
    wall = lifting["start_s"] + videos * per_file / cores
    print(
        f"projection: {videos:,} videos on {cores} cores: {videos} x ({lifting['per_file_s'] * 1000:.0f} + "
        f"{lifting['overhead_s'] * 1000:.0f} ms) / {cores} + {lifting['start_s']:.0f} s = {wall / 60:.1f} min "
        f"(one process: {videos * lifting['per_file_s'] / 3600:.1f} h)"
    )
    print(
        "  assumptions: one worker per core, each as fast as a core of this machine; videos as long as these "
        f"({lifting['seconds'] / lifting['files']:.1f} s); inputs and outputs on a shared file system that is not the "
        "bottleneck; the per-file overhead measured here on one node (a cluster adds network hops per file)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--home", type=Path, help="hub store with dog-mocap and lifting-stgnet")
    parser.add_argument("--files", type=int, default=200)
    parser.add_argument("--episodes", type=int, default=60)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    import logging

    logging.getLogger("lerobot.utils.import_utils").setLevel(logging.ERROR)  # torchcodec (video) is irrelevant here
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"command: python {' '.join(sys.argv)}")
    store, human = HubStore(args.home), (shared_data_dir() or Path("../shared/data")) / "human"
    with tempfile.TemporaryDirectory(prefix="mh-scale-") as tmp:
        work = Path(tmp)
        lifting = {**bench_lifting(store, work, args.files, args.workers), "files": args.files}
        bench_build(human, work, args.episodes, args.workers)
    projection(lifting, 10_000, 64)


if __name__ == "__main__":
    main()
