"""``motionhub lift DIR_OR_GLOB --out-dir OUT [--ray [ADDRESS]]``: every keypoint file of a folder (or of a glob)
tracked, lifted and, with ``--robot``, retargeted, one ``OUT/<name>.json`` per input (the document of ``motionhub lift
FILE --out X.json``, with ``robot`` as ``POST /v1/lift`` gives it).

The batch itself (resumable, atomic outputs, failures reported, in this process or over Ray) is ``hub.batch``; what
is the lifter's is the worker: a ``LiftWorker`` loads the checkpoint once (in each Ray actor, not once per file) and
lifts job after job.
"""

from __future__ import annotations

import json
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from hub.batch import FileJob, plan_jobs
from hub.io import atomic_write_text
from model_zoo.lifting.cameras import UserCamera

__all__ = ["KEYPOINT_SUFFIXES", "LiftOptions", "LiftWorker", "lift_jobs", "lift_worker"]

KEYPOINT_SUFFIXES = (".csv", ".json", ".h5", ".hdf5")  # DeepLabCut CSV / H5, BADJA JSON, T-LEAP CSV, JSON keypoints


@dataclass(frozen=True)
class LiftOptions:
    """What every file of a batch shares: the video's frame size and rate, the keypoint map, the robot (None: none),
    the camera (None: the default guess)."""

    image_size: tuple[float, float] | None
    fps: float = 30.0
    keypoint_map: str | None = None
    robot: str | None = None
    leg_order: str = "FL_FR_RL_RR"
    camera: UserCamera | None = None


def lift_jobs(inputs: str | Path, out_dir: Path) -> list[FileJob]:
    """The keypoint files of a folder, a glob or one file, each to ``OUT/<stem>.json``."""
    return plan_jobs(inputs, out_dir, KEYPOINT_SUFFIXES, ".json", "keypoint file")


class LiftWorker:
    """A lifting checkpoint loaded once, lifting one job after another.

    The network runs on one CPU thread, in this process as in a Ray actor: torch's results depend on its thread count
    in the last float32 bit (which moves a written 5th decimal), so one thread everywhere makes a Ray batch write
    what the serial batch writes; and a batch's parallelism is its workers, one per core.
    """

    def __init__(self, home: Path | None, model: str, options: LiftOptions) -> None:
        from hub.store import HubStore
        from model_zoo.registry import load_checkpoint

        self.options = options
        self.model, self.revision = load_checkpoint(HubStore(home), model)

    def __call__(self, job: FileJob) -> dict:
        """Lift ``job.source`` into ``job.out`` (whole or not at all); what it made of it."""
        from hub.robots.quadruped_retarget import DogKeypoints, retargeter, robot_motion_document
        from model_zoo.lifting.pipeline import lift_file

        o = self.options
        with one_thread():
            lifted = lift_file(self.model, job.source, o.image_size, o.fps, o.keypoint_map, camera=o.camera)
        document = lifted.document()
        if o.robot is not None:
            dog = DogKeypoints.from_positions(lifted.names, lifted.joints_world, lifted.fps)
            document["robot"] = robot_motion_document(retargeter(o.robot).retarget(dog), o.leg_order)
        atomic_write_text(job.out, json.dumps(document) + "\n")
        return {"file": str(job.source), "out": str(job.out), "frames": len(lifted.raw)}


@contextmanager
def one_thread():
    """torch on one intra-op thread for the block (the caller's count restored after)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def lift_worker(home: Path | None, model: str, options: LiftOptions):
    """The worker factory ``hub.batch.run_batch`` sends to each worker (the home resolved here, where the user is)."""
    return partial(LiftWorker, None if home is None else Path(home).resolve(), model, options)
