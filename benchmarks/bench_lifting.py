"""Video keypoints to 3D speed: 2D tracking frames/s, lifting frames/s per preset, a 60 s clip end to end.

    python benchmarks/bench_lifting.py [--home ~/.cache/motionhub]

Tracking: ``model_zoo.lifting.tracking.track`` on 20 joints, 1,800 frames (60 s at 30 fps) of a projected real dog
clip from the store's dog-mocap (the 16 video-dog points plus 4 more of the skeleton) corrupted by the detector
noise model, one thread, with and without the RTS smoother; median of 5. Lifting: the dilated model over a
3,600-frame window (model frames: 60 s at 60 fps, 120 s at the budget's 30) at batch 1 and over 8 clips at once,
untrained weights of each preset's architecture (speed does not depend on the weights), two threads; then the
store's ``motionhub/lifting-stgnet`` through ``lift_pixels`` on the 60 s clip at 30 fps, with and without the
mirrored-input average (``test_flip``). End to end: ``lift_keypoints`` (tracking + resampling to the model's rate +
the store's checkpoint + ground fit) on that 60 s clip at 30 fps.

Goals (issue 17): tracking > 5,000 frames/s for 20 joints on one core; budget STGNet > 20,000 frames/s in batch;
a 60 s clip at 30 fps tracked and lifted in under 1 s.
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
import torch  # noqa: E402

from hub.constants import DATASET_REPO_IDS  # noqa: E402
from hub.store import HubStore  # noqa: E402
from model_zoo.lifting.configuration import preset  # noqa: E402
from model_zoo.lifting.data import held_out_views, load_clips  # noqa: E402
from model_zoo.lifting.detections import corrupt  # noqa: E402
from model_zoo.lifting.inference import lift_pixels  # noqa: E402
from model_zoo.lifting.keypoints import video_dog  # noqa: E402
from model_zoo.lifting.modeling import Lifter  # noqa: E402
from model_zoo.lifting.pipeline import lift_keypoints  # noqa: E402
from model_zoo.lifting.tracking import TrackerConfig, track  # noqa: E402
from model_zoo.registry import load_checkpoint  # noqa: E402


def median_s(fn, n: int = 5) -> float:
    fn()
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--home", type=Path, help="hub store with motionhub/dog-mocap")
    args = parser.parse_args()
    store = HubStore(args.home)
    clips = load_clips(store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"]))
    longest = max(clips, key=lambda c: len(c.points))
    view = held_out_views([longest], preset("budget", test_cameras=1))[0]
    seg = np.concatenate(
        [held_out_views([longest], preset("budget", test_cameras=1), seed=s)[0].pixels for s in range(12)]
    )
    pixels30 = seg[::2][:1800]  # 60 s at 30 fps
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, torch {torch.__version__}; clip {longest.clip}")

    rng = np.random.default_rng(0)
    twenty = np.concatenate([pixels30, pixels30[:, :4] + 15.0], axis=1)
    pairs = video_dog().mirror_pairs + ((16, 17), (18, 19))
    noisy = corrupt(twenty, pairs, rng)
    torch.set_num_threads(1)
    for smooth in (False, True):
        cfg = TrackerConfig(smooth=smooth)
        s = median_s(lambda: track(noisy.xy, noisy.confidence, 30, cfg))
        print(
            f"tracking 20 joints, {len(twenty)} frames, smoother {'on ' if smooth else 'off'}: {len(twenty) / s:8.0f} frames/s"
        )

    torch.set_num_threads(2)
    for name in ("budget", "paper"):
        for variant in ("stgnet", "videopose3d"):
            model = Lifter(preset(name, variant).to_dict()).eval()
            pad = model.receptive_field - 1
            for batch in (1, 8):
                x = 0.1 * torch.randn(batch, 3600 + pad, 16, 2)  # a body 0.2 wide (rays) or of the screen
                if model.rays:  # every point seen, the focal length given
                    x = torch.cat([x, torch.ones(batch, 3600 + pad, 16, 2)], dim=-1)
                with torch.no_grad():
                    s = median_s(lambda: model(x, dense=True), n=3)
                print(f"lifting {name:6s} {variant:11s} batch {batch}: {batch * 3600 / s:9.0f} frames/s")

    model, _ = load_checkpoint(store, "motionhub/lifting-stgnet")  # trained: an untrained model lifts every joint to 0
    for flip in (False, True):  # one clip through lift_pixels: padding, normalising, the pass (two with the flip)
        s = median_s(lambda: lift_pixels(model, pixels30, tuple(view.size), 30, flip))
        print(f"lift_pixels, 60 s at 30 fps, flip {'on ' if flip else 'off'}: {len(pixels30) / s:9.0f} frames/s")
    clip = corrupt(pixels30, video_dog().mirror_pairs, rng)
    s = median_s(lambda: lift_keypoints(model, clip.xy, clip.confidence, tuple(view.size), 30, TrackerConfig()))
    print(f"end to end, 60 s at 30 fps ({len(pixels30)} frames), tracked + lifted (budget STGNet): {s:.3f} s")


if __name__ == "__main__":
    main()
