"""Throughput of the evaluation metrics.

    python benchmarks/bench_eval.py [--repeats 5]

- GMM-Mahalanobis scoring of 60-dimensional poses with 10 full-covariance components: motionhub's
  one-GEMM float32 scorer against a direct numpy evaluation (per component, float64), same run.
  Goal: over 300k poses/s (the direct evaluation does about 150k/s on the 2-core machine).
- MPJPE over (T, J, 3) arrays. Goal: over 10M joint-frames/s.
- Writing a Rerun report (``eval.reports.write_report``) of one dog motion with two score plots, the shape of
  the report ``GET /v1/reports/{id}`` renders: seconds per report for 300 and 3,000 frames (median).
- The service's scoring reports (``Scorer.report``: rendered once, in a child process): the first report of a
  process (the child starts), the median of the next five, and the threads of this process before and after.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from eval.gmm import GMMConfig, PoseGMM, score_plot  # noqa: E402
from eval.metrics import mpjpe  # noqa: E402
from eval.registry import SuiteResult  # noqa: E402
from eval.reports import write_report  # noqa: E402
from hub.demo import dog_skeleton  # noqa: E402
from hub.input_checks import Limits  # noqa: E402


def _direct(gmm: PoseGMM, x: np.ndarray) -> np.ndarray:
    best = np.full(len(x), np.inf)
    for mu, chol in zip(gmm.means, gmm.precisions_cholesky):
        y = (x - mu) @ chol
        best = np.minimum(best, np.sqrt(np.einsum("nd,nd->n", y, y)))
    return best


def _rate(fn, n: int, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return n / statistics.median(times)


def _report_seconds(frames: int, repeats: int, folder: Path) -> float:
    """Median seconds of ``write_report`` for one dog skeleton of ``frames`` frames and two score series."""
    skeleton = dog_skeleton()
    positions = np.random.default_rng(1).normal(size=(frames, skeleton.num_joints, 3)) * 0.2 + [0, 0, 0.5]
    series = {f"metrics/{m}/dog": np.random.default_rng(2).random(frames) for m in ("gmm_half_pose", "gmm_full_pose")}
    result = SuiteResult(
        "score",
        {},
        [("gmm_half_pose", 1.0, "Mahalanobis")],
        [{"path": "world/dog", "label": "a dog", "skeleton": skeleton, "positions": positions, "fps": 60}],
        series,
        60,
        plots=[score_plot(f"metrics/{m}", m) for m in ("gmm_half_pose", "gmm_full_pose")],
    )
    times = []
    for k in range(repeats):
        t = time.perf_counter()
        write_report(result, folder / f"{frames}-{k}", command="bench")
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}"
    )
    print(f"command: python {' '.join(sys.argv)}")
    rng = np.random.default_rng(0)
    train = rng.normal(size=(20_000, 60)) @ rng.normal(size=(60, 60)) * 0.1
    gmm = PoseGMM.fit(
        train, GMMConfig(part="half", n_components=10, feature_names=[f"f{i}" for i in range(60)], max_iter=20)
    )
    x = rng.normal(size=(200_000, 60)) * 0.3
    fast, direct = gmm.score(x), _direct(gmm, x)
    print(f"GMM scores agree: max relative difference {np.max(np.abs(fast - direct) / direct):.1e}")
    print(
        f"GMM direct numpy (float64, per component): {_rate(lambda: _direct(gmm, x), len(x), args.repeats):,.0f} poses/s"
    )
    print(
        f"GMM motionhub (one float32 GEMM):          {_rate(lambda: gmm.score(x), len(x), args.repeats):,.0f} poses/s   [goal > 300,000]"
    )
    pred, target = rng.normal(size=(20_000, 27, 3)), rng.normal(size=(20_000, 27, 3))
    print(
        f"MPJPE: {_rate(lambda: mpjpe(pred, target), pred.shape[0] * pred.shape[1], args.repeats):,.0f} joint-frames/s   [goal > 10,000,000]"
    )
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        before = _threads()
        for frames in (300, 3000):
            print(
                f"Rerun report of one dog, {frames} frames: {_report_seconds(frames, args.repeats, Path(folder)):.3f} s"
            )
        print(f"threads of this process around those {2 * args.repeats} in-process reports: {before} -> {_threads()}")
        _scoring_reports(Path(folder) / "store")


def _scoring_reports(root: Path) -> None:
    from eval.scoring import Scorer
    from hub.datasets.pose_features import pose_vector
    from hub.demo import DEMO_DOG_CLIPS, demo_dog
    from hub.root_frame import to_root_centric
    from hub.store import HubStore

    scorer = Scorer(HubStore(root), limits=Limits(max_frames=10_000), max_reports=64).load()
    dog = demo_dog(DEMO_DOG_CLIPS[0])
    poses = pose_vector(dog, to_root_centric(dog))
    times, before = [], _threads()
    for report_id in [scorer.score("dog", poses, dog.fps, None)[0] for _ in range(6)]:
        t = time.perf_counter()
        scorer.report(report_id)
        times.append(time.perf_counter() - t)
    print(
        f"scoring report of {len(poses)} poses: first {times[0]:.2f} s (the rendering child starts), "
        f"then {statistics.median(times[1:]) * 1000:.0f} ms; threads of this process {before} before, {_threads()} after"
    )


def _threads() -> int:
    import re

    return int(re.search(r"Threads:\s+(\d+)", Path("/proc/self/status").read_text()).group(1))


if __name__ == "__main__":
    main()
