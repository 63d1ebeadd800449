"""MANN speed: one generation step at batch 1 (torch, numpy, ONNX Runtime) and training samples/s.

    python benchmarks/bench_mann.py [--home ~/.cache/motionhub]

The store's ``motionhub/mann-icub`` (any preset: the architecture is the same) on a real held-out input of
icub-retargets; a step is one network call from physical x (137) to physical y (103) and the blending coefficients,
one thread, median of 2000 after 200 warm-up calls. Training: the budget preset's optimiser steps (batch 32, fused
AdamW) on the real training split, samples/s over 300 steps.

Goals (issue 19): a step at batch 1 under 0.1 ms (the paper: 3 ms); the budget preset trains in under 20 minutes.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from hub.store import HubStore  # noqa: E402
from model_zoo.mann.configuration import MannConfig  # noqa: E402
from model_zoo.mann.data import load_episodes, split_samples  # noqa: E402
from model_zoo.mann.inference import NumpyMANN, export_onnx  # noqa: E402
from model_zoo.registry import load_checkpoint  # noqa: E402


def median_us(fn, n: int = 2000, warm: int = 200) -> float:
    for _ in range(warm):
        fn()
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e6 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--home", type=Path)
    args = parser.parse_args()
    torch.set_num_threads(1)
    store = HubStore(args.home)
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, torch {torch.__version__}"
    )
    print(f"command: python benchmarks/bench_mann.py --home {store.root}")
    model, revision = load_checkpoint(store, "motionhub/mann-icub")
    episodes = load_episodes(store.existing_dataset_dir("motionhub/icub-retargets"))
    train, test = split_samples(episodes, MannConfig.from_dict(model.config))
    x = test.x[0].astype(np.float32)
    xt = torch.as_tensor(x[None])
    with torch.inference_mode():
        torch_us = median_us(lambda: model.predict(xt))
    net = NumpyMANN(model)
    numpy_us = median_us(lambda: net.predict(x))
    import onnxruntime

    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    path = export_onnx(model, Path("/tmp/motionhub-bench-mann.onnx"))
    session = onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    onnx_us = median_us(lambda: session.run(None, {"x": x[None]}))
    print(f"model motionhub/mann-icub {revision[:12]}: {sum(p.numel() for p in model.parameters())} parameters")
    print(
        f"one step at batch 1, one thread (median of 2000): torch {torch_us:.1f} us, numpy {numpy_us:.1f} us, ONNX Runtime {onnx_us:.1f} us   [goal < 100 us; paper 3 ms]"
    )
    cfg = MannConfig.from_dict({**model.config, "dropout": 0.3})
    torch.set_num_threads(os.cpu_count() or 1)
    from model_zoo.mann.modeling import MANN

    fresh = MANN(cfg.to_dict()).train()
    opt = torch.optim.AdamW(fresh.parameters(), lr=cfg.learning_rate, fused=True)
    xs, ys = torch.as_tensor(train.x, dtype=torch.float32), torch.as_tensor(train.y, dtype=torch.float32)
    rng = np.random.default_rng(0)
    start, steps = time.perf_counter(), 300
    for _ in range(steps):
        idx = torch.as_tensor(rng.integers(0, len(xs), cfg.batch_size))
        loss = ((fresh(xs[idx])[0] - ys[idx]) ** 2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    rate = steps * cfg.batch_size / (time.perf_counter() - start)
    epochs = {"budget": 30, "paper": 150}
    estimate = ", ".join(f"{p} ({e} epochs) about {e * len(train) / rate / 60:.1f} min" for p, e in epochs.items())
    print(
        f"training, batch {cfg.batch_size}, {os.cpu_count()} threads: {rate:.0f} samples/s on {len(train)} training samples; {estimate}"
    )


if __name__ == "__main__":
    main()
