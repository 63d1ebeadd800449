"""Parse every MANN dog BVH clip and run forward kinematics over all of them.

Prints the machine, the command and, as medians over --repeats runs: parse time for all clips,
frames parsed per second, and FK joint-frames per second (numpy, float64; 27 points per frame).

    python benchmarks/bench_motion_core.py [--source ../shared/data/quadruped/ai4animation_mann_dog_bvh] [--repeats 3]

Goal (issue 2): all dog clips parsed in under 10 s, FK above 1M joint-frames/s on the CPU.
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

from hub.formats import read_bvh  # noqa: E402
from hub.kinematics import forward_kinematics  # noqa: E402
from hub.paths import shared_data_dir  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    default = (shared_data_dir() or Path("../shared/data")) / "quadruped/ai4animation_mann_dog_bvh"
    parser.add_argument("--source", type=Path, default=default, help="folder of *.bvh.gz clips")
    parser.add_argument("--repeats", type=int, default=3, help="runs to take the median of")
    args = parser.parse_args()
    files = sorted(args.source.glob("*.bvh*"))
    if not files:
        sys.exit(f"no BVH files in {args.source}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}"
    )
    print(f"command: python {' '.join(sys.argv)}")
    parse_s, fk_s = [], []
    for _ in range(args.repeats):
        t = time.perf_counter()
        motions = [read_bvh(f) for f in files]
        parse_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        for m in motions:
            forward_kinematics(m.skeleton, m.rotations, m.root_positions)
        fk_s.append(time.perf_counter() - t)
    frames = sum(m.num_frames for m in motions)
    joint_frames = sum(m.num_frames * m.skeleton.num_joints for m in motions)
    p, f = statistics.median(parse_s), statistics.median(fk_s)
    print(f"clips: {len(files)}, frames: {frames}, joint-frames: {joint_frames}")
    print(f"parse: {p:.2f} s for all clips ({frames / p:,.0f} frames/s)   [goal < 10 s]")
    print(
        f"fk:    {f:.3f} s ({frames / f:,.0f} frames/s, {joint_frames / f:,.0f} joint-frames/s)   [goal > 1,000,000 joint-frames/s]"
    )


if __name__ == "__main__":
    main()
