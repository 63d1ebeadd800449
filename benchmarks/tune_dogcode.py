"""Choose Dog Code's training on a validation split, never on the test clips or the held-out styles.

Validation: three walking clips of human-vr-tracks (a walk, a right turn, a tired walk, with all their takes) taken
out of D^H for these runs; the test clips and the held-out styles (``DogCodeConfig.test_clips``, ``test_styles``) stay
out of training and choice alike. Each run trains Ours (the budget preset with ``--set`` overrides) and prints, on the
validation clips: synchrony of the networks alone and with planting (``eval.suites.dogcode_table1``'s), the GMM scores
of the half and full pose (the store's fits, ``motionhub eval run datasets``), foot skating of the four paws, and
how far the networks' front paws are from R's (relative to the chest, per axis).

    python benchmarks/tune_dogcode.py --home STORE [--set steps=6400 --set levels=5 ...] [--save DIR] [--every N]

``--every N``: also the same figures every N steps of each stage (the autoencoders', then D^Qrear's), one JSON line
each with its ``step``, to see where along training a setting lands (1-2 s a line).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from eval.gmm import PoseGMM
from eval.suites.dogcode_table1 import ROWS, _synchrony, _world, pooled_skating
from hub.dog import PAW_TIPS
from hub.kinematics import pose_fk
from hub.skeleton import Skeleton
from model_zoo.dogcode.configuration import preset
from model_zoo.dogcode.data import load_human
from model_zoo.dogcode.inference import Mapper
from model_zoo.dogcode.method import _config
from model_zoo.dogcode.training import _last_generator_losses, prepare

VALIDATION = ("walk_youthful", "walk-turn-right_active", "walk_exhausted")  # Bandai Namco action_style, all takes
IDLE_AND_SITTING = ("wave-both-hands_normal", "reactidle/002_genuine", "h36m_expmap/S1/sitting_2")  # --with-idle


def validation_clips(human_root: Path, with_idle: bool = False) -> tuple[str, ...]:
    meta = json.loads((human_root / "meta/motionhub.json").read_text())
    walks = [f"_{v}_" for v in VALIDATION]
    idle = [f"_{v}_" for v in IDLE_AND_SITTING[:1]] + list(IDLE_AND_SITTING[1:]) if with_idle else []
    return tuple(e["clip"] for e in meta["episodes"] if any(k in e["clip"] for k in walks + idle))


def figures(model, clips, store: Path) -> dict:
    sk = Skeleton.from_json(store / "datasets/motionhub/dog-mocap/meta/skeleton.json")
    networks, paws = Mapper(model, sk, plant=False), [sk.index(n) for n in PAW_TIPS]
    out = {}
    for label, mapper in (("networks", networks), ("planted", Mapper(model, sk))):
        dogs = [mapper.map(c.positions, c.rotations, c.fps) for c in clips]
        worlds = [_world(sk, d) for d in dogs]
        sync = {
            side: _synchrony(clips, dogs, worlds, side, paws[k], 20, mapper.retargeter.scale)
            for k, side in enumerate(("left", "right"))
        }
        out[label] = {
            "synchrony": {s: [round(v["precision"], 3), round(v["recall"], 3)] for s, v in sync.items()},
            "events human / dog": {s: [v["human_events"], v["dog_events"]] for s, v in sync.items()},
            "skating": round(pooled_skating([w[:, paws] for w in worlds], 20), 4),
        }
        if label == "networks":
            for row in ("half_pose", "full_pose"):
                gmm = PoseGMM.from_pretrained(store / "models/motionhub" / ROWS[row])
                scores = [gmm.score_motion(d.poses, mapper.names) for d in dogs]
                out[row] = round(float(np.mean(np.concatenate(scores))), 2)
                idle = [x for c, x in zip(clips, scores) if any(k in c.clip for k in IDLE_AND_SITTING)]
                if idle:  # --with-idle: the standing and sitting clips alone
                    out[f"{row} (idle, sitting)"] = round(float(np.mean(np.concatenate(idle))), 2)
            out["paw error vs R (m, x y z)"] = _paw_error(mapper, clips, dogs, paws)
    return out


def _paw_error(mapper: Mapper, clips, dogs, paws) -> list[float]:
    """Mean absolute difference of the front paw tips, relative to the chest (the chains' parent), networks - R."""
    sk, errors = mapper.skeleton, []
    for clip, dog in zip(clips, dogs):
        r = mapper.retargeter.retarget(clip.positions, clip.rotations, clip.fps)
        pr, pn = pose_fk(sk, r.poses)[0], pose_fk(sk, dog.poses)[0]
        for paw in paws[:2]:
            chest = sk.parents[sk.parents[sk.parents[sk.parents[paw]]]]
            errors.append(np.abs((pn[:, paw] - pn[:, chest]) - (pr[:, paw] - pr[:, chest])))
    return np.concatenate(errors).mean(0).round(4).tolist()


def _along(trainer, clips, store: Path, every: int):
    """A ``Trainer.fit`` progress callback printing the validation figures every ``every`` steps of each stage."""

    def progress(done: int, total: int, loss: float | None = None) -> None:
        steps = trainer.cfg.steps
        if (done if done <= steps else done - steps) % every == 0:
            trainer.model.eval()
            print(json.dumps({"step": done, **figures(trainer.model, clips, store)}), flush=True)
            trainer.model.train()

    return progress


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--set", action="append", default=[], help="a DogCodeConfig field=JSON value (repeatable)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--every", type=int, default=0, help="also the figures every N steps of each stage")
    ap.add_argument("--save", type=Path, default=None, help="also write the trained model there (config + weights)")
    ap.add_argument(
        "--with-idle", action="store_true", help="also hold out standing and sitting clips (IDLE_AND_SITTING)"
    )
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    dog_root, human_root = (args.home / "datasets/motionhub" / n for n in ("dog-mocap", "human-vr-tracks"))
    overrides = {k: json.loads(v) for k, v in (s.split("=", 1) for s in args.set)}
    overrides = {k: tuple(v) if isinstance(v, list) else v for k, v in overrides.items()}
    held = validation_clips(human_root, args.with_idle)
    cfg = _config("budget", "ours", {**overrides, "test_clips": preset("budget").test_clips + held})
    start = time.perf_counter()
    clips = [c for c in load_human(human_root, cfg, split="test") if c.clip in held]
    trainer, _ = prepare(cfg, dog_root, human_root)
    record = trainer.fit(_along(trainer, clips, args.home, args.every) if args.every else None)
    model = trainer.model.eval()
    if args.save is not None:
        model.save_pretrained(args.save)
    result = {
        "set": overrides,
        "train_s": round(time.perf_counter() - start),
        "last_losses": {k: round(v, 4) for k, v in _last_generator_losses(record).items()},
        "validation_clips": len(clips),
        **figures(model, clips, args.home),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
