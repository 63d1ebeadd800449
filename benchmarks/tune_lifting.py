"""Choose the budget lifter's training settings on a validation split, never on the test set.

Validation: four training clips (a walk, a run, a sit-stand, a step-up jump) with their mirrors, taken out of
training for these runs, seen as the test protocol sees its clips: by cameras of the held-out azimuth sectors (their
own draws, ``VALIDATION_CAMERA_SEED``, not the test's), so that a run is ranked on cameras it never trained under;
``training_sectors_mm`` is the same clips under training-sector cameras, without the mirrored-input average (the
split's cameras before 2026-12-24, which did not rank seeds as the held-out sectors do). The test clips
(``LiftingConfig.test_clips``) and the test's camera draws are not touched. Each run trains the budget STGNet for a
fixed wall-clock time from the budget's seed (``configuration.BUDGET_SEEDS``, chosen by these runs; ``--set
seed=N``) on what is left and prints the validation MPJPE (root-relative, mm). With ``--steps N --every K`` a run
trains N steps on the preset's own learning-rate schedule instead and prints the validation MPJPE every K steps (a
learning curve; the 3,000-step point of ``budget`` is the preset's run, less the validation clips). ``--set
FIELD=JSON`` overrides a config field of every run (``--set bf16=true``: the training under bfloat16 autocast,
``LiftingConfig.bf16``; scored in float32).

    python benchmarks/tune_lifting.py --home STORE [--seconds 240] [--runs base,dense,budget,decay-0.3,...]
    python benchmarks/tune_lifting.py --home STORE --runs budget,fps-60 --steps 3000 --every 500 [--set FIELD=JSON]
    python benchmarks/tune_lifting.py --home STORE --runs budget --steps 3000 --every 3000 --set seed=0 --set bf16=true
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch

from model_zoo.lifting.configuration import LEGACY, preset
from model_zoo.lifting.data import at_rate, held_out_views, load_clips, sample_batch, split
from model_zoo.lifting.modeling import Lifter
from model_zoo.lifting.training import batch_loss, views_mpjpe_mm

VALIDATION_CLIPS = ("D1_007_KAN01_001", "D1_010_KAN01_001", "D1_006_KAN01_001", "D1_ex04_KAN02_001")
VALIDATION_CAMERA_SEED = 4321  # the test views draw theirs from held_out_views' default seed (1234)
AT_60 = {"fps": 60}  # the budget of 2026-12-17 (lambda_t = 0.1, dense) ran at the mocap's 60 fps; runs tried on it too
BEFORE = {**AT_60, "dropout": 0.25, "outputs": 1, "batch_size": 256, "weights": (1.0, 1.0, 1.0)}  # of 2026-12-16
RUNS = {
    "base": BEFORE,
    "no-dropout": {**BEFORE, "dropout": 0.0},
    "dense": {**BEFORE, "dropout": 0.0, "outputs": 128, "batch_size": 16},
    "fps-60": AT_60,  # the model at 60 fps, its 243 frames 4 s
    "lr-3e-3": {**AT_60, "learning_rate": 3e-3},
    "features-32": {**AT_60, "joint_features": 32},  # four times the parameters, fewer steps in the same time
    "windows-64": {**AT_60, "batch_size": 64, "outputs": 32},  # four times the cameras a step, as many targets
    "decay-0.3": {**AT_60, "lr_decay": 0.3},  # the learning rate annealed to 3 % by the end (0.77 per 1,000: 46 %)
    "budget": {},  # today's budget preset: camera rays, points lost as video loses them, dense, lambda_t = 0.1, 30 fps
    "screen": LEGACY,  # the budget before the camera rays: screen coordinates, every point seen, 40-75 degree cameras
    "rays-all-seen": {"missing_rate": 0.0, "aim_offset": 0.0},  # the rays alone, every point seen, the dog centred
}


def run(
    overrides: dict,
    train_clips,
    views,
    seconds: float,
    steps: int | None = None,
    every: int = 500,
) -> Iterator[dict]:
    """Train one budget run; yields the validation figure at the end (``seconds`` mode) or every ``every`` steps."""
    cfg = preset("budget", **overrides)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    clips = at_rate(train_clips, cfg.fps)
    model = Lifter(cfg.to_dict()).train()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, amsgrad=True)
    trained, step = 0.0, 0  # seconds spent training (scoring not counted)
    while trained < seconds if steps is None else step < steps:
        progress = trained / seconds if steps is None else step / cfg.steps
        for group in opt.param_groups:  # the preset's total decay over the run, or its decay per 1,000 steps
            group["lr"] = cfg.learning_rate * cfg.lr_decay ** (cfg.steps / 1000 * progress)
        t0 = time.perf_counter()
        loss = batch_loss(model, sample_batch(clips, rng, cfg, cfg.batch_size), cfg)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        trained += time.perf_counter() - t0
        step += 1
        if steps is not None and step % every == 0:
            yield _score(model, views, step, trained)
    if steps is None:
        yield _score(model, views, step, trained)


def _score(model: Lifter, views, step: int, trained: float) -> dict:
    """The validation MPJPE of the plain prediction and of the one averaged with the mirrored input's; for a
    camera-aware lifter the latter also with the focal length left out."""
    model.eval()
    held_out, training_sectors = views
    plain, flip = (round(views_mpjpe_mm(model, held_out, flip), 1) for flip in (False, True))
    unknown = {"focal_unknown_mm": round(views_mpjpe_mm(model, held_out, True, False), 1)} if model.rays else {}
    seen = round(views_mpjpe_mm(model, training_sectors, False), 1)
    model.train()
    return {
        "steps": step,
        "train_seconds": round(trained, 1),
        "validation_mpjpe_mm": plain,
        "with_flip_mm": flip,
        **unknown,
        "training_sectors_mm": seen,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--seconds", type=float, default=240.0)
    ap.add_argument("--runs", default=",".join(RUNS))
    ap.add_argument("--steps", type=int, help="train this many steps instead of --seconds")
    ap.add_argument("--every", type=int, default=500, help="with --steps: score every this many steps")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=JSON", help="override a config field")
    args = ap.parse_args()
    extra = {k: json.loads(v) for k, v in (item.split("=", 1) for item in args.set)}
    cfg = preset("budget")
    train_clips, _ = split(load_clips(args.home / "datasets/motionhub/dog-mocap"), cfg)
    keep = [c for c in train_clips if c.clip not in VALIDATION_CLIPS]
    validation = [c for c in train_clips if c.clip in VALIDATION_CLIPS]
    assert len({c.clip for c in validation}) == len(VALIDATION_CLIPS), "a validation clip is missing"
    views = (
        held_out_views(validation, cfg, VALIDATION_CAMERA_SEED),
        held_out_views(validation, cfg, VALIDATION_CAMERA_SEED, held_out_cameras=False),
    )
    for name in args.runs.split(","):
        for figures in run({**RUNS[name], **extra}, keep, views, args.seconds, args.steps, args.every):
            print(json.dumps({"run": name, **extra, **figures}), flush=True)


if __name__ == "__main__":
    main()
