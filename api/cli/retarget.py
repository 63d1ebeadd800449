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

A folder (or a glob) of motions, one ``OUT-DIR/<name>.<format>`` each, in this process or over Ray (``hub.batch``:
atomic outputs, a rerun skips what is done, a bad file reported in ``OUT-DIR/summary.json`` and the others go on,
exit status 1 when any failed):

    motionhub retarget ../shared/data/human/bandai_namco/dataset-1 --robot icub --out-dir icub/ --ray
    motionhub retarget lifted/ --robot aliengo --out-dir amp/ --out-format npz --ray HEAD:6379 --workers 64
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass, replace
from pathlib import Path

from hub.batch import FileJob
from hub.distributed import add_runner_arguments
from hub.robots.quadruped import ROBOTS

HUMANOID = "icub"
# the inputs a folder's batch takes, and the output formats, by robot (the first: the default)
INPUTS = {HUMANOID: (".bvh", ".bvh.gz", ".amc", ".json", ".csv"), "quadruped": (".bvh", ".bvh.gz", ".json", ".csv")}
OUT_FORMATS = {HUMANOID: ("csv", "json"), "quadruped": ("json", "txt", "npz")}


def add_parser(sub: argparse._SubParsersAction) -> None:
    cmd = sub.add_parser(
        "retarget",
        help="retarget a dog motion onto a robot (AMP JSON or IsaacLab npz)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmd.add_argument(
        "file",
        help="a dog BVH, or the JSON / CSV of motionhub lift; for icub a human motion; with --out-dir a folder or a glob",
    )
    cmd.add_argument("--robot", required=True, choices=[*sorted(ROBOTS), HUMANOID], help="the robot")
    cmd.add_argument("--out", type=Path, help="OUT.json / OUT.txt (AMP JSON) or OUT.npz (IsaacLab); icub: OUT.csv|json")
    cmd.add_argument("--out-dir", type=Path, help="a folder: retarget every input FILE names, one file each")
    cmd.add_argument(
        "--out-format",
        choices=sorted({f for fs in OUT_FORMATS.values() for f in fs}),
        help="with --out-dir: json, txt or npz for a quadruped (default json), csv or json for icub (default csv)",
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
    add_runner_arguments(cmd)  # with --out-dir
    cmd.set_defaults(handler=run_retarget)


@dataclass(frozen=True)
class Retarget:
    """One motion file onto the robot, written to ``out`` (its suffix says the format); what the retarget measured.
    Also a batch's worker (``hub.batch``): the robots' kinematics are built once per process and kept."""

    robot: str
    leg_order: str = "FL_FR_RL_RR"
    loop_mode: str = "Clamp"
    overrides: tuple[tuple[str, float], ...] = ()

    def file(self, source: Path, out: Path) -> dict:
        if self.robot == HUMANOID:
            return _humanoid(source, out)
        from hub.robots.quadruped import write_motion
        from hub.robots.quadruped_retarget import QuadrupedRetargetConfig, read_dog_file, retargeter

        tool = retargeter(self.robot, replace(QuadrupedRetargetConfig(), **dict(self.overrides)))
        result = tool.retarget(read_dog_file(source))
        write_motion(tool.robot, result.motion, out, leg_order=self.leg_order, loop_mode=self.loop_mode)
        return {"out": str(out), "leg_order": self.leg_order, **result.summary()}

    def __call__(self, job: FileJob) -> dict:
        return self.file(job.source, job.out)


def _humanoid(source: Path, out: Path) -> dict:
    from hub.errors import InputError
    from hub.formats import read_motion
    from hub.io import atomic_write_text
    from hub.motion import Motion
    from hub.robots.icub_retarget import icub_csv_text, icub_motion_document, icub_summary, retarget_human

    suffix = out.suffix.lower()
    if suffix not in (".csv", ".json"):
        raise InputError(f"--out for icub must end in .csv or .json, got {out.name}")
    human = read_motion(source)
    if not isinstance(human, Motion):
        raise InputError(f"{source}: a {type(human).__name__} is not a full-body human motion (give a BVH, AMC, ...)")
    result = retarget_human(human)
    text = icub_csv_text(result) if suffix == ".csv" else json.dumps(icub_motion_document(result)) + "\n"
    atomic_write_text(out, text)
    return {"out": str(out), **icub_summary(result)}


def run_retarget(args: argparse.Namespace) -> int:
    from hub.errors import InputError

    if (args.out is None) == (args.out_dir is None):
        raise InputError("give --out OUT for one file or --out-dir DIR for a folder or a glob")
    overrides = tuple((k, getattr(args, k)) for k in ("alpha", "beta") if getattr(args, k) is not None)
    tool = Retarget(args.robot, args.leg_order, args.loop_mode, overrides)
    if args.out_dir is not None:
        return _run_batch(args, tool)
    if args.ray is not None:
        raise InputError("--ray goes with --out-dir (one file runs here)")
    print(json.dumps(tool.file(Path(args.file), args.out), indent=1))
    return 0


def _run_batch(args: argparse.Namespace, tool: Retarget) -> int:
    from hub.batch import plan_jobs, report, run_batch
    from hub.distributed import runner_from_args
    from hub.errors import InputError

    kind = HUMANOID if args.robot == HUMANOID else "quadruped"
    out_format = args.out_format or OUT_FORMATS[kind][0]
    if out_format not in OUT_FORMATS[kind]:
        raise InputError(f"--out-format for {args.robot} is one of {', '.join(OUT_FORMATS[kind])}, got {out_format}")
    runner = runner_from_args(args)
    jobs = plan_jobs(args.file, args.out_dir, INPUTS[kind], f".{out_format}", "motion file")
    summary = run_batch(jobs, lambda: tool, runner, desc=f"retargeting onto {args.robot}")
    return report(args.out_dir, summary, "retargeted")
