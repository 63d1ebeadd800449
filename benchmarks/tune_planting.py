"""Choose Dog Code's planting stage (``model_zoo/dogcode/planting.py``) on training clips, never on the test clips.

The planting stage is not trained, so the store's ``motionhub/dogcode`` maps clips it was trained on: every 12th
clip of D^H (the test clips and held-out styles are not in it), and the training clips that sit (their names say
``sit``). Per variant of the stage: the full-pose GMM score, the rear paws' skating, the planted synchrony of the
front paws (``eval.suites.dogcode_table1``'s measures), and on the sitting clips the front legs' jerk peak around
each standing <-> sitting switch.

    python benchmarks/tune_planting.py --home STORE
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from eval.gmm import PoseGMM
from eval.suites.dogcode_table1 import _crossings, _synchrony, _world, pooled_skating, transition_jerk
from hub.dog import FRONT_LEGS, PAW_TIPS
from hub.skeleton import Skeleton
from hub.store import HubStore
from model_zoo.dogcode.configuration import DogCodeConfig
from model_zoo.dogcode.data import load_human
from model_zoo.dogcode.inference import Mapper
from model_zoo.dogcode.planting import PawPlanter, RearStepper
from model_zoo.registry import load_checkpoint

# name: (RearStepper overrides or None for no rear stepping, PawPlanter overrides)
VARIANTS = {
    "no rear stepping": (None, {}),
    "the stage as it is": ({}, {}),
    "rear: two-bone IK alone (no turn about the hip)": ("no turn", {}),
    "rear: max_drift 0.04": ({"max_drift": 0.04}, {}),
    "rear: max_drift 0.08": ({"max_drift": 0.08}, {}),
    "front: two-frame fades, no step lift": ({}, {"fade_speed": 1e9, "swing_lift": 0.0}),
    "front: no step lift": ({}, {"swing_lift": 0.0}),
}


def _mapper(model, skeleton: Skeleton, rear, front: dict) -> Mapper:
    mapper = Mapper(model, skeleton)
    mapper.planter = PawPlanter(skeleton, mapper.names, mapper.rest_height, fps=mapper.fps, **front)
    if rear is None:
        mapper.rear_stepper.step = lambda poses, *args, **kwargs: poses
    elif rear == "no turn":
        mapper.rear_stepper.sweep = lambda poses, targets, fk: (poses, fk)
    else:
        mapper.rear_stepper = RearStepper(skeleton, mapper.names, mapper.rest_height, **rear)
    return mapper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    args = ap.parse_args()
    store = HubStore(args.home)
    dog_root = store.existing_dataset_dir("motionhub/dog-mocap")
    human_root = store.existing_dataset_dir("motionhub/human-vr-tracks")
    skeleton = Skeleton.from_json(dog_root / "meta/skeleton.json")
    names = json.loads((dog_root / "meta/info.json").read_text())["features"]["observation.state"]["names"]
    gmm = PoseGMM.from_pretrained(store.model_dir("motionhub/dog-gmm-full-pose"))
    model, _ = load_checkpoint(store, "motionhub/dogcode")
    cfg = DogCodeConfig.from_dict(model.config)
    train_clips = load_human(human_root, cfg, split="train")
    every, sitting = train_clips[::12], [c for c in train_clips if "sit" in c.clip]
    front = [skeleton.index(n) for leg in FRONT_LEGS.values() for n in leg[1:]]
    paws = [skeleton.index(n) for n in PAW_TIPS]
    print(
        json.dumps(
            {"clips": len(every), "seconds": sum(len(c.positions) for c in every) / cfg.fps, "sitting": len(sitting)}
        )
    )
    for name, (rear, front_overrides) in VARIANTS.items():
        mapper = _mapper(model, skeleton, rear, front_overrides)
        dogs = [mapper.map(c.positions, c.rotations, c.fps) for c in every]
        worlds = [_world(skeleton, d) for d in dogs]
        scale = mapper.retargeter.scale
        sync = {
            side: _synchrony(every, dogs, worlds, side, paws[k], cfg.fps, scale)
            for k, side in enumerate(("left", "right"))
        }
        seated = [mapper.map(c.positions, c.rotations, c.fps) for c in sitting]
        jerk = [
            j["peak_jerk"]
            for d in seated
            for j in transition_jerk(_world(skeleton, d)[:, front], _crossings(d.sitting, 0.5), cfg.fps)
        ]
        print(
            json.dumps(
                {
                    "variant": name,
                    "full_pose": round(
                        float(np.mean(np.concatenate([gmm.score_motion(d.poses, names) for d in dogs]))), 2
                    ),
                    "rear_skating": [round(pooled_skating([w[:, [p]] for w in worlds], cfg.fps), 3) for p in paws[2:]],
                    "planted_synchrony": {
                        s: [round(v["precision"], 3), round(v["recall"], 3)] for s, v in sync.items()
                    },
                    "switches": len(jerk),
                    "jerk_peak_max": round(max(jerk), 0) if jerk else None,
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
