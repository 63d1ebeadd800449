"""Dog Code speed: offline mapping on one core, and online updates with 8 concurrent WebSocket streams.

    python benchmarks/bench_dogcode.py [--home ~/.cache/motionhub] [--streams 8] [--seconds 10] [--workers 1]

Offline: 60 s of 60 fps tracker frames (a real human-vr-tracks clip, looped) mapped by the store's
``motionhub/dogcode`` (R, E^I, D^Q, D^Qrear) with one thread; median of 3. Online: ``motionhub
serve`` as its own process (``--workers``, 1 by default) and this script's asyncio client keeping ``--streams``
WebSocket sessions, each sending tracker frames at 60 Hz for ``--seconds``, first in lockstep, then
from random starts; the server reports per reply the time of its session's last 20 Hz update (from
the frame that completes a 20 fps frame to the new target: R of that frame, the networks,
grounding and planting, batched with the other sessions' due in the same pass of the event loop),
and the client times each frame's round trip; the CPU share of the server (its workers) and of this client.
Idle: one update of 1 and of 8 sessions, its stages, and the same update after 15 ms asleep.

Goals (issue 7): 60 s of 60 fps human motion mapped in under 1 s on one core; online update p99
under 10 ms, 8 concurrent streams sustained, on the 2-core development machine.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from api.readiness import wait_until_ready  # noqa: E402
from hub.datasets.frames import read_frames  # noqa: E402
from hub.rotations import matrix_to_quat, rot6d_to_matrix  # noqa: E402
from hub.skeleton import Skeleton  # noqa: E402
from hub.store import HubStore  # noqa: E402
from model_zoo.dogcode.data import resample_tracks  # noqa: E402
from model_zoo.dogcode.inference import Mapper, load_model  # noqa: E402
from model_zoo.dogcode.modeling import EncoderStream  # noqa: E402
from model_zoo.dogcode.retargeter import online_terms  # noqa: E402


def _tracks(store: HubStore, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    frames = read_frames(store.existing_dataset_dir("motionhub/human-vr-tracks"))
    rows = np.nonzero(frames["episode_index"] == 0)[0]
    t = frames["observation.trackers"][rows].reshape(len(rows), 6, 9).astype(np.float64)
    pos, rot = resample_tracks(t[..., :3], rot6d_to_matrix(t[..., 3:]), 30.0, 60.0)
    reps = int(np.ceil(seconds * 60 / len(pos)))
    n = int(seconds * 60)
    return np.concatenate([pos] * reps)[:n], np.concatenate([rot] * reps)[:n]


def offline(store: HubStore) -> None:
    model = load_model(store.model_dir("motionhub/dogcode"))
    mapper = Mapper(model, Skeleton.from_dict(model.skeleton))
    pos, rot = _tracks(store, 60.0)
    torch.set_num_threads(1)
    times = []
    with threadpool_limits(1):
        mapper.map(pos[:600], rot[:600], 60.0)
        for _ in range(3):
            start = time.perf_counter()
            dog = mapper.map(pos, rot, 60.0)
            times.append(time.perf_counter() - start)
    print(
        f"offline: 60 s of 60 fps trackers ({len(pos)} frames) -> {len(dog.poses)} dog frames at {dog.fps} fps in "
        f"{statistics.median(times):.3f} s (median of 3; runs {', '.join(f'{t:.3f}' for t in times)}), one thread   [goal < 1 s]"
    )


def idle_updates(store: HubStore) -> None:
    """One 20 Hz update of 1 and of 8 sessions together (``update_sessions``) with nothing else running, median of 140,
    its stages (median of 100 each): R of the new frame, the networks, grounding and planting; and the update after
    15 ms asleep."""
    from model_zoo.dogcode.inference import OnlineMapper

    model = load_model(store.model_dir("motionhub/dogcode"))
    mapper = Mapper(model, Skeleton.from_dict(model.skeleton))
    pos, rot = _tracks(store, 30.0)
    torch.set_num_threads(1)
    with threadpool_limits(1):
        for n in (1, 8):
            sessions = [OnlineMapper(mapper, background=False) for _ in range(n)]
            times = _timed_updates(sessions, pos, rot, range(3 * 160))
            r = [s._retargeter for s in sessions]
            stage = {"R": lambda: mapper.retargeter.retargeted([online_terms(r, pos[:n], rot[:n], [1] * n)])}
            windows = np.stack([s._front for s in sessions])
            with torch.no_grad():
                batch = torch.as_tensor(windows, dtype=torch.float32)
                streams = [
                    EncoderStream() for _ in sessions
                ]  # E^I kept between updates, as the sessions' (the timed calls move them on a frame)
                model.map_last_frame(batch, streams, [1] * n)
                stage["networks"] = lambda: model.map_last_frame(batch, streams, [s.at + 1 for s in streams])
                last = np.stack([s._target for s in sessions])
                stage["grounding"] = lambda: mapper._grounded(last)
                grounded, fk = mapper._grounded(last)
                planted = np.stack([s._planted for s in sessions])
                stage["planting"] = lambda: mapper.planter.reach(
                    grounded, mapper.planter.ground_targets(grounded, fk)[1], mapper.planter.last_weights(planted), fk
                )
                parts = {name: 1000 * statistics.median(_timed(fn) for _ in range(100)) for name, fn in stage.items()}
            print(
                f"idle update of {n} session{'s' if n > 1 else ''}: {1000 * statistics.median(times[20:]):.2f} ms (median of {len(times) - 20}); "
                + ", ".join(f"{name} {ms:.2f} ms" for name, ms in parts.items())
            )
            asleep = _timed_updates(sessions, pos, rot, range(3 * 160, 3 * 220), sleep=0.015)
            print(
                f"  the same after 15 ms asleep before each (as a worker between 20 Hz ticks): {1000 * statistics.median(asleep):.2f} ms"
            )


def _timed_updates(sessions: list, pos: np.ndarray, rot: np.ndarray, frames: range, sleep: float = 0.0) -> list[float]:
    """The sessions fed 60 Hz frames ``frames`` of the clip (each from its own offset), the time of each update of all
    of them; ``sleep`` s asleep before each: a process that idles between updates finds its core cold (to wake, its
    caches to refill), which back-to-back updates hide."""
    from model_zoo.dogcode.inference import update_sessions

    times = []
    for k in frames:
        if all(
            [
                s.push(k / 60.0, pos[(k + 17 * i) % len(pos)], rot[(k + 17 * i) % len(pos)])
                for i, s in enumerate(sessions)
            ]
        ):
            if sleep:
                time.sleep(sleep)
            start = time.perf_counter()
            update_sessions(sessions)
            times.append(time.perf_counter() - start)
    return times


def _cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process and its live children (Linux /proc; 0 where it is not there)."""
    total, tick = 0.0, os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(stat.parent.name) == pid or int(fields[1]) == pid:
            total += (int(fields[11]) + int(fields[12])) / tick
    return total


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


