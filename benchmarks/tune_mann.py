"""Choose MANN's training settings on a validation split, never on the test episodes.

Validation: three training clips (a forward walk, a turn, a start-walk-stop) with their mirrors, taken out of
training for these runs; the test clips (``MannConfig.test_clips``) are left out of training and validation alike.
Each run trains the budget preset (or ``--epochs``) from its seed and prints the one-step joint RMSE (deg) on the
validation samples, pooled and per joint group, and on its own training samples; and the generator's closed-loop
figures and score (``model_zoo.mann.closed_loop``: held sticks from standing), which a one-step figure cannot see.

    python benchmarks/tune_mann.py --home STORE [--epochs 10] [--dropout 0.3,0.1,0.0] [--input-dropout 0.0]
        [--residual none,positions,positions+velocities] [--type-balance 0,0.5,1] [--seeds 1,2,3]

Each network's standing start is chosen in closed loop first (``training.choose_start``), as training does.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from eval.suites.mann_recorded import one_step_rmse
from model_zoo.mann.configuration import preset
from model_zoo.mann.data import load_episodes, split_samples
from model_zoo.mann.training import choose_start, fit

VALIDATION_CLIPS = (
    "bandai_namco/dataset-2/dataset-2_walk_elderly_001",
    "bandai_namco/dataset-2/dataset-2_walk-turn-right_normal_001",
    "cmu_subject131/131_01",
)


def one_step(model, samples) -> dict:
    return {k: round(v, 2) for k, v in one_step_rmse(model, samples).items()}


def closed_loop_figures(model) -> tuple[dict, float]:
    from hub.robots.icub import ICub, adherent_urdf
    from model_zoo.mann.closed_loop import closed_loop, score
    from model_zoo.mann.inference import NumpyMANN

    figures = closed_loop(NumpyMANN(model), ICub(adherent_urdf()), "all")
    return figures, score(figures)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--epochs", type=int, default=None, help="default: the budget preset's")
    ap.add_argument("--dropout", default="0.3,0.1,0.0")
    ap.add_argument("--input-dropout", default=None, help="on x alone (default: the same as --dropout)")
    ap.add_argument("--residual", default="none", help="comma-separated MannConfig.residual values to compare")
    ap.add_argument("--joint-noise-deg", type=float, default=0.0, help="MannConfig.joint_noise_deg")
    ap.add_argument("--type-balance", default="0", help="comma-separated MannConfig.type_balance values")
    ap.add_argument("--seeds", default=None, help="comma-separated seeds (default: the preset's)")
    args = ap.parse_args()
    test_clips = preset("budget").test_clips
    episodes = [e for e in load_episodes(args.home / "datasets/motionhub/icub-retargets") if e.clip not in test_clips]
    runs = [
        (float(p), r, float(b), int(seed))
        for p in args.dropout.split(",")
        for r in args.residual.split(",")
        for b in args.type_balance.split(",")
        for seed in (args.seeds or str(preset("budget").seed)).split(",")
    ]
    from hub.robots.icub import ICub, adherent_urdf

    robot = ICub(adherent_urdf())
    for p, residual, balance, seed in runs:
        overrides = {
            "dropout": p,
            "residual": residual,
            "type_balance": balance,
            "joint_noise_deg": args.joint_noise_deg,
            "test_clips": VALIDATION_CLIPS,
            "seed": seed,
        }
        if args.input_dropout is not None:
            overrides["input_dropout"] = float(args.input_dropout)
        if args.epochs:
            overrides["epochs"] = args.epochs
        cfg = preset("budget", **overrides)
        train_set, validation = split_samples(episodes, cfg)
        model, log = fit(cfg, train_set, validation)
        start = choose_start(model, train_set, robot)
        print(
            json.dumps(
                {
                    "dropout": p,
                    "input_dropout": cfg.input_dropout,
                    "residual": residual,
                    "joint_noise_deg": args.joint_noise_deg,
                    "type_balance": balance,
                    "epochs": cfg.epochs,
                    "start": start,
                    "seed": seed,
                    "validation_rmse_deg": one_step(model, validation),
                    "train_rmse_deg": one_step(model, train_set)["all"],
                    "closed_loop": (figures := closed_loop_figures(model))[0],
                    "closed_loop_score": figures[1],
                    "validation_loss_by_epoch": [round(v, 3) for v in log.test_loss],
                    "seconds": round(log.seconds),
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
