"""Full builds of the datasets from ../shared/data, timed, into a temporary hub store.

    python benchmarks/bench_dataset_build.py [--datasets dog-mocap human-vr-tracks icub-retargets] [--writers fast plain]

Prints per build: episodes, frames, wall time, frames/s, and whether ``validate`` passes.
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from hub.datasets import dataset_spec  # noqa: E402
from hub.datasets.build import build_dataset  # noqa: E402
from hub.datasets.validate import validate_dataset  # noqa: E402
from hub.store import HubStore  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--datasets", nargs="+", default=["dog-mocap", "human-vr-tracks", "icub-retargets"])
    parser.add_argument("--writers", nargs="+", default=["fast"], choices=["fast", "plain"])
    args = parser.parse_args()
    logging.getLogger("lerobot.utils.import_utils").setLevel(logging.ERROR)  # torchcodec (video) is irrelevant here
    import datasets

    datasets.disable_progress_bars()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"command: python {' '.join(sys.argv)}")
    with tempfile.TemporaryDirectory(prefix="mh-build-") as home:
        for name in args.datasets:
            for writer in args.writers:
                start = time.perf_counter()
                spec = dataset_spec(name)
                root = build_dataset(spec, HubStore(Path(home) / writer), mode=writer)
                seconds = time.perf_counter() - start
                frames = sum(e["frames"] for e in spec.episode_info)
                ok = validate_dataset(root).ok
                print(
                    f"{name:16s} writer={writer:5s} episodes={len(spec.episode_info):4d} frames={frames:7d} "
                    f"time={seconds:6.1f} s ({frames / seconds:,.0f} frames/s, features + write + validate) validate={'OK' if ok else 'FAILED'}"
                )


if __name__ == "__main__":
    main()
