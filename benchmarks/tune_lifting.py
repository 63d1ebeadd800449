"""Choose the budget lifter's training settings on a validation split, never on the test set.

Validation: four training clips (a walk, a run, a sit-stand, a step-up jump) with their mirrors, taken out of
training for these runs, seen by cameras of the training sectors; the test clips (``LiftingConfig.test_clips``) and the held-out camera
sectors are not touched. Each run trains the budget STGNet for a fixed wall-clock time from one seed on what is
left and prints the validation MPJPE (root-relative, mm).

    python benchmarks/tune_lifting.py --home STORE [--seconds 240] [--runs base,dense,budget,decay-0.3,...]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from model_zoo.lifting.configuration import preset
from model_zoo.lifting.data import held_out_views, load_clips, sample_batch, split
from model_zoo.lifting.modeling import Lifter
from model_zoo.lifting.training import loss_terms, views_mpjpe_mm, weighted_loss

VALIDATION_CLIPS = ("D1_007_KAN01_001", "D1_010_KAN01_001", "D1_006_KAN01_001", "D1_ex04_KAN02_001")
BEFORE = {"dropout": 0.25, "outputs": 1, "batch_size": 256, "weights": (1.0, 1.0, 1.0)}  # the budget of 2026-12-16
RUNS = {
    "base": BEFORE,
    "no-dropout": {**BEFORE, "dropout": 0.0},
    "dense": {**BEFORE, "dropout": 0.0, "outputs": 128, "batch_size": 16},
    "budget": {},  # today's budget preset: dense, no dropout, lambda_t = 0.1
    "lr-3e-3": {"learning_rate": 3e-3},
    "features-32": {"joint_features": 32},  # four times the parameters, fewer steps in the same time
    "windows-64": {"batch_size": 64, "outputs": 32},  # four times the cameras a step, as many targets
    "decay-0.3": {"lr_decay": 0.3},  # the learning rate annealed to 3 % by the end (0.95 per 1,000 steps: 86 %)
}


def run(overrides: dict, train_clips, views, seconds: float) -> dict:
    cfg = preset("budget", **overrides)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    model = Lifter(cfg.to_dict()).train()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, amsgrad=True)
    start, steps = time.perf_counter(), 0
    while (elapsed := time.perf_counter() - start) < seconds:
        for group in opt.param_groups:  # the same total decay over the run as the preset over its steps
            group["lr"] = cfg.learning_rate * cfg.lr_decay ** (cfg.steps / 1000 * elapsed / seconds)
        terms = loss_terms(model, sample_batch(train_clips, rng, cfg, cfg.batch_size), cfg.squared_loss)
        loss = weighted_loss(cfg, terms)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        steps += 1
    return {"steps": steps, "validation_mpjpe_mm": round(views_mpjpe_mm(model.eval(), views), 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--seconds", type=float, default=240.0)
    ap.add_argument("--runs", default=",".join(RUNS))
    args = ap.parse_args()
    cfg = preset("budget")
    train_clips, _ = split(load_clips(args.home / "datasets/motionhub/dog-mocap"), cfg)
    keep = [c for c in train_clips if c.clip not in VALIDATION_CLIPS]
    validation = [c for c in train_clips if c.clip in VALIDATION_CLIPS]
    assert len({c.clip for c in validation}) == len(VALIDATION_CLIPS), "a validation clip is missing"
    views = held_out_views(validation, cfg, held_out_cameras=False)
    for name in args.runs.split(","):
        print(json.dumps({"run": name, "seconds": args.seconds, **run(RUNS[name], keep, views, args.seconds)}))


if __name__ == "__main__":
    main()
