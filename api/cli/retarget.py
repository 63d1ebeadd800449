"""``motionhub retarget``: a dog motion onto a quadruped robot, or a human motion onto iCub, for imitation learning.

Examples:
    motionhub retarget ../shared/data/quadruped/ai4animation_mann_dog_bvh/D1_008_KAN01_002.bvh.gz --robot aliengo \\
        --out walk.txt
    motionhub retarget dog_lifted.json --robot go1 --leg-order FR_FL_RR_RL --out dog.txt
    motionhub retarget walk.bvh --robot a1 --out walk.npz        # IsaacLab's AMP motion npz

Input: a BVH of the MANN dog skeleton (the dog mocap), the JSON or CSV that ``motionhub lift`` writes. Output: the
AMP_for_hardware / motion_imitation JSON (61 values a frame, legs in ``--leg-order``), or IsaacLab's npz for a
``.npz`` path. The summary (convergence, velocity limits, lowest toe, keypoint tracking error) is printed as JSON.

``--robot icub``: a full-body human motion (BVH, or any format the hub reads, on a skeleton it maps) retargeted by
WBGR and the feasible base, as ``motionhub/icub-retargets`` is built (ADHERENT), at 50 Hz. Output: a CSV, one row
per frame (frame, time_s, base_x, base_y, base_z, base_qx, base_qy, base_qz, base_qw, then the 32 joint angles in
rad, in ADHERENT's order, named in the header), or the JSON document of ``POST /v1/map/human-to-humanoid``:

    motionhub retarget walk.bvh --robot icub --out walk.csv
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from hub.robots.quadruped import ROBOTS

HUMANOID = "icub"


def add_parser(sub: argparse._SubParsersAction) -> None:
    cmd = sub.add_parser(
        "retarget",
        help="retarget a dog motion onto a robot (AMP JSON or IsaacLab npz)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmd.add_argument("file", type=Path, help="a dog BVH, or the JSON / CSV of motionhub lift; for icub a human motion")
    cmd.add_argument("--robot", required=True, choices=[*sorted(ROBOTS), HUMANOID], help="the robot")
    cmd.add_argument(
        "--out",
        type=Path,
        required=True,
        help="OUT.json / OUT.txt (AMP JSON) or OUT.npz (IsaacLab); icub: OUT.csv|json",
    )
    cmd.add_argument(
        "--leg-order",
        default="FL_FR_RL_RR",
        choices=("FL_FR_RL_RR", "FR_FL_RR_RL"),
        help="leg order of the joint and toe columns (default FL_FR_RL_RR, as the HKU AlienGo and zerenluo123 A1 "
        "files; FR_FL_RR_RL is motion_imitation's and the Unitree URDFs')",
    )
    cmd.add_argument("--loop-mode", default="Clamp", choices=("Clamp", "Wrap"), help="the AMP file's LoopMode")
    cmd.add_argument("--alpha", type=float, help="eq. 25's kinematic fidelity coefficient (default 0.7)")
    cmd.add_argument("--beta", type=float, help="eq. 25's torque compensation exponent (default 1)")
    cmd.set_defaults(handler=run_retarget)


def run_humanoid(args: argparse.Namespace) -> int:
    from hub.errors import InputError
    from hub.formats import read_motion
    from hub.io import atomic_write_text
    from hub.motion import Motion
    from hub.robots.icub_retarget import icub_csv_text, icub_motion_document, icub_summary, retarget_human

    suffix = args.out.suffix.lower()
    if suffix not in (".csv", ".json"):
        raise InputError(f"--out for icub must end in .csv or .json, got {args.out.name}")
    human = read_motion(args.file)
    if not isinstance(human, Motion):
        raise InputError(
            f"{args.file}: a {type(human).__name__} is not a full-body human motion (give a BVH, AMC, ...)"
        )
    result = retarget_human(human)
    text = icub_csv_text(result) if suffix == ".csv" else json.dumps(icub_motion_document(result)) + "\n"
    atomic_write_text(args.out, text)
    print(json.dumps({"out": str(args.out), **icub_summary(result)}, indent=1))
    return 0


def run_retarget(args: argparse.Namespace) -> int:
    from hub.robots.quadruped import write_motion

    if args.robot == HUMANOID:
        return run_humanoid(args)
    from hub.robots.quadruped_retarget import QuadrupedRetargetConfig, read_dog_file, retargeter

    overrides = {k: getattr(args, k) for k in ("alpha", "beta") if getattr(args, k) is not None}
    dog = read_dog_file(args.file)
    tool = retargeter(args.robot, replace(QuadrupedRetargetConfig(), **overrides))
    result = tool.retarget(dog)
    write_motion(tool.robot, result.motion, args.out, leg_order=args.leg_order, loop_mode=args.loop_mode)
    print(json.dumps({"out": str(args.out), "leg_order": args.leg_order, **result.summary()}, indent=1))
    return 0
