"""Joypad-driven iCub walking: 60 s generated offline, and the live stream's tick with 8 sessions.

Goals (issue 20): 60 s of walking offline in under 0.2 s on one core (the paper's 3 ms a step would take 9 s); the
live stream's tick (one batched step of 8 sessions: their inputs, one network call, their outputs and footsteps)
p99 under 5 ms at 50 Hz. One thread; the store's ``motionhub/mann-icub``.

    python benchmarks/bench_generate.py --home STORE
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--home", type=Path, required=True)
    ap.add_argument("--ticks", type=int, default=1000)
    args = ap.parse_args()
    import torch

    from eval.suites.mann_joypad import COURSE_S, course_script
    from hub.store import HubStore
    from model_zoo.mann.features import DT
    from model_zoo.mann.service import LiveWalk, load_walk_model, update_live
    from model_zoo.mann.walk import generate
    from model_zoo.registry import Served

    torch.set_num_threads(1)
    path = HubStore(args.home).model_dir("motionhub/mann-icub")
    model = load_walk_model(path)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, one thread")
    script = course_script()
    runs = []
    for _ in range(3):
        start = time.perf_counter()
        generate(model.net, model.robot, script, 60.0)
        runs.append(time.perf_counter() - start)
    print(
        f"60 s of walking offline (the first 60 s of the eval course, 3,000 steps): median {np.median(runs):.3f} s, "
        f"{1e3 * np.median(runs) / 3000:.3f} ms a step   [goal < 0.2 s; paper 3 ms a step, 9 s]"
    )
    served = Served("motionhub/mann-icub", "bench", model)
    sessions = [LiveWalk(served) for _ in range(8)]
    sticks = [[0, -1], [1, 0], [0, 1], [-1, 0], [0, -1], [0.7, -0.7], [0, -1], [0, 0]]
    ticks = []
    for k in range(args.ticks + 50):
        for s, stick in zip(sessions, sticks):
            s.push({"t": k * DT, "motion": stick})
        start = time.perf_counter()
        update_live(sessions)
        if k >= 50:
            ticks.append(time.perf_counter() - start)
    ticks_ms = 1e3 * np.array(ticks)
    print(
        f"live tick, 8 sessions in one batch ({args.ticks} ticks after 50 warm-up): p50 {np.percentile(ticks_ms, 50):.2f} ms, "
        f"p99 {np.percentile(ticks_ms, 99):.2f} ms, max {ticks_ms.max():.2f} ms   [goal p99 < 5 ms; a tick is 20 ms at 50 Hz]"
    )
    net, x = model.net, np.stack([s.generator.prepare(s.command) for s in sessions])
    for name, call in (("one step", lambda: net.predict(x[0])), ("8 in a batch", lambda: net.predict_batch(x))):
        times = []
        for _ in range(500):
            start = time.perf_counter()
            call()
            times.append(time.perf_counter() - start)
        print(f"network alone, {name}: median {1e6 * np.median(times):.0f} us")
    print(f"(course of the eval suite: {COURSE_S:g} s)")


if __name__ == "__main__":
    main()