async def _stream(url: str, frames: np.ndarray, seconds: float, delay: float) -> list[dict]:
    import websockets

    await asyncio.sleep(delay)
    replies = []
    async with websockets.connect(url) as ws:
        start = time.perf_counter()
        for k in range(int(seconds * 60)):
            sent = time.perf_counter()
            await ws.send(json.dumps({"t": k / 60.0, "trackers": frames[k % len(frames)].tolist()}))
            replies.append(json.loads(await ws.recv()) | {"round_trip": time.perf_counter() - sent})
            await asyncio.sleep(max(0.0, start + (k + 1) / 60.0 - time.perf_counter()))
        replies.append({"elapsed": time.perf_counter() - start})
    return replies


def _report(name: str, sessions: list[list[dict]], seconds: float) -> None:
    updates, rates, lag, round_trips, updated = [], [], [], [], []
    for replies in sessions:
        body, elapsed = replies[:-1], replies[-1]["elapsed"]
        round_trips += [1000 * r["round_trip"] for r in body]
        updated += [1000 * r["round_trip"] for before, r in zip(body, body[1:]) if r["updates"] > before["updates"]]
        seen = {r["updates"]: r["update_ms"] for r in body if r.get("update_ms") is not None}
        updates += list(seen.values())
        rates.append(max(seen) / elapsed if seen else 0.0)
        lag.append(elapsed - seconds)

    def pct(x: list[float]) -> str:
        return f"p50 {np.percentile(x, 50):.2f} ms, p99 {np.percentile(x, 99):.2f} ms"

    print(
        f"online, {name}: update (the server's time from the frame that completes a 20 fps frame to its new pose) "
        f"{pct(updates)} over {len(updates)} updates   [goal p99 < 10 ms]"
    )
    print(
        f"online, {name}: the client's round trip of a frame and its reply: {pct(round_trips)}; of the frames whose reply "
        f"carries their update: {pct(updated)}"
    )
    print(
        f"online, {name}: updates per second per stream: median {statistics.median(rates):.1f} (min {min(rates):.1f}; target 20); "
        f"streams fell behind their 60 Hz schedule by at most {max(lag):.2f} s"
    )


def online(store: HubStore, streams: int, seconds: float, workers: int) -> None:
    """Two runs on one server: in lockstep (every stream starts at once, so all their 20 fps frames complete at the
    same moments: the worst case), and independent (each starts at a random moment within a 20 fps frame, as users do)."""
    pos, rot = _tracks(store, 30.0)
    frames = np.concatenate([pos, matrix_to_quat(rot)], axis=-1).round(5)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = subprocess.Popen(
        [
            str(Path(sys.executable).with_name("motionhub")),
            "serve",
            "--port",
            str(port),
            "--home",
            str(store.root),
            "--workers",
            str(workers),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        if not wait_until_ready(f"http://127.0.0.1:{port}", timeout_s=90):
            sys.exit("motionhub serve did not become ready")
        url = f"ws://127.0.0.1:{port}/v1/map/stream"
        delays = {"in lockstep": np.zeros(streams), "independent": np.random.default_rng(0).uniform(0.0, 0.05, streams)}
        for name, delay in delays.items():

            async def run() -> list[list[dict]]:
                return await asyncio.gather(
                    *(_stream(url, frames[17 * k :], seconds, float(delay[k])) for k in range(streams))
                )

            cpu, client, wall = _cpu_seconds(server.pid), time.process_time(), time.perf_counter()
            replies = asyncio.run(run())
            cpu, client, wall = _cpu_seconds(server.pid) - cpu, time.process_time() - client, time.perf_counter() - wall
            label = f"{name}, {workers} server worker{'s' if workers > 1 else ''}"
            _report(label, replies, seconds)
            print(
                f"online, {label}: CPU of the server {100 * cpu / wall:.0f} % of a core, of this client {100 * client / wall:.0f} %"
            )
    finally:
        server.terminate()
        server.wait(timeout=20)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--home", type=Path)
    parser.add_argument("--streams", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument(
        "--workers", type=int, default=1, help="server worker processes (each serves the sessions it accepts)"
    )
    args = parser.parse_args()
    store = HubStore(args.home)
    if not (store.model_dir("motionhub/dogcode") / "config.json").exists():
        sys.exit(f"{store.root} has no motionhub/dogcode; train it: motionhub models train dogcode")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, torch {torch.__version__}"
    )
    print(f"command: python {' '.join(sys.argv)}")
    offline(store)
    idle_updates(store)
    online(store, args.streams, args.seconds, args.workers)


if __name__ == "__main__":
    main()
