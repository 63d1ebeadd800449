"""``motionhub retarget``: a dog motion onto a quadruped robot, written for imitation learning.

Examples:
    motionhub retarget ../shared/data/quadruped/ai4animation_mann_dog_bvh/D1_008_KAN01_002.bvh.gz --robot aliengo \\
        --out walk.txt
    motionhub retarget dog_lifted.json --robot go1 --leg-order FR_FL_RR_RL --out dog.txt
    motionhub retarget walk.bvh --robot a1 --out walk.npz        # IsaacLab's AMP motion npz

Input: a BVH of the MANN dog skeleton (the dog mocap), the JSON or CSV that ``motionhub lift`` writes. Output: the
AMP_for_hardware / motion_imitation JSON (61 values a frame, legs in ``--leg-order``), or IsaacLab's npz for a
``.npz`` path. The summary (convergence, velocity limits, lowest toe, keypoint tracking error) is printed as JSON.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from hub.robots.quadruped import ROBOTS


def add_parser(sub: argparse._SubParsersAction) -> None:
    cmd = sub.add_parser(
        "retarget",
        help="retarget a dog motion onto a robot (AMP JSON or IsaacLab npz)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmd.add_argument("file", type=Path, help="a dog BVH, or the JSON / CSV of motionhub lift")
    cmd.add_argument("--robot", required=True, choices=sorted(ROBOTS), help="the robot")
    cmd.add_argument("--out", type=Path, required=True, help="OUT.json / OUT.txt (AMP JSON) or OUT.npz (IsaacLab)")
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


def run_retarget(args: argparse.Namespace) -> int:
    from hub.robots.quadruped import write_motion
    from hub.robots.quadruped_retarget import QuadrupedRetargetConfig, read_dog_file, retargeter

    overrides = {k: getattr(args, k) for k in ("alpha", "beta") if getattr(args, k) is not None}
    dog = read_dog_file(args.file)
    tool = retargeter(args.robot, replace(QuadrupedRetargetConfig(), **overrides))
    result = tool.retarget(dog)
    write_motion(tool.robot, result.motion, args.out, leg_order=args.leg_order, loop_mode=args.loop_mode)
    print(json.dumps({"out": str(args.out), "leg_order": args.leg_order, **result.summary()}, indent=1))
    return 0
