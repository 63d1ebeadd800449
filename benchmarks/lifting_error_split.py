"""Where the lifter's held-out error comes from: unseen clips, unseen camera sectors, or the fit itself.

Root-relative MPJPE (mm) of the store's ``motionhub/lifting-stgnet`` on four sets of clean projected views (5 s
pieces, ``LiftingConfig.test_cameras`` cameras each, fixed seed): the held-out clips under the held-out camera
sectors (the figure ``motionhub eval run lifting`` reports), the same clips under cameras of the training sectors,
and every 12th training clip under either. Held-out clips near training clips under training cameras means the
cameras are not what is missing; training clips near held-out ones means the model underfits.

    python benchmarks/lifting_error_split.py --home STORE
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from model_zoo.lifting.configuration import LiftingConfig
from model_zoo.lifting.data import held_out_views, load_clips, split
from model_zoo.lifting.modeling import load_model
from model_zoo.lifting.training import views_mpjpe_mm


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--model", default="lifting-stgnet")
    args = ap.parse_args()
    path = args.home / "models/motionhub" / args.model
    model = load_model(path)
    cfg = LiftingConfig.from_dict(model.config)
    train, test = split(load_clips(args.home / "datasets/motionhub/dog-mocap"), cfg)
    seen = train[::12]
    sets = {
        "held-out clips, held-out cameras": held_out_views(test, cfg),
        "held-out clips, training-sector cameras": held_out_views(test, cfg, held_out_cameras=False),
        "every 12th training clip, training-sector cameras": held_out_views(seen, cfg, held_out_cameras=False),
        "every 12th training clip, held-out cameras": held_out_views(seen, cfg),
    }
    print(json.dumps({name: round(views_mpjpe_mm(model, views), 1) for name, views in sets.items()}))


if __name__ == "__main__":
    main()
