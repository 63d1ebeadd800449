"""Choose MANN's dropout on a validation split, never on the test episodes.

Validation: three training clips (a forward walk, a turn, a start-walk-stop) with their mirrors, taken out of
training for these runs; the test clips (``MannConfig.test_clips``) are left out of training and validation alike.
Each run trains the budget preset (or ``--epochs``) from its seed and prints the one-step joint RMSE (deg) on the
validation samples, pooled and per joint group, and on its own training samples; and the generator driven by one held
stick from standing (``closed_loop``: the speed it reaches and the yaw it turns), which a one-step figure cannot see.

    python benchmarks/tune_mann.py --home STORE [--epochs 10] [--dropout 0.3,0.1,0.0] [--input-dropout 0.0]
        [--residual none,positions,positions+velocities]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eval.suites.mann import one_step_rmse
from model_zoo.mann.configuration import preset
from model_zoo.mann.data import load_episodes, split_samples
from model_zoo.mann.training import fit

VALIDATION_CLIPS = (
    "bandai_namco/dataset-2/dataset-2_walk_elderly_001",
    "bandai_namco/dataset-2/dataset-2_walk-turn-right_normal_001",
    "cmu_subject131/131_01",
)


def one_step(model, samples) -> dict:
    return {k: round(v, 2) for k, v in one_step_rmse(model, samples).items()}


CLOSED_LOOP = {"forward": (0.0, -1.0), "backward": (0.0, 1.0), "left": (-1.0, 0.0), "idle": (0.0, 0.0)}


def closed_loop(model) -> dict:
    """The generator from standing under one held stick for 10 s: the speed achieved along the commanded direction
    over the last 6 s (m/s; the command asks 0.4; idle: the speed of any drift, it asks 0) and the yaw turned (deg;
    it asks none)."""
    from hub.robots.icub import ICub, adherent_urdf
    from model_zoo.mann.inference import NumpyMANN
    from model_zoo.mann.joypad import WalkCommand
    from model_zoo.mann.walk import generate

    net, robot, out = NumpyMANN(model), ICub(adherent_urdf()), {}
    for name, stick in CLOSED_LOOP.items():
        walk = generate(net, robot, [WalkCommand(stick)] * 500, 10.0)
        direction = np.array([-stick[1], -stick[0]])  # (forward, left) in the start frame, yaw 0
        moved = walk.base_position[-1, :2] - walk.base_position[200, :2]
        along = float(moved @ direction) if name != "idle" else float(np.linalg.norm(moved))
        out[name] = {
            "speed": round(along / 6.0, 3),
            "yaw_deg": round(float(np.degrees(walk.yaw[-1] - walk.yaw[0])), 1),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--epochs", type=int, default=None, help="default: the budget preset's")
    ap.add_argument("--dropout", default="0.3,0.1,0.0")
    ap.add_argument("--input-dropout", default=None, help="on x alone (default: the same as --dropout)")
    ap.add_argument("--residual", default="none", help="comma-separated MannConfig.residual values to compare")
    ap.add_argument("--joint-noise-deg", type=float, default=0.0, help="MannConfig.joint_noise_deg")
    args = ap.parse_args()
    test_clips = preset("budget").test_clips
    episodes = [e for e in load_episodes(args.home / "datasets/motionhub/icub-retargets") if e.clip not in test_clips]
    runs = [(float(p), r) for p in args.dropout.split(",") for r in args.residual.split(",")]
    for p, residual in runs:
        overrides = {
            "dropout": p,
            "residual": residual,
            "joint_noise_deg": args.joint_noise_deg,
            "test_clips": VALIDATION_CLIPS,
        }
        if args.input_dropout is not None:
            overrides["input_dropout"] = float(args.input_dropout)
        if args.epochs:
            overrides["epochs"] = args.epochs
        cfg = preset("budget", **overrides)
        train_set, validation = split_samples(episodes, cfg)
        model, log = fit(cfg, train_set, validation)
        print(
            json.dumps(
                {
                    "dropout": p,
                    "input_dropout": cfg.input_dropout,
                    "residual": residual,
                    "joint_noise_deg": args.joint_noise_deg,
                    "epochs": cfg.epochs,
                    "validation_rmse_deg": one_step(model, validation),
                    "train_rmse_deg": one_step(model, train_set)["all"],
                    "closed_loop": closed_loop(model),
                    "validation_loss_by_epoch": [round(v, 3) for v in log.test_loss],
                    "seconds": round(log.seconds),
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
