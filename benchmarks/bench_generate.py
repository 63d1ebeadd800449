"""Joypad-driven iCub walking: 60 s generated offline, and the live stream's tick with 8 sessions.

Goals (issues 20, 36): 60 s of walking offline in under 0.2 s on one core (the paper's 3 ms a step would take 9 s);
the live stream's tick (one batched step of 8 sessions: their inputs, one network call, their outputs and footsteps)
p99 under 5 ms at 50 Hz. One thread; the store's ``motionhub/mann-icub``. Offline with each network step
(``inference.step_network``: numpy float32, ONNX Runtime float32, ONNX Runtime int8 weights), the int8 walk's
difference from the float32 one, and a step's parts (input, network, output) for the numpy step.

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
    from model_zoo.mann.inference import step_network
    from model_zoo.mann.modeling import load_model
    from model_zoo.mann.service import LiveWalk, load_walk_model, update_live
    from model_zoo.mann.walk import generate
    from model_zoo.registry import Served

    torch.set_num_threads(1)
    path = HubStore(args.home).model_dir("motionhub/mann-icub")
    start = time.perf_counter()
    model = load_walk_model(path)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, one thread")
    print(
        f"checkpoint loaded and one step walked (the kernels compiled or read from cache): {time.perf_counter() - start:.2f} s"
    )
    script = course_script()
    checkpoint = load_model(path)
    networks = {name: step_network(checkpoint, name) for name in ("numpy", "onnx", "onnx-int8")}
    runs, walks = {name: [] for name in networks}, {}
    for _ in range(5):  # interleaved, so that the machine's drift falls on all alike
        for name, net in networks.items():
            start = time.perf_counter()
            walks[name] = generate(net, model.robot, script, 60.0)
            runs[name].append(time.perf_counter() - start)
    for name, times in runs.items():
        print(
            f"60 s of walking offline (the first 60 s of the eval course, 3,000 steps), {name} step: median "
            f"{np.median(times):.3f} s, {1e3 * np.median(times) / 3000:.3f} ms a step   [goal < 0.2 s; paper 9 s]"
        )
    reference, int8 = walks["numpy"], walks["onnx-int8"]
    print(
        f"int8 against float32 over the 60 s: joints differ by {np.degrees(np.abs(int8.joints - reference.joints)).mean():.2f} "
        f"deg on average, the base ends {np.linalg.norm(int8.base_position[-1] - reference.base_position[-1]):.2f} m apart; "
        f"onnx float32 against numpy: {np.abs(walks['onnx'].joints - reference.joints).max():.1e} rad at most"
    )
    _step_parts(model)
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


def _step_parts(model) -> None:
    """Median microseconds of a step's input (``prepare``), network call and output (``apply``), numpy step."""
    from model_zoo.mann.generator import WalkGenerator
    from model_zoo.mann.joypad import WalkCommand

    g, parts = WalkGenerator(model.net, model.robot), np.zeros((1000, 3))
    for k in range(1100):
        command = WalkCommand((0.0, -1.0) if k % 400 < 300 else (0.0, 0.0))
        t0 = time.perf_counter()
        x = g.prepare(command)
        t1 = time.perf_counter()
        y, omega = model.net.predict(x)
        t2 = time.perf_counter()
        g.apply(y, omega)
        if k >= 100:
            parts[k - 100] = t1 - t0, t2 - t1, time.perf_counter() - t2
    prepare, network, apply = 1e6 * np.median(parts, axis=0)
    print(f"a step's parts (numpy): input {prepare:.1f} us, network {network:.1f} us, output {apply:.1f} us")


if __name__ == "__main__":
    main()
