"""``motionhub generate walk --commands script.json|script.csv --seconds S --out OUT.json``: iCub walking from a
command script (ADHERENT's MANN at 50 Hz).

The script (``model_zoo/mann/commands.py``): commands held from their time on, as joypad sticks
``{"t": 0, "motion": [0, -1], "facing": [0, 0]}`` (x right, y down, in [-1, 1]) or a desired velocity
``{"t": 5, "velocity": [0.3, 0.0], "facing_deg": 10}``; CSV with the columns ``t,motion_x,motion_y,facing_x,facing_y``
or ``t,velocity_forward,velocity_left,facing_deg``. ``--bvh`` also writes OUT.bvh (``hub/robots/icub_bvh.py``). OUT.json holds the joints, the base, the footsteps, the postural
and CoM at 100 Hz, the ZMP check and the DCM plan inputs (``model_zoo/mann/walk.py``).

Example:
    motionhub generate walk --commands course.json --seconds 30 --out walk.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from model_zoo.registry import Command

__all__ = ["COMMANDS"]


def _add_arguments(cmd: argparse.ArgumentParser) -> None:
    sub = cmd.add_subparsers(dest="what", metavar="WHAT", required=True)
    walk = sub.add_parser("walk", help="iCub walking from a command script", description=__doc__)
    walk.add_argument("--commands", type=Path, required=True, help="the command script, .json or .csv")
    walk.add_argument("--seconds", type=float, required=True, help="how long to walk")
    walk.add_argument("--out", type=Path, required=True, help="OUT.json")
    walk.add_argument("--bvh", action="store_true", help="also write OUT.bvh (the iCub's joint tree) for Blender")
    walk.add_argument("--no-stop-rule", action="store_true", help="do not zero the yaw rate when the input is still")
    walk.add_argument(
        "--network",
        default="numpy",
        help="the network step: numpy (float32, the default), onnx (ONNX Runtime float32: the same walk), onnx-int8 "
        "(ONNX Runtime with int8 weights: fastest, a slightly different walk)",
    )
    walk.add_argument("--model", default="motionhub/mann-icub", help="MANN checkpoint in the store")
    walk.add_argument("--home", type=Path, help="hub store folder")


def run(args: argparse.Namespace) -> int:
    from hub.errors import InputError
    from hub.io import atomic_write_text
    from hub.robots.icub import ICub, adherent_urdf
    from hub.store import HubStore
    from model_zoo.mann.commands import MAX_SECONDS, read_script
    from model_zoo.mann.inference import step_network
    from model_zoo.mann.walk import finite_walk, generate, walk_document
    from model_zoo.registry import load_checkpoint

    if args.out.suffix.lower() != ".json":
        raise InputError(f"--out must end in .json, got {args.out.name}")
    if not 0.02 <= args.seconds <= MAX_SECONDS:
        raise InputError(
            f"--seconds must be in [0.02, {MAX_SECONDS:g}] (one step of 50 Hz at least), got {args.seconds}"
        )
    script = read_script(args.commands)
    model, revision = load_checkpoint(HubStore(args.home), args.model)
    robot = ICub(adherent_urdf())
    walk = finite_walk(
        generate(step_network(model, args.network), robot, script, args.seconds, stop_rule=not args.no_stop_rule)
    )
    document = walk_document(robot, walk, model=args.model, revision=revision)
    atomic_write_text(args.out, json.dumps(document) + "\n")
    if args.bvh:
        from hub.robots.icub_bvh import write_icub_bvh

        write_icub_bvh(robot, walk.joints, walk.base_position, walk.base_quaternion, 50, args.out.with_suffix(".bvh"))
    zmp = document["zmp"]
    print(
        f"generated {args.seconds:g} s ({document['frames']} frames at 50 Hz): {len(walk.footsteps)} footsteps, "
        f"travelled {float(((walk.base_position[-1] - walk.base_position[0])[:2] ** 2).sum() ** 0.5):.2f} m, "
        f"ZMP inside the support polygon {100 * zmp['fraction_inside']:.0f} % of the time "
        f"(worst {zmp['worst_excursion_cm']} cm out) -> {args.out}"
    )
    return 0


COMMANDS = (
    Command(
        name="generate",
        help="generate motion from commands (iCub walking, ADHERENT)",
        description=__doc__,
        add_arguments=_add_arguments,
        run=run,
    ),
)
