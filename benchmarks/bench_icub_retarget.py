"""Retargeting speed onto iCub: WBGR inverse kinematics + the feasible base, frames per second.

Retargets a fixed set of real walking clips (already on the canonical human at 50 Hz, so the
figure is the retargeting alone) in one process, one thread; prints the machine, the command, the
frames, and as medians over --repeats runs: frames per second, IK iterations per frame, and the
share of frames where the IK had not converged.

    python benchmarks/bench_icub_retarget.py [--source ../shared/data/human] [--repeats 3]

Goal (issue 4): at least 200 frames/s on the 2-core development machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from threadpoolctl import threadpool_limits  # noqa: E402

from hub.datasets.icub_retargets import canonical_walk, walking_clips  # noqa: E402
from hub.paths import shared_data_dir  # noqa: E402
from hub.robots.icub import ICub, adherent_urdf  # noqa: E402
from hub.robots.icub_retarget import WBGR  # noqa: E402

CLIPS = [
    "bandai_namco/dataset-2/dataset-2_walk_normal_001",
    "bandai_namco/dataset-2/dataset-2_walk-turn-left_normal_001",
    "bandai_namco/dataset-1/dataset-1_walk-back_normal_001",
    "cmu_subject131/131_01",
    "deepmimic/humanoid3d_walk",
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--source", type=Path, default=(shared_data_dir() or Path("../shared/data")) / "human")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}"
    )
    print(f"command: python {' '.join(sys.argv)}")
    humans = [canonical_walk(c.load(), c.mapping) for c in walking_clips(args.source, CLIPS)]
    frames = sum(h.num_frames for h in humans)
    wbgr = WBGR(ICub(adherent_urdf()))
    rates, iterations, failed = [], [], []
    with threadpool_limits(1):
        for _ in range(args.repeats):
            start = time.perf_counter()
            results = [wbgr.retarget(h) for h in humans]
            rates.append(frames / (time.perf_counter() - start))
            iterations.append(float(np.median(np.concatenate([r.iterations for r in results]))))
            failed.append(float(np.mean(np.concatenate([~r.converged for r in results]))))
    print(f"clips: {len(humans)}, frames at 50 Hz: {frames}")
    print(
        f"retargeting: {statistics.median(rates):.0f} frames/s (median of {args.repeats}; runs {', '.join(f'{r:.0f}' for r in rates)})"
    )
    print(
        f"IK iterations per frame: median {statistics.median(iterations):.0f}; frames not converged: {100 * statistics.median(failed):.2f} %"
    )


if __name__ == "__main__":
    main()
