"""A folder of input files, one output each: ``motionhub lift DIR --out-dir OUT`` and ``motionhub retarget DIR
--out-dir OUT``, in this process or over Ray (``hub.distributed``).

The work is a list of ``FileJob`` (input, output) and a worker factory whose worker turns one job's input into its
output; ``run_batch`` runs the jobs not done yet. Each output is written whole or not at all (``hub.io.atomic_path``;
what a killed worker leaves of its temporary file is removed when the batch ends); an input whose output exists and is
newer is skipped, so a rerun after a kill goes on where it stopped; one bad file does not stop the others: each
failure is kept with the file and the error's message, in the summary and in ``OUT/summary.json``.

Output names: ``<stem><suffix>`` (a ``.gz`` dropped first); where two inputs share a stem (``a.csv`` and ``a.h5``),
``<name><suffix>`` for both.
"""

from __future__ import annotations

import glob
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hub.distributed import IN_PROCESS, Done, Runner, ordered_map
from hub.errors import InputError
from hub.io import atomic_write_text

__all__ = ["FileJob", "BatchSummary", "plan_jobs", "run_batch", "write_summary", "report", "SUMMARY_FILE"]

SUMMARY_FILE = "summary.json"


@dataclass(frozen=True)
class FileJob:
    """One input file and the output it becomes."""

    source: Path
    out: Path

    def done(self) -> bool:
        """Whether the output is there and newer than the input (a rerun skips it)."""
        return self.out.is_file() and self.out.stat().st_mtime_ns >= self.source.stat().st_mtime_ns


@dataclass
class BatchSummary:
    """What a batch did: files written, skipped (done before), failed (file and message), and its wall time."""

    inputs: int = 0
    written: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[dict] = field(default_factory=list)
    seconds: float = 0.0
    runner: str = ""
    workers: list[str] = field(default_factory=list)

    def line(self, verb: str) -> str:
        return (
            f"{self.inputs} inputs: {len(self.written)} {verb}, {len(self.skipped)} already done, "
            f"{len(self.failed)} failed, in {self.seconds:.1f} s {self.runner} ({len(self.workers)} workers)"
        )


def _stem(path: Path) -> str:
    return Path(path.stem).stem if path.suffix.lower() == ".gz" else path.stem


def plan_jobs(
    inputs: str | Path, out_dir: Path, suffixes: Sequence[str], out_suffix: str, what: str = "input file"
) -> list[FileJob]:
    """The jobs of a folder (its files ending in one of ``suffixes``, not its subfolders), a glob or one file,
    sorted by path, each writing ``OUT/<stem><out_suffix>``.

    Raises:
        InputError: nothing matches, naming what was given and the suffixes looked for.
    """
    given = Path(inputs)
    if given.is_dir():
        sources = [p for p in given.iterdir() if p.is_file() and p.name.lower().endswith(tuple(suffixes))]
    elif given.is_file():
        sources = [given]
    else:
        sources = [Path(p) for p in glob.glob(str(inputs)) if Path(p).is_file()]
    sources = sorted({p for p in sources if p.resolve().parent != out_dir.resolve()})  # not the batch's own outputs
    if not sources:
        raise InputError(f"{inputs}: no {what} ({', '.join(suffixes)}) there or matching it")
    stems = [_stem(p) for p in sources]
    return [FileJob(p, out_dir / f"{s if stems.count(s) == 1 else p.name}{out_suffix}") for p, s in zip(sources, stems)]


@dataclass(frozen=True)
class _Guarded:
    """A worker factory whose worker returns ``{"error": message}`` instead of raising (one bad file of a thousand must
    not end the batch; it is reported)."""

    make_worker: Callable[[], Callable[[FileJob], dict]]

    def __call__(self) -> Callable[[FileJob], dict]:
        worker = self.make_worker()

        def attempt(job: FileJob) -> dict:
            try:
                return worker(job)
            except Exception as exc:  # noqa: BLE001 (see the class docstring)
                return {"error": f"{type(exc).__name__}: {exc}"}

        return attempt


def run_batch(
    jobs: list[FileJob],
    make_worker: Callable[[], Callable[[FileJob], dict]],
    runner: Runner = IN_PROCESS,
    *,
    desc: str = "files",
    on_done: Done | None = None,
) -> BatchSummary:
    """Every job not done yet, on ``runner``'s workers (none made when all are done), with a progress bar (files,
    throughput, ETA) fed from the workers' completions; ``on_done`` is called after the bar's update."""
    from tqdm import tqdm

    start, summary = time.perf_counter(), BatchSummary(inputs=len(jobs), runner=runner.describe())
    todo = [j for j in jobs if not j.done()]
    summary.skipped = [str(j.source) for j in jobs if j not in todo]
    workers: set[str] = set()
    with tqdm(total=len(todo), desc=desc, unit="file", disable=None) as bar:

        def done(index, result, worker) -> None:
            bar.update()
            workers.add(f"{worker.node}:{worker.pid}")
            if on_done is not None:
                on_done(index, result, worker)

        for job, result in zip(todo, ordered_map(_Guarded(make_worker), todo, runner, done)):
            if "error" in result:
                summary.failed.append({"file": str(job.source), "error": result["error"]})
            else:
                summary.written.append(str(job.source))
    _remove_partial(jobs)
    summary.workers = sorted(workers)
    summary.seconds = time.perf_counter() - start
    return summary


def _remove_partial(jobs: list[FileJob]) -> None:
    """The temporary files of ``hub.io.atomic_path`` a killed worker left beside the jobs' outputs."""
    for job in jobs:
        for leftover in job.out.parent.glob(f".{glob.escape(job.out.name)}.*.tmp"):
            leftover.unlink(missing_ok=True)


def write_summary(out_dir: Path, summary: BatchSummary) -> Path:
    """``OUT/summary.json``: the batch's ``BatchSummary``."""
    path = out_dir / SUMMARY_FILE
    atomic_write_text(path, json.dumps(asdict(summary), indent=1) + "\n")
    return path


def report(out_dir: Path, summary: BatchSummary, verb: str) -> int:
    """``OUT/summary.json`` written, the summary and each failure printed; the command's exit status (1: any failed)."""
    path = write_summary(out_dir, summary)
    print(f"{summary.line(verb)} -> {out_dir} ({path.name})")
    for failure in summary.failed:
        print(f"failed: {failure['file']}: {failure['error']}")
    return 1 if summary.failed else 0
