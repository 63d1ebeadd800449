"""A bounded load test of the service on loopback: ``resolve`` of a 10 MB file and ``POST /v1/eval/score``.

The service runs as its own process (``motionhub serve``) over a temporary store holding the GMM
fits of $MOTIONHUB_HOME (run ``motionhub eval run datasets`` first) and a 10 MB file; this script
is the second process, keeping ``--concurrency`` requests in flight over as many keep-alive
connections from one lean asyncio HTTP/1.1 client (raw requests built once; httpx took 1.4 ms of
the 2 shared cores per request).

    python benchmarks/bench_service.py [--home ~/.cache/motionhub] [--concurrency 8] [--downloads 100] [--scores 400]
    python benchmarks/bench_service.py --crowd-only [--clients 30] [--seconds 20]

Goals (issue 6): resolve of a 10 MB file above 200 MB/s; p99 of a scoring call on 600 dog poses
under 50 ms at concurrency 8. The crowd run (issue 15): ``--clients`` clients score and map for ``--seconds``
while another process probes ``/health`` every 20 ms and runs a live WebSocket session at 90 Hz; goals ``/health``
p99 < 50 ms, the live session's update p99 within 2x its figure alone, no errors, and the server's memory and
threads flat over 3 rounds and after 100 report GETs (needs a Dog Code checkpoint in the store for mapping and the
live session).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from api.readiness import wait_until_ready  # noqa: E402
from eval.scoring import GMM_METRICS  # noqa: E402
from hub.store import HubStore  # noqa: E402


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values) * 1000, q))


def _request_bytes(method: str, path: str, host: str, body: bytes = b"", content_type: str | None = None) -> bytes:
    head = [f"{method} {path} HTTP/1.1", f"Host: {host}", f"Content-Length: {len(body)}"] + (
        [f"Content-Type: {content_type}"] if content_type else []
    )
    return ("\r\n".join(head) + "\r\n\r\n").encode() + body


async def _response(reader) -> tuple[int, int, bool]:
    """Read one HTTP/1.1 response: (status, body bytes, whether the server closes the connection); Content-Length or chunked."""
    head = (await reader.readuntil(b"\r\n\r\n")).decode("latin-1").split("\r\n")
    status = int(head[0].split()[1])
    headers = {k.strip().lower(): v.strip() for k, _, v in (line.partition(":") for line in head[1:] if line)}
    if headers.get("transfer-encoding") == "chunked":
        size = 0
        while (n := int((await reader.readuntil(b"\r\n")).strip(), 16)) > 0:
            size += len(await reader.readexactly(n + 2)) - 2
        await reader.readuntil(b"\r\n")
        return status, size, headers.get("connection") == "close"
    return (
        status,
        len(await reader.readexactly(int(headers.get("content-length", 0)))),
        headers.get("connection") == "close",
    )


def _load(
    url: str, requests: list[bytes], concurrency: int, seconds: float | None = None
) -> tuple[float, list[float], int]:
    """Send the raw requests over ``concurrency`` keep-alive connections (a lean asyncio HTTP/1.1 client: the CPU of
    the 2 shared cores goes to the server, not to the client), for at most ``seconds``; wall time, latencies, body
    bytes received. Any answer but 200 stops the run."""
    import asyncio

    host, port = url.removeprefix("http://").split(":")

    async def run() -> tuple[float, list[float], int]:
        latencies: list[float] = []
        received = 0
        queue = list(range(len(requests)))

        async def worker() -> None:
            nonlocal received
            writer = None
            try:
                while queue:
                    request = requests[queue.pop()]
                    t = time.perf_counter()
                    if writer is None:  # (re)connect: at the start, and after a response that closed the connection
                        reader, writer = await asyncio.open_connection(host, int(port), limit=1 << 20)
                    writer.write(request)
                    status, size, closed = await _response(reader)
                    if status != 200:
                        raise RuntimeError(f"HTTP {status} from the service")
                    latencies.append(time.perf_counter() - t)
                    received += size
                    if closed:
                        writer.close()
                        writer = None
            finally:
                if writer is not None:
                    writer.close()

        start = time.perf_counter()
        if seconds is not None:
            asyncio.get_running_loop().call_later(seconds, queue.clear)
        await asyncio.gather(*(worker() for _ in range(concurrency)))
        return time.perf_counter() - start, latencies, received

    return asyncio.run(run())


def _server_state(pid: int) -> tuple[float, int]:
    """(RSS in MiB, threads) of the service: its process and every process under it (workers, rendering children)."""
    import psutil

    procs = [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]
    return sum(p.memory_info().rss for p in procs) / 2**20, sum(p.num_threads() for p in procs)


def _probe(url: str, seconds: float, trackers: list, out) -> None:
    """In its own process (so that the load's client does not delay it): ``/health`` every 20 ms and a live session
    at 90 Hz for ``seconds``; puts (health latencies, update round trips, errors) on ``out``."""
    import asyncio

    import websockets

    host, port = url.removeprefix("http://").split(":")
    request = _request_bytes("GET", "/health", host)

    async def health() -> tuple[list[float], int]:
        latencies, errors, end = [], 0, time.perf_counter() + seconds
        reader, writer = await asyncio.open_connection(host, int(port))
        while time.perf_counter() < end:
            t = time.perf_counter()
            writer.write(request)
            status, _, _ = await _response(reader)
            latencies.append(time.perf_counter() - t)
            errors += status != 200
            await asyncio.sleep(0.02)
        writer.close()
        return latencies, errors

    async def live() -> tuple[list[float], int]:
        rounds, errors, k, previous = [], 0, 0, None
        async with websockets.connect(url.replace("http", "ws") + "/v1/map/stream") as ws:
            start = time.perf_counter()
            while time.perf_counter() - start < seconds:
                t = time.perf_counter()
                await ws.send(json.dumps({"t": t - start, "trackers": trackers[k % len(trackers)]}))
                reply = json.loads(await ws.recv())
                errors += "error" in reply
                updates, k = reply.get("updates"), k + 1
                if previous is not None and updates != previous:  # this frame's reply waited for its 20 fps update
                    rounds.append(time.perf_counter() - t)
                previous = updates
                await asyncio.sleep(max(0.0, start + k / 90 - time.perf_counter()))
        return rounds, errors

    async def both():
        return await asyncio.gather(health(), live())

    (lat, herr), (rounds, lerr) = asyncio.run(both())
    out.put((lat, rounds, herr + lerr))


def _start_probe(ctx, url: str, seconds: float, trackers: list):
    out = ctx.Queue()
    child = ctx.Process(target=_probe, args=(url, seconds, trackers, out))
    child.start()
    return child, out


def _crowd(
    url: str, pid: int, clients: int, seconds: float, requests: list[bytes], trackers: list, rounds: int
) -> None:
    """The crowd run: the live session alone, then ``rounds`` rounds of ``clients`` clients with the probe, then 100
    report GETs; the server's memory and threads after each."""
    import multiprocessing

    import httpx

    ctx = multiprocessing.get_context("spawn")
    child, out = _start_probe(ctx, url, 10.0, trackers)
    alone_health, alone_live, alone_errors = out.get()
    child.join()
    alone = _percentile(alone_live, 99)
    print(
        f"live session alone (10 s at 90 Hz): update round trip p50 {_percentile(alone_live, 50):.1f} ms, "
        f"p99 {alone:.1f} ms; /health p99 {_percentile(alone_health, 99):.1f} ms; errors {alone_errors}"
    )
    rss, threads = _server_state(pid)
    print(f"server before the crowd: {rss:,.0f} MiB RSS, {threads} threads")
    for round_ in range(1, rounds + 1):
        child, out = _start_probe(ctx, url, seconds, trackers)
        wall, lat, _ = _load(url, requests * 2000, clients, seconds=seconds)
        health, live, errors = out.get()
        child.join()
        rss, threads = _server_state(pid)
        print(
            f"round {round_}: {clients} clients scoring and mapping for {wall:.0f} s: {len(lat) / wall:,.0f} requests/s, "
            f"p50 {_percentile(lat, 50):.0f} ms, p99 {_percentile(lat, 99):.0f} ms; /health p99 "
            f"{_percentile(health, 99):.1f} ms (max {_percentile(health, 100):.1f}) [goal < 50 ms]; live update p99 "
            f"{_percentile(live, 99):.1f} ms [goal < {2 * alone:.1f} ms, 2x alone]; errors {errors}; "
            f"server {rss:,.0f} MiB RSS, {threads} threads"
        )
    score = json.loads(requests[0].partition(b"\r\n\r\n")[2])
    with httpx.Client(base_url=url, timeout=60) as client:
        for batch in (1, 2, 3):  # 50 each, all kept (the store keeps the last 64)
            ids = [client.post("/v1/eval/score", json=score).json()["report_id"] for _ in range(50)]
            t = time.perf_counter()
            statuses = [client.get(f"/v1/reports/{i}").status_code for i in ids]
            rss, threads = _server_state(pid)
            print(
                f"after {50 * batch} report GETs ({statuses.count(200)} of the last 50 answered 200, "
                f"{(time.perf_counter() - t) / 50 * 1000:.0f} ms each): server {rss:,.0f} MiB RSS, {threads} threads"
            )


def _throughput(url: str, host: str, args: argparse.Namespace, poses: list) -> None:
    """The resolve and scoring figures of issue 6."""
    wall, lat, size = _load(
        url,
        [_request_bytes("GET", "/bench/blob/resolve/main/blob.bin", host)] * args.downloads,
        args.concurrency,
    )
    print(
        f"resolve 10 MB x {args.downloads} at concurrency {args.concurrency}: {size / wall / 1e6:,.0f} MB/s, "
        f"p50 {_percentile(lat, 50):.0f} ms, p99 {_percentile(lat, 99):.0f} ms   [goal > 200 MB/s]"
    )
    body = json.dumps(
        {"motion": {"fps": 60, "poses": poses}}
    ).encode()  # encoded once: measure the server, not the client
    post = _request_bytes("POST", "/v1/eval/score", host, body, "application/json")
    _load(url, [post] * 16, args.concurrency)  # warm-up
    wall, lat, _ = _load(url, [post] * args.scores, args.concurrency)
    print(
        f"POST /v1/eval/score, 600 dog poses as JSON ({len(body) // 1024} KiB), default metrics (half and full pose GMM), x {args.scores} at concurrency {args.concurrency}: "
        f"{args.scores / wall:,.0f} requests/s, p50 {_percentile(lat, 50):.1f} ms, p99 {_percentile(lat, 99):.1f} ms   [goal p99 < 50 ms]"
    )
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(
        pa.table(
            {
                "observation.state": pa.FixedSizeListArray.from_arrays(
                    pa.array(np.asarray(poses, np.float32).ravel()), 129
                )
            }
        ),
        buf,
    )
    as_parquet = _request_bytes("POST", "/v1/eval/score", host, buf.getvalue(), "application/vnd.apache.parquet")
    _load(url, [as_parquet] * 16, args.concurrency)  # warm-up
    wall, lat, _ = _load(url, [as_parquet] * args.scores, args.concurrency)
    print(
        f"POST /v1/eval/score, the same 600 poses as parquet ({len(buf.getvalue()) // 1024} KiB), x {args.scores} at concurrency {args.concurrency}: "
        f"{args.scores / wall:,.0f} requests/s, p50 {_percentile(lat, 50):.1f} ms, p99 {_percentile(lat, 99):.1f} ms   [goal p99 < 50 ms]"
    )
    every = "/v1/eval/score?metrics=gmm_half_pose,gmm_half_window,gmm_full_pose,gmm_full_window,jitter"
    wall, lat, _ = _load(
        url,
        [_request_bytes("POST", every, host, body, "application/json")] * (args.scores // 4),
        args.concurrency,
    )
    print(
        f"POST {every}, 600 dog poses, x {args.scores // 4} at concurrency {args.concurrency}: "
        f"{args.scores // 4 / wall:,.0f} requests/s, p50 {_percentile(lat, 50):.1f} ms, p99 {_percentile(lat, 99):.1f} ms"
    )


def _crowd_requests(host: str, poses: list, trackers: list) -> list[bytes]:
    """What the crowd sends, in turn: 600 dog poses to score as JSON and as parquet, 4 s of trackers to map."""
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    state = pa.FixedSizeListArray.from_arrays(pa.array(np.asarray(poses, np.float32).ravel()), 129)
    pq.write_table(pa.table({"observation.state": state}), buf)
    score = json.dumps({"motion": {"fps": 60, "poses": poses}}).encode()
    mapping = json.dumps({"fps": 30, "trackers": trackers[:120]}).encode()
    return [
        _request_bytes("POST", "/v1/eval/score", host, score, "application/json"),
        _request_bytes("POST", "/v1/eval/score", host, buf.getvalue(), "application/vnd.apache.parquet"),
        _request_bytes("POST", "/v1/map/human-to-quadruped", host, mapping, "application/json"),
    ]


def _real_trackers(home: HubStore) -> list:
    """(T, 6, 7) tracker frames of human-vr-tracks' first episode (30 fps), as lists."""
    from hub.datasets.frames import episode_frames, read_frames
    from hub.rotations import matrix_to_quat, rot6d_to_matrix

    frames = episode_frames(read_frames(home.existing_dataset_dir("motionhub/human-vr-tracks")), 0)
    t = frames["observation.trackers"].reshape(-1, 6, 9).astype(np.float64)
    return np.concatenate([t[..., :3], matrix_to_quat(rot6d_to_matrix(t[..., 3:]))], axis=-1).round(5).tolist()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--home", type=Path)
    parser.add_argument("--concurrency", type=int, default=8)
    parser.add_argument("--downloads", type=int, default=100)
    parser.add_argument("--scores", type=int, default=400)
    parser.add_argument("--workers", type=int, default=2, help="service worker processes")
    parser.add_argument("--crowd-only", action="store_true", help="only the crowd run")
    parser.add_argument("--clients", type=int, default=30, help="clients of the crowd run")
    parser.add_argument("--seconds", type=float, default=20.0, help="length of each crowd round")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    home = HubStore(args.home)
    missing = [r for r in GMM_METRICS.values() if not (home.model_dir(f"motionhub/{r}") / "config.json").exists()]
    if missing:
        sys.exit(f"{home.root} lacks the GMM fits {missing}; run: motionhub eval run datasets")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"command: python {' '.join(sys.argv)}  (service: {args.workers} worker processes)")
    with tempfile.TemporaryDirectory(prefix="mh-serve-") as tmp:
        store = HubStore(tmp)
        for repo in (*GMM_METRICS.values(), "dogcode"):
            if home.model_dir(f"motionhub/{repo}").exists():
                shutil.copytree(home.model_dir(f"motionhub/{repo}"), store.model_dir(f"motionhub/{repo}"))
        trackers = _real_trackers(home)
        blob = store.model_dir("bench/blob")
        blob.mkdir(parents=True)
        (blob / "config.json").write_text("{}")
        (blob / "blob.bin").write_bytes(np.random.default_rng(0).bytes(10 * 1024 * 1024))
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        motionhub = str(Path(sys.executable).with_name("motionhub"))
        server = subprocess.Popen(
            [motionhub, "serve", "--port", str(port), "--home", tmp, "--workers", str(args.workers)],
            stdout=open("/tmp/bench_server.log", "w"),
            stderr=subprocess.STDOUT,
        )
        url = f"http://127.0.0.1:{port}"
        try:
            if not wait_until_ready(url, timeout_s=60):
                sys.exit(f"motionhub serve did not become ready on {url}")
            from hub.datasets.pose_features import pose_names, pose_vector
            from hub.demo import demo_dog, dog_skeleton
            from hub.root_frame import to_root_centric

            walk = demo_dog("walk", seconds=10.0)
            poses = pose_vector(walk, to_root_centric(walk))[:600].tolist()
            assert len(pose_names(dog_skeleton())) == len(poses[0])
            host = url.removeprefix("http://")
            if not args.crowd_only:
                _throughput(url, host, args, poses)
            if not (store.model_dir("motionhub/dogcode") / "config.json").exists():
                sys.exit(f"{home.root} has no Dog Code checkpoint for the crowd run: motionhub models train dogcode")
            _crowd(
                url,
                server.pid,
                args.clients,
                args.seconds,
                _crowd_requests(host, poses, trackers),
                trackers,
                args.rounds,
            )
        finally:
            server.terminate()
            server.wait(timeout=20)


if __name__ == "__main__":
    main()
