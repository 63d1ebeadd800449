"""A bounded load test of the service on loopback: ``resolve`` of a 10 MB file and ``POST /v1/eval/score``.

The service runs as its own process (``motionhub serve``) over a temporary store holding the GMM
fits of $MOTIONHUB_HOME (run ``motionhub eval run datasets`` first) and a 10 MB file; this script
is the second process, keeping ``--concurrency`` requests in flight over as many keep-alive
connections from one lean asyncio HTTP/1.1 client (raw requests built once; httpx took 1.4 ms of
the 2 shared cores per request).

    python benchmarks/bench_service.py [--home ~/.cache/motionhub] [--concurrency 8] [--downloads 100] [--scores 400]

Goals (issue 6): resolve of a 10 MB file above 200 MB/s; p99 of a scoring call on 600 dog poses
under 50 ms at concurrency 8.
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


def _load(url: str, requests: list[bytes], concurrency: int) -> tuple[float, list[float], int]:
    """Send the raw requests over ``concurrency`` keep-alive connections (a lean asyncio HTTP/1.1 client: the CPU of
    the 2 shared cores goes to the server, not to the client); wall time, latencies, body bytes received."""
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
        await asyncio.gather(*(worker() for _ in range(concurrency)))
        return time.perf_counter() - start, latencies, received

    return asyncio.run(run())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--home", type=Path)
    parser.add_argument("--concurrency", type=int, default=8)
    parser.add_argument("--downloads", type=int, default=100)
    parser.add_argument("--scores", type=int, default=400)
    parser.add_argument("--workers", type=int, default=2, help="service worker processes")
    args = parser.parse_args()
    home = HubStore(args.home)
    missing = [r for r in GMM_METRICS.values() if not (home.model_dir(f"motionhub/{r}") / "config.json").exists()]
    if missing:
        sys.exit(f"{home.root} lacks the GMM fits {missing}; run: motionhub eval run datasets")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"command: python {' '.join(sys.argv)}  (service: {args.workers} worker processes)")
    with tempfile.TemporaryDirectory(prefix="mh-serve-") as tmp:
        store = HubStore(tmp)
        for repo in GMM_METRICS.values():
            shutil.copytree(home.model_dir(f"motionhub/{repo}"), store.model_dir(f"motionhub/{repo}"))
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
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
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
            as_parquet = _request_bytes(
                "POST", "/v1/eval/score", host, buf.getvalue(), "application/vnd.apache.parquet"
            )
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
        finally:
            server.terminate()
            server.wait(timeout=20)


if __name__ == "__main__":
    main()
