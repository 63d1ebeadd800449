"""``motionhub lift FILE --image-size W H --out OUT.json|OUT.csv``: a video's 2D keypoints tracked and lifted to 3D;
``motionhub lift DIR_OR_GLOB --image-size W H --out-dir OUT [--robot aliengo|a1|go1]``: every keypoint file of a
folder, one OUT/<name>.json each (``model_zoo.lifting.batch``: the checkpoint loaded once, a rerun skips what is
done, a bad file is reported in OUT/summary.json and the others go on; exit status 1 when any failed).

FILE is a DeepLabCut CSV / H5, a BADJA JSON or a T-LEAP CSV. The body parts are mapped onto the 16-point video-dog
set by the shipped map that covers most of them, or by ``--keypoint-map`` (a shipped map's name, or your JSON file
``{"map": {"front_left_paw": "<your body part>", ...}}``; names in model_zoo/lifting/keypoints/video_dog.json).

The camera: ``--focal-px F`` (from a calibration, e.g. a DeepLabCut project's) or ``--fov-deg A`` (the horizontal
field of view, e.g. a phone's spec sheet), ``--principal-point CX CY`` (default the image centre). Without them the
lifter assumes a 60 degree field of view and knows that it is a guess; the depth and the root are then less sure
(model_zoo/lifting/README.md says by how much).

OUT.json holds names, fps, keypoints_2d_raw and keypoints_2d_tracked (T, J, 2) px, joints_3d_camera (T, J, 3) m
(OpenCV camera frame), root_camera (T, 3) m, joints_3d_world (Z up, the ground estimated from the paws),
confidence (T, J), frame_confidence (T,: low where a frame rests on few keypoints), the camera used, and the
tracking, bone-length and ground figures. OUT.csv holds the world joints
(frame,time_s,<name>_x,_y,_z). With ``--truth T.json`` (joints_3d_camera of the same clip) the MPJPE is printed.

Example:
    motionhub lift ../shared/data/video2d/badja/joint_annotations/rs_dog.json --image-size 1280 720 --out dog.json
    motionhub lift dog_DLC.csv --image-size 1920 1080 --fov-deg 69 --fps 60 --out dog.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hub.distributed import add_runner_arguments
from hub.metrics import mpjpe
from model_zoo.registry import Command

__all__ = ["COMMANDS"]


def _add_arguments(cmd: argparse.ArgumentParser) -> None:
    cmd.add_argument(
        "file", help="DeepLabCut .csv/.h5, BADJA .json or T-LEAP .csv; with --out-dir, a folder or a glob of them"
    )
    cmd.add_argument(
        "--image-size", type=float, nargs=2, metavar=("W", "H"), help="video frame size in pixels (required)"
    )
    cmd.add_argument("--fps", type=float, default=30.0, help="the video's frame rate (default 30)")
    camera = cmd.add_mutually_exclusive_group()
    camera.add_argument("--focal-px", type=float, metavar="F", help="the camera's focal length in pixels")
    camera.add_argument("--fov-deg", type=float, metavar="A", help="the camera's horizontal field of view, degrees")
    cmd.add_argument(
        "--principal-point", type=float, nargs=2, metavar=("CX", "CY"), help="in pixels (default: the image centre)"
    )
    cmd.add_argument(
        "--keypoint-map", help="a shipped map name or a JSON map file (default: guessed from the body parts)"
    )
    cmd.add_argument("--model", default="motionhub/lifting-stgnet", help="lifting checkpoint in the store")
    cmd.add_argument("--out", type=Path, help="OUT.json (everything) or OUT.csv (world joints)")
    cmd.add_argument("--out-dir", type=Path, help="a folder: lift every input FILE names, one OUT-DIR/<name>.json each")
    cmd.add_argument(
        "--robot", choices=("aliengo", "a1", "go1", "none"), default="none", help="with --out-dir: retarget onto it"
    )
    cmd.add_argument("--truth", type=Path, help="a JSON with the clip's true joints_3d_camera: print the MPJPE")
    cmd.add_argument("--home", type=Path, help="hub store folder")
    add_runner_arguments(cmd)  # with --out-dir


def _write_csv(lifted, path: Path) -> None:
    from hub.io import atomic_write_text

    header = ["frame", "time_s"] + [f"{n}_{a}" for n in lifted.names for a in "xyz"]
    rows = [",".join(header)]
    for k, frame in enumerate(lifted.joints_world.reshape(len(lifted.joints_world), -1)):
        rows.append(f"{k},{k / lifted.fps:.6f}," + ",".join(f"{v:.6f}" for v in frame))
    atomic_write_text(path, "\n".join(rows) + "\n")


def _truth_error(lifted, path: Path) -> str:
    import numpy as np

    from hub.errors import SourceFormatError
    from model_zoo.lifting.keypoints import video_dog

    try:
        truth = np.asarray(json.loads(path.read_text())["joints_3d_camera"], dtype=np.float64)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise SourceFormatError(f"no joints_3d_camera array ({exc})", path=path, field="joints_3d_camera") from None
    if truth.shape != lifted.joints_camera.shape:
        raise SourceFormatError(
            f"joints_3d_camera is {truth.shape}, the lifted clip {lifted.joints_camera.shape}",
            path=path,
            field="joints_3d_camera",
        )
    r = video_dog().root
    error = mpjpe(lifted.joints_camera, truth, root=r) * 1000
    root = np.linalg.norm(lifted.root_camera - truth[:, r], axis=-1).mean() * 100
    return f"against {path.name}: MPJPE {error:.1f} mm (root-relative), root error {root:.1f} cm"


def run(args: argparse.Namespace) -> int:
    from hub.errors import InputError
    from hub.io import atomic_write_text
    from hub.store import HubStore
    from model_zoo.lifting.cameras import user_camera
    from model_zoo.lifting.pipeline import lift_keypoints, read_mapped
    from model_zoo.lifting.tracking import TrackerConfig
    from model_zoo.registry import load_checkpoint

    if (args.out is None) == (args.out_dir is None):
        raise InputError("give --out OUT.json|OUT.csv for one file or --out-dir DIR for a folder or a glob")
    size = tuple(args.image_size) if args.image_size else None
    camera = None
    if size is not None:  # without one read_mapped says what is missing
        camera = user_camera(size, args.focal_px, args.fov_deg, args.principal_point)
    if args.out_dir is not None:
        return _run_batch(args, size, camera)
    if args.out.suffix.lower() not in (".json", ".csv"):
        raise InputError(f"--out must end in .json or .csv, got {args.out.name}")
    if args.robot != "none":
        raise InputError("--robot goes with --out-dir (one file onto a robot: motionhub retarget, or POST /v1/lift)")
    path = Path(args.file)
    xy, likelihood, source = read_mapped(path, size, args.fps, args.keypoint_map)
    model, _ = load_checkpoint(HubStore(args.home), args.model)
    lifted = lift_keypoints(model, xy, likelihood, size, args.fps, TrackerConfig(), camera)
    lifted.summary["source"] = source
    if args.out.suffix.lower() == ".json":
        atomic_write_text(args.out, json.dumps(lifted.document()) + "\n")
    else:
        _write_csv(lifted, args.out)
    s = lifted.summary
    print(
        f"lifted {len(lifted.raw)} frames of {path.name} (map {s['source']['keypoint_map']}): "
        f"{s['tracking']['swapped_frames']} frames with swaps undone, {s['tracking']['bridged_points']} points bridged, "
        f"bone-length CV {s['bone_length_cv_mean']:.3f}, paw contact heights std {s['ground']['paw_contact_height_std_cm']:.1f} cm, "
        f"{s['frames_with_confidence_below_half']} frames of confidence < 0.5, field of view "
        f"{s['camera']['horizontal_fov_deg']:.0f} deg{'' if s['camera']['focal_given'] else ' (assumed)'} -> {args.out}"
    )
    if args.truth:
        print(_truth_error(lifted, args.truth))
    return 0


def _run_batch(args: argparse.Namespace, size, camera) -> int:
    from hub.batch import report, run_batch
    from hub.distributed import runner_from_args
    from model_zoo.lifting.batch import LiftOptions, lift_jobs, lift_worker

    runner = runner_from_args(args)
    jobs = lift_jobs(args.file, args.out_dir)
    options = LiftOptions(
        size, args.fps, args.keypoint_map, None if args.robot == "none" else args.robot, camera=camera
    )
    summary = run_batch(jobs, lift_worker(args.home, args.model, options), runner, desc="lifting")
    return report(args.out_dir, summary, "lifted")


COMMANDS = (
    Command(
        name="lift",
        help="track a video's 2D animal keypoints and lift them to 3D (Imitation from Videos)",
        description=__doc__,
        add_arguments=_add_arguments,
        run=run,
    ),
)
