"""``motionhub lift DIR_OR_GLOB --out-dir OUT``: every keypoint file of a folder (or of a glob) tracked, lifted and,
with ``--robot``, retargeted, one ``OUT/<name>.json`` per input (the document of ``motionhub lift FILE --out
X.json``, with ``robot`` as ``POST /v1/lift`` gives it).

The work is a list of ``LiftJob`` (input, output) and a ``LiftWorker`` that loads the checkpoint once and lifts job
after job; ``run_batch`` runs the jobs on one worker in this process (a distributed runner gives each of its workers
one ``LiftWorker``: the worker is the unit that holds a model). Each output is written whole or not at all
(``hub.io.atomic_write_text``); an input whose output exists and is newer is skipped, so a rerun after a kill goes on
where it stopped; one bad file does not stop the others: each failure is kept with the file and the error's message,
in the summary printed at the end and in ``OUT/summary.json``.

Output names: ``<stem>.json``; where two inputs share a stem (``a.csv`` and ``a.h5``), ``<name>.json`` for both.
"""

from __future__ import annotations

import glob
import json
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hub.errors import InputError
from hub.io import atomic_write_text

__all__ = ["KEYPOINT_SUFFIXES", "LiftJob", "LiftOptions", "LiftWorker", "BatchSummary", "plan_jobs", "run_batch"]

KEYPOINT_SUFFIXES = (".csv", ".json", ".h5", ".hdf5")  # DeepLabCut CSV / H5, BADJA JSON, T-LEAP CSV, JSON keypoints
SUMMARY_FILE = "summary.json"


@dataclass(frozen=True)
class LiftJob:
    """One input keypoint file and the JSON it becomes."""

    source: Path
    out: Path

    def done(self) -> bool:
        """Whether the output is there and newer than the input (a rerun skips it)."""
        return self.out.is_file() and self.out.stat().st_mtime_ns >= self.source.stat().st_mtime_ns


@dataclass(frozen=True)
class LiftOptions:
    """What every file of a batch shares: the video's frame size and rate, the keypoint map, the robot (None: none)."""

    image_size: tuple[float, float] | None
    fps: float = 30.0
    keypoint_map: str | None = None
    robot: str | None = None
    leg_order: str = "FL_FR_RL_RR"


@dataclass
class BatchSummary:
    """What a batch did: files written, skipped (done before), failed (file and message), and its wall time."""

    inputs: int = 0
    written: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[dict] = field(default_factory=list)
    seconds: float = 0.0

    def line(self) -> str:
        return (
            f"{self.inputs} inputs: {len(self.written)} lifted, {len(self.skipped)} already done, "
            f"{len(self.failed)} failed, in {self.seconds:.1f} s"
        )


def plan_jobs(inputs: str | Path, out_dir: Path) -> list[LiftJob]:
    """The jobs of a folder (its keypoint files, not its subfolders), a glob or one file, sorted by path.

    Raises:
        InputError: nothing matches, naming what was given and the suffixes looked for.
    """
    given = Path(inputs)
    if given.is_dir():
        sources = [p for p in given.iterdir() if p.is_file() and p.suffix.lower() in KEYPOINT_SUFFIXES]
    elif given.is_file():
        sources = [given]
    else:
        sources = [Path(p) for p in glob.glob(str(inputs)) if Path(p).is_file()]
    sources = sorted({p for p in sources if p.resolve().parent != out_dir.resolve()})  # not the batch's own outputs
    if not sources:
        raise InputError(f"{inputs}: no keypoint file ({', '.join(KEYPOINT_SUFFIXES)}) there or matching it")
    stems = [p.stem for p in sources]
    return [LiftJob(p, out_dir / (f"{p.stem}.json" if stems.count(p.stem) == 1 else f"{p.name}.json")) for p in sources]


class LiftWorker:
    """A lifting checkpoint loaded once, lifting one job after another (``lift``)."""

    def __init__(self, home: Path | None, model: str, options: LiftOptions) -> None:
        from hub.store import HubStore
        from model_zoo.registry import load_checkpoint

        self.options = options
        self.model, self.revision = load_checkpoint(HubStore(home), model)

    def lift(self, job: LiftJob) -> dict:
        """Lift ``job.source`` into ``job.out`` (whole or not at all); what it made of it."""
        from hub.robots.quadruped_retarget import DogKeypoints, retargeter, robot_motion_document
        from model_zoo.lifting.pipeline import lift_file

        o = self.options
        lifted = lift_file(self.model, job.source, o.image_size, o.fps, o.keypoint_map)
        document = lifted.document()
        if o.robot is not None:
            dog = DogKeypoints.from_positions(lifted.names, lifted.joints_world, lifted.fps)
            document["robot"] = robot_motion_document(retargeter(o.robot).retarget(dog), o.leg_order)
        atomic_write_text(job.out, json.dumps(document) + "\n")
        return {"file": str(job.source), "out": str(job.out), "frames": len(lifted.raw)}


def run_batch(
    jobs: list[LiftJob], worker: Callable[[], LiftWorker], progress: Callable[[Iterable], Iterable] = iter
) -> BatchSummary:
    """Every job not done yet, on one worker made when the first is due (none when all are done); ``progress`` wraps
    the jobs to lift (a tqdm bar). A job's failure is kept with its message and the next goes on."""
    start, summary = time.perf_counter(), BatchSummary(inputs=len(jobs))
    todo = [j for j in jobs if not j.done()]
    summary.skipped = [str(j.source) for j in jobs if j not in todo]
    lifter = worker() if todo else None
    for job in progress(todo):
        try:
            lifter.lift(job)
            summary.written.append(str(job.source))
        except Exception as exc:  # noqa: BLE001 (one bad file of a thousand must not end the batch; it is reported)
            summary.failed.append({"file": str(job.source), "error": f"{type(exc).__name__}: {exc}"})
    summary.seconds = time.perf_counter() - start
    return summary


def write_summary(out_dir: Path, summary: BatchSummary) -> Path:
    """``OUT/summary.json``: the batch's ``BatchSummary``."""
    path = out_dir / SUMMARY_FILE
    atomic_write_text(path, json.dumps(asdict(summary), indent=1) + "\n")
    return path
