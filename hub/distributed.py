"""Batch work fanned out: in this process, or over Ray (a local Ray started here, or a cluster).

A batch is a list of items and a worker factory: ``make_worker()`` builds a worker (a model loaded, a robot's
kinematics built), a callable ``item -> result``; ``ordered_map`` calls it on every item and yields the results in the
order of the items, whatever order they finish in, so that what is written from them is what the serial run writes.
The factory is what travels to the workers (cloudpickle), so the heavy state is built once per worker, never per item.

- ``Runner()`` (the default): one worker in this process.
- ``Runner("local", workers=N)``: a Ray started in this process on this machine (N actors, default its CPUs).
- ``Runner("HOST:6379")``: a running Ray cluster (``ray start --head`` on one machine, ``ray start --address
  HOST:6379`` on the others); every machine needs motionhub installed and the inputs and outputs at the same paths
  (a shared file system): a worker reads its inputs and writes its outputs where the driver names them, so nothing
  large travels through the driver except what it writes itself (a dataset's episodes).

Over Ray each worker is an actor (one CPU) holding what the factory built; every actor has two items in flight so that
it never waits on the driver. An actor whose process dies (killed, out of memory, its node lost) is restarted by Ray
and its items are sent again (``max_restarts``, ``max_task_retries``); an item's own exception is not retried: it is
raised here as the exception it was. Ray is an optional extra (``pip install -e ".[ray]"``), imported only here and
only when a ``Runner`` names it.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from typing import Any

from hub.errors import InputError

__all__ = [
    "IN_PROCESS",
    "Done",
    "Runner",
    "WorkerInfo",
    "ordered_map",
    "ray_connection",
    "add_runner_arguments",
    "runner_from_args",
]

IN_FLIGHT = 2  # items queued on each actor
RESTARTS = 3  # Ray restarts of a dead actor, and retries of the items it held


@dataclass(frozen=True)
class Runner:
    """Where a batch runs: ``address`` None (this process), ``"local"`` (a Ray started here) or a cluster address."""

    address: str | None = None
    workers: int | None = None

    @property
    def uses_ray(self) -> bool:
        return self.address is not None

    def describe(self) -> str:
        if not self.uses_ray:
            return "in this process"
        return "on a local Ray" if self.address == "local" else f"on the Ray cluster at {self.address}"


@dataclass(frozen=True)
class WorkerInfo:
    """Which worker did an item: its process id and its Ray node (``"local"`` in this process)."""

    pid: int
    node: str


IN_PROCESS = Runner()
Done = Callable[[int, Any, WorkerInfo], None]


def ordered_map(
    make_worker: Callable[[], Callable[[Any], Any]],
    items: Sequence[Any],
    runner: Runner = IN_PROCESS,
    on_done: Done | None = None,
) -> Iterator[Any]:
    """``make_worker()(item)`` for every item, results in the order of ``items``; ``on_done(index, result, worker)``
    as each finishes (a progress bar). No worker is made when there are no items."""
    if not items:
        return iter(())
    if runner.uses_ray:
        return _ray_map(make_worker, items, runner, on_done or _ignore)
    return _serial_map(make_worker, items, on_done or _ignore)


def _ignore(index: int, result: Any, worker: WorkerInfo) -> None:
    pass


def _serial_map(make_worker, items, on_done: Done) -> Iterator[Any]:
    worker, here = make_worker(), WorkerInfo(os.getpid(), "local")
    for index, item in enumerate(items):
        result = worker(item)
        on_done(index, result, here)
        yield result


def _import_ray():
    try:
        import ray
    except ImportError:
        raise InputError(
            'Ray is not installed: pip install -e ".[ray]" (or pip install "ray==2.61.0"), or leave out --ray'
        ) from None
    return ray


@contextmanager
def ray_connection(runner: Runner):
    """Ray connected for the block: a local Ray started (and stopped after) or the cluster joined (and left after);
    an already connected Ray is used as it is."""
    ray = _import_ray()
    if ray.is_initialized():
        yield ray
        return
    local = runner.address == "local"
    try:
        ray.init(
            address=None if local else runner.address,
            num_cpus=runner.workers if local else None,
            include_dashboard=False,
            logging_level="warning",
            log_to_driver=False,
        )
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise InputError(f"--ray {runner.address}: cannot connect to Ray ({exc})") from None
    try:
        yield ray
    finally:
        ray.shutdown()


class _Worker:
    """The Ray actor: the factory's worker, or the error that making it raised (raised again on every call)."""

    def __init__(self, make_worker) -> None:
        self.error = None
        try:
            self.worker = make_worker()
        except Exception as exc:  # noqa: BLE001 (sent back with the first item: the driver raises it as it was)
            self.error = exc

    def call(self, item):
        import ray

        if self.error is not None:
            raise self.error
        return self.worker(item), WorkerInfo(os.getpid(), ray.get_runtime_context().get_node_id())


def _ray_map(make_worker, items, runner: Runner, on_done: Done) -> Iterator[Any]:
    """Ray connected, the actors started and the first items sent now (the actors boot while the caller goes on:
    a build imports its writer meanwhile); the results as they are drawn from the iterator returned, which leaves
    Ray when it ends."""
    stack = ExitStack()
    ray = stack.enter_context(ray_connection(runner))
    try:
        count = runner.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        actor = ray.remote(num_cpus=1, max_restarts=RESTARTS, max_task_retries=RESTARTS)(_Worker)
        actors = [actor.remote(make_worker) for _ in range(min(count, len(items)))]
        pending: dict = {}
        for k in range(min(len(items), IN_FLIGHT * len(actors))):
            to = actors[k % len(actors)]
            pending[to.call.remote(items[k])] = (k, to)
    except BaseException:
        stack.close()
        raise
    return _ray_results(ray, stack, actors, pending, items, on_done)


def _ray_results(ray, stack: ExitStack, actors, pending: dict, items, on_done: Done) -> Iterator[Any]:
    """Each finished item's result, in the items' order; a freed actor gets the next item."""
    results, sent, emitted = {}, len(pending), 0
    try:
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            index, by = pending.pop(ref)
            try:
                result, info = ray.get(ref)
            except ray.exceptions.RayTaskError as exc:
                raise exc.cause from None
            on_done(index, result, info)
            results[index] = result
            if sent < len(items):
                pending[by.call.remote(items[sent])] = (sent, by)
                sent += 1
            while emitted in results:
                yield results.pop(emitted)
                emitted += 1
    finally:
        for a in actors:
            ray.kill(a)
        stack.close()


def add_runner_arguments(parser: argparse.ArgumentParser) -> None:
    """``--ray [ADDRESS]`` and ``--workers N`` (``Runner``)."""
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="run on Ray: alone, a Ray started here on all CPUs; with HOST:PORT, that cluster (needs the [ray] extra)",
    )
    parser.add_argument("--workers", type=int, help="with --ray: how many workers (default: one per CPU)")


def runner_from_args(args: argparse.Namespace) -> Runner:
    """The ``Runner`` of ``--ray`` / ``--workers``."""
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    if args.workers is not None and args.ray is None:
        raise InputError("--workers goes with --ray (without it the work runs in this process)")
    return Runner(args.ray, args.workers)
