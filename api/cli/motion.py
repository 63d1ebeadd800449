"""``motionhub motion``: inspect and convert motion files.

Examples:
    motionhub motion info ../shared/data/quadruped/ai4animation_mann_dog_bvh/D1_007_KAN01_001.bvh.gz
    motionhub motion export D1_007_KAN01_001.bvh.gz --to positions-csv --out walk.csv
    motionhub motion export pace0.txt --leg-order FL_FR_RL_RR --to amp-json --out-leg-order FR_FL_RR_RL --out pace0_fr.txt
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hub.errors import UnsupportedConversionError
from hub.formats import Keypoints2D, RobotMotion, VrTracks, read_motion, write_amp_json, write_bvh, write_positions_csv
from hub.motion import Motion

LEG_ORDERS = ("FR_FL_RR_RL", "FL_FR_RL_RR")


def add_parser(sub: argparse._SubParsersAction) -> None:
    noun = sub.add_parser(
        "motion",
        help="inspect and convert motion files",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    verbs = noun.add_subparsers(dest="verb", metavar="VERB", required=True)

    info = verbs.add_parser("info", help="frames, fps, joints, duration and units of a motion file")
    _reader_options(info)
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.set_defaults(handler=run_info)

    export = verbs.add_parser(
        "export",
        help="convert a motion file to bvh, positions-csv or amp-json",
        description="Convert FILE. positions-csv: one row per frame, <joint>_x,_y,_z in metres, Z-up world frame. "
        "amp-json: robot motions only (AMP / motion_imitation input), in the leg order you ask for.",
    )
    _reader_options(export)
    export.add_argument("--to", required=True, choices=("bvh", "positions-csv", "amp-json"), help="output format")
    export.add_argument("--out", required=True, type=Path, help="output file (written atomically)")
    export.add_argument("--out-units", default="cm", help="bvh: length unit of the output (default cm)")
    export.add_argument(
        "--out-leg-order", choices=LEG_ORDERS, help="amp-json: leg order of the output (default: the input's)"
    )
    export.set_defaults(handler=run_export)


def _reader_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "file", type=Path, help="bvh(.gz), amc, DeepMimic/AMP json (.txt), Human3.6M exp-map, DeepLabCut csv/h5, VR csv"
    )
    p.add_argument("--units", help="bvh: the file's length unit (m, cm, mm, inch, cmu); default: detected")
    p.add_argument("--up", choices=("y", "z"), help="bvh: the file's up axis (default y)")
    p.add_argument(
        "--root-offset",
        choices=("ignore", "add"),
        help="bvh: position channels replace (ignore) or add to the ROOT OFFSET",
    )
    p.add_argument("--asf", type=Path, help="amc: the ASF skeleton (default: the only .asf beside it)")
    p.add_argument("--fps", type=float, help="amc: frame rate (default 120, CMU's)")
    p.add_argument(
        "--character", type=Path, help="DeepMimic: the character file (default ../characters/humanoid3d.txt)"
    )
    p.add_argument(
        "--leg-order", choices=LEG_ORDERS, help="AMP / motion_imitation: the file's leg order (required for them)"
    )


def _read(args: argparse.Namespace):
    return read_motion(
        args.file,
        units=args.units,
        up=args.up,
        root_offset=args.root_offset,
        asf=args.asf,
        fps=args.fps,
        character=args.character,
        leg_order=args.leg_order,
    )


def summarize(obj) -> dict:
    """A JSON-able summary of anything ``read_motion`` returns."""
    if isinstance(obj, Motion):
        pos = obj.positions()
        return {
            "kind": "skeleton motion",
            "format": obj.meta.get("source_format"),
            "frames": obj.num_frames,
            "fps": obj.fps,
            "duration_s": round(obj.duration, 4),
            "joints": obj.skeleton.num_joints - sum(obj.skeleton.end_sites),
            "end_sites": sum(obj.skeleton.end_sites),
            "units": obj.meta.get("units"),
            "units_reason": obj.meta.get("units_reason"),
            "height_range_m": [round(float(pos[..., 2].min()), 4), round(float(pos[..., 2].max()), 4)],
            "joint_names": list(obj.skeleton.names),
        }
    if isinstance(obj, RobotMotion):
        return {
            "kind": "robot motion",
            "format": obj.meta.get("source_format"),
            "frames": obj.num_frames,
            "fps": obj.fps,
            "duration_s": round((obj.num_frames - 1) / obj.fps, 4),
            "joints": 12,
            "leg_order_in_file": obj.meta.get("source_leg_order"),
            "units": "m, rad",
            "has_toe_positions": obj.toe_positions is not None,
        }
    if isinstance(obj, Keypoints2D):
        return {
            "kind": "2d keypoints",
            "frames": obj.num_frames,
            "bodyparts": list(obj.bodyparts),
            "scorer": obj.scorer,
            "units": "pixels",
            "has_likelihood": obj.likelihood is not None,
            "missing_fraction": round(float(np.isnan(obj.xy).mean()), 4),
        }
    if isinstance(obj, VrTracks):
        return {
            "kind": "vr tracks",
            "frames": obj.num_samples,
            "fps": round(obj.median_rate(), 2),
            "duration_s": round(float(obj.times[-1]), 4),
            "devices": {d: int(v.sum()) for d, v in obj.valid.items()},
            "units": obj.meta["units"],
        }
    raise TypeError(type(obj))


def run_info(args: argparse.Namespace) -> int:
    summary = summarize(_read(args))
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    print(f"{args.file}")
    for key, value in summary.items():
        if key == "joint_names":
            value = ", ".join(value)
        print(f"  {key:18s} {value}")
    return 0


def run_export(args: argparse.Namespace) -> int:
    obj = _read(args)
    if args.to == "amp-json":
        if not isinstance(obj, RobotMotion):
            raise UnsupportedConversionError(
                f"{args.file.name} is a {summarize(obj)['kind']}; amp-json holds a robot's 12 joint angles, which need "
                "retargeting onto a robot first. Export an AMP / motion_imitation file, or use --to bvh / positions-csv."
            )
        layout = "amp" if obj.toe_positions is not None else "motion_imitation"
        write_amp_json(obj, args.out, leg_order=args.out_leg_order or obj.meta["source_leg_order"], layout=layout)
    elif not isinstance(obj, Motion):
        raise UnsupportedConversionError(
            f"{args.file.name} is a {summarize(obj)['kind']}, not a skeleton motion; --to {args.to} needs one"
        )
    elif args.to == "bvh":
        write_bvh(obj, args.out, units=args.out_units)
    else:
        write_positions_csv(obj, args.out)
    print(f"wrote {args.out}")
    return 0
