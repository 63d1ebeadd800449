"""Retargeting speed onto the quadrupeds (Imitation from Videos eqs. 24-25), frames per second on one thread.

Retargets the dog-mocap clips held out of lifting's training (each clip's first 20 s at 60 fps, warm-started frame
to frame) onto each robot; prints the machine, the command, and as medians over --repeats runs: frames per second,
Gauss-Newton iterations per frame and the share of frames not converged; then the MuJoCo smoke test's replay speed
on AlienGo (simulated seconds per wall second, 500 Hz).

    python benchmarks/bench_quadruped_retarget.py [--repeats 3] [--robots aliengo a1 go1]

Goal (issue 18): more than 500 frames/s warm-started on one core.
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

from eval.physics import replay  # noqa: E402
from hub.paths import shared_data_dir  # noqa: E402
from hub.robots.quadruped_retarget import read_dog_file, retargeter  # noqa: E402
from model_zoo.lifting.configuration import LiftingConfig  # noqa: E402

FRAMES = 1200


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--robots", nargs="+", default=["aliengo", "a1", "go1"])
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}"
    )
    print(f"command: python {' '.join(sys.argv)}")
    bvh = shared_data_dir() / "quadruped/ai4animation_mann_dog_bvh"
    dogs = [read_dog_file(bvh / f"{c}.bvh.gz").slice(0, FRAMES) for c in LiftingConfig().test_clips]
    frames = sum(d.num_frames for d in dogs)
    print(f"clips: {len(dogs)} ({', '.join(LiftingConfig().test_clips)}), frames at 60 fps: {frames}")
    with threadpool_limits(1):
        for robot in args.robots:
            tool = retargeter(robot)
            rates, iterations, failed = [], [], []
            for _ in range(args.repeats):
                start = time.perf_counter()
                results = [tool.retarget(d) for d in dogs]
                rates.append(frames / (time.perf_counter() - start))
                iterations.append(float(np.median(np.concatenate([r.iterations for r in results]))))
                failed.append(float(np.mean(np.concatenate([~r.converged for r in results]))))
            print(
                f"{robot}: {statistics.median(rates):.0f} frames/s (runs {', '.join(f'{r:.0f}' for r in rates)}); "
                f"iterations per frame median {statistics.median(iterations):.0f}; "
                f"not converged {100 * statistics.median(failed):.2f} %"
            )
        tool = retargeter("aliengo")
        motion = tool.retarget(dogs[0]).motion
        start = time.perf_counter()
        replay(tool.robot, motion)
        wall = time.perf_counter() - start
        print(
            f"MuJoCo smoke test (aliengo, {dogs[0].num_frames / 60:.1f} s): {dogs[0].num_frames / 60 / wall:.1f} x real time"
        )


if __name__ == "__main__":
    main()
