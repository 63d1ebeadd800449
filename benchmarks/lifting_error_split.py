"""Where the lifter's held-out error comes from: unseen clips, unseen camera sectors, or the fit itself.

Root-relative MPJPE (mm) of the store's ``motionhub/lifting-stgnet`` on four sets of clean projected views (5 s
pieces, ``LiftingConfig.test_cameras`` cameras each, fixed seed): the held-out clips under the held-out camera
sectors (the figure ``motionhub eval run lifting`` reports), the same clips under cameras of the training sectors,
and every 12th training clip under either. Held-out clips near training clips under training cameras means the
cameras are not what is missing; training clips near held-out ones means the model underfits. Then, on the first
set, the error per camera axis (x right, y down, z depth) and by how far the dog's root is off the optical axis
(frames binned at the 25th, 50th, 75th and 90th percentiles of that angle).

    python benchmarks/lifting_error_split.py --home STORE
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from model_zoo.lifting.cameras import off_axis_deg
from model_zoo.lifting.configuration import LiftingConfig
from model_zoo.lifting.data import held_out_views, load_clips, split
from model_zoo.lifting.inference import lift_views
from model_zoo.lifting.keypoints import video_dog
from model_zoo.lifting.modeling import load_model
from model_zoo.lifting.training import views_mpjpe_mm


def by_axis_and_angle(model, views) -> dict:
    """Mean absolute error per camera axis (mm) and MPJPE (mm) of frames binned by the root's off-axis angle."""
    r = video_dog().root
    errors, angles = [], []
    for (p, _), v in zip(lift_views(model, views), views):
        errors.append(p - (v.camera_points - v.camera_points[:, [r]]))
        root = v.camera_points[:, r]
        angles.append(off_axis_deg(root))
    error, angle = np.concatenate(errors), np.concatenate(angles)
    per_frame = np.linalg.norm(error, axis=-1).mean(-1)
    edges = np.quantile(angle, [0, 0.25, 0.5, 0.75, 0.9, 1])
    bins = {
        f"{lo:.1f}-{hi:.1f} deg": round(1000 * float(per_frame[(angle >= lo) & (angle <= hi)].mean()), 1)
        for lo, hi in zip(edges[:-1], edges[1:])
    }
    axis = dict(zip("xyz", (1000 * np.abs(error).mean((0, 1))).round(1).tolist()))
    return {"mean_abs_error_mm": axis, "mpjpe_mm_by_off_axis_angle": bins}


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
    print(json.dumps(by_axis_and_angle(model, sets["held-out clips, held-out cameras"])))


if __name__ == "__main__":
    main()
