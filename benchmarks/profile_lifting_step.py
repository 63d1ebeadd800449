"""Where a lifting training step's time goes: drawing the batch (numpy: windows, cameras, projection, the points a
video loses and their filling), the forward pass, the backward pass and Adam's step, for the budget STGNet and
VideoPose3D (or ``--variant``); medians over ``--steps`` steps after ``--warmup``, on the threads torch has.

    python benchmarks/profile_lifting_step.py --home STORE [--variant stgnet] [--steps 40] [--set FIELD=JSON] [--bf16]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from model_zoo.lifting.configuration import preset
from model_zoo.lifting.data import at_rate, load_clips, sample_batch, split
from model_zoo.lifting.modeling import Lifter
from model_zoo.lifting.training import batch_loss


def profile(cfg, clips, steps: int, warmup: int, bf16: bool = False) -> dict:
    """Median milliseconds of each part of a step (``bf16``: the forward pass under CPU bfloat16 autocast)."""
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    model = Lifter(cfg.to_dict()).train()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, amsgrad=True)
    times: dict[str, list[float]] = {"batch": [], "forward": [], "backward": [], "adam": []}
    for step in range(warmup + steps):
        t0 = time.perf_counter()
        batch = sample_batch(clips, rng, cfg, cfg.batch_size)
        t1 = time.perf_counter()
        loss = batch_loss(model, batch, replace(cfg, bf16=bf16))
        t2 = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        t3 = time.perf_counter()
        opt.step()
        t4 = time.perf_counter()
        if step >= warmup:
            for name, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                times[name].append(1000 * dt)
    parts = {name: round(float(np.median(v)), 1) for name, v in times.items()}
    return {**parts, "step_ms": round(sum(parts.values()), 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--variant", action="append", help="stgnet, videopose3d, ... (default: both of Table II)")
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=JSON", help="override a config field")
    ap.add_argument("--bf16", action="store_true", help="the forward pass under bfloat16 autocast")
    args = ap.parse_args()
    extra = {k: json.loads(v) for k, v in (item.split("=", 1) for item in args.set)}
    base = preset("budget", **extra)
    clips = at_rate(split(load_clips(args.home / "datasets/motionhub/dog-mocap"), base)[0], base.fps)
    for variant in args.variant or ["stgnet", "videopose3d"]:
        cfg = preset("budget", variant, **extra)
        figures = profile(cfg, clips, args.steps, args.warmup, args.bf16)
        row = {"variant": variant, "threads": torch.get_num_threads(), "bf16": args.bf16, **extra, **figures}
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
