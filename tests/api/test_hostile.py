"""The service as a hostile client finds it, over a real uvicorn process: no 5xx, no traceback in a body, every bad
live frame answered, a session never ended without a close frame, work and answers bounded, slow clients cut off.

The cases of the issue that once gave 500s are here by name; Hypothesis adds numeric extremes and malformed bodies
for each route and the live session (derandomised, a few dozen examples each to keep CI short).
"""

from __future__ import annotations

import asyncio
import io
import json
import os
import socket
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.api.conftest import start_server

websockets = pytest.importorskip("websockets")

HYPOTHESIS = settings(
    max_examples=25, deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck)
)
QUIET = [[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]] * 6  # six trackers at rest
POSE = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0] * 21 + [0.0, 0.0, 0.5]  # every joint at rest, the hips 0.5 m up


def _bvh(frames: int | str, frame_time: str, rows: list[str]) -> bytes:
    head = (
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
        "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\n"
    )
    return (head + f"Frames: {frames}\nFrame Time: {frame_time}\n" + "\n".join(rows) + "\n").encode()


def _parquet(state: pa.Array, timestamp: pa.Array | None = None) -> bytes:
    table = {"observation.state": state} | ({} if timestamp is None else {"timestamp": timestamp})
    out = io.BytesIO()
    pq.write_table(pa.table(table), out)
    return out.getvalue()


def _states(rows: list) -> pa.Array:
    return pa.array(rows, pa.list_(pa.float32()))


SCORE, MAP = "/v1/eval/score", "/v1/map/human-to-quadruped"
JSON, BVH, PARQUET = "application/json", "text/plain", "application/vnd.apache.parquet"

# The 15 client mistakes that once answered 500, and the finite-but-huge poses that answered null scores.
ONCE_500 = {
    "ragged JSON rows": (SCORE, JSON, json.dumps({"motion": {"poses": [POSE, POSE[:5]]}}), "rows of one length"),
    "BVH Frame Time 1e300": (SCORE, BVH, _bvh(2, "1e300", ["0 0 0 0 0 0"] * 2), "Frame Time"),
    "BVH Frame Time 1e-300": (SCORE, BVH, _bvh(2, "1e-300", ["0 0 0 0 0 0"] * 2), "Frame Time"),
    "BVH Frames: 0": (SCORE, BVH, _bvh(0, "0.01", []), "Frames"),
    "parquet state of int64": (SCORE, PARQUET, _parquet(pa.array([[1] * 128] * 3, pa.list_(pa.int64()))), "129"),
    "parquet state of strings": (SCORE, PARQUET, _parquet(pa.array(["a", "b"])), "list of numbers"),
    "parquet state of lists of strings": (SCORE, PARQUET, _parquet(pa.array([["a"] * 129] * 2)), "list of numbers"),
    "parquet state of a struct": (SCORE, PARQUET, _parquet(pa.array([{"x": 1.0}] * 2)), "list of numbers"),
    "parquet of zero rows": (SCORE, PARQUET, _parquet(_states([])), "0 rows"),
    "parquet string timestamps": (SCORE, PARQUET, _parquet(_states([POSE] * 3), pa.array(list("abc"))), "timestamp"),
    "tracker positions 1e308": (
        MAP,
        JSON,
        json.dumps({"fps": 30, "trackers": [[[1e308, 0, 1, 0, 0, 0, 1]] * 6] * 90}),
        "1000 m",
    ),
    "tracker quaternions 1e300 in one frame": (
        MAP,
        JSON,
        json.dumps({"fps": 30, "trackers": [[[0, 0, 1, 1e300, 0, 0, 1]] * 6] * 1}),
        "at least 2",  # normalised fine: then too short a clip, like any other single frame
    ),
    "tracker fps 1e-300": (MAP, JSON, json.dumps({"fps": 1e-300, "trackers": [QUIET] * 90}), "fps"),
    "scored fps 1e-300": (SCORE, JSON, json.dumps({"motion": {"fps": 1e-300, "poses": [POSE] * 3}}), "fps"),
    "finite but huge poses": (SCORE, JSON, json.dumps({"motion": {"poses": [[1e300] * 129] * 3}}), "beyond 1000"),
    "tracker fps 0.01 (a 77 MB answer)": (MAP, JSON, json.dumps({"fps": 0.01, "trackers": [QUIET] * 2}), "fps"),
    "a zero 6D rotation": (SCORE, JSON, json.dumps({"motion": {"poses": [[0.0] * 129] * 3}}), "6D rotation of Hips"),
    "deeply nested JSON": (SCORE, JSON, "[" * 100_000 + "]" * 100_000, "not valid JSON"),
}


def _assert_client_error(r: httpx.Response, reason: str | None = None) -> None:
    assert 400 <= r.status_code < 500, (r.status_code, r.text[:300])
    assert "Traceback" not in r.text
    body = r.json()
    assert "detail" in body or "error" in body
    if reason:
        assert reason in r.text, r.text[:300]


def test_huge_tracker_quaternions_are_normalised_and_mapped(server):
    body = {"fps": 30, "trackers": [[[0, 0, 1, 1e300, 0, 0, 1]] * 6] * 10}  # once a 500; a short clip is padded now
    r = httpx.post(f"{server}{MAP}", json=body, timeout=60)
    assert r.status_code == 200, r.text[:300]
    assert len(r.json()["poses"]) == 7 and np.isfinite(np.array(r.json()["poses"])).all()  # 10 frames at 30 -> 20 fps


@pytest.mark.parametrize("case", list(ONCE_500), ids=list(ONCE_500))
def test_client_mistakes_are_4xx_naming_the_field(server, case):
    path, media, body, reason = ONCE_500[case]
    r = httpx.post(server + path, content=body, headers={"content-type": media}, timeout=60)
    _assert_client_error(r, reason)


def test_answers_and_bodies_are_bounded_before_the_work(server):
    long_and_slow = {"fps": 1, "trackers": [QUIET] * 1900}  # 38,000 frames at 20 fps: over max_frames_out
    r = httpx.post(server + MAP, json=long_and_slow, timeout=60)
    _assert_client_error(r, "max_frames_out")
    assert r.status_code == 413
    many = b'{"motion": {"poses": [' + b",".join([b"[" + b",".join([b"0"] * 129) + b"]"] * 32_000) + b"]}}"
    r = httpx.post(server + SCORE, content=many, headers={"content-type": JSON}, timeout=60)
    assert r.status_code == 413 and "max_values" in r.text
    rows = _parquet(pa.array(np.zeros((300_000, 4), np.float32).tolist(), pa.list_(pa.float32())))
    assert len(rows) < 200_000  # compressed: a small body that would decode to 300k rows
    t0 = time.perf_counter()
    r = httpx.post(server + SCORE, content=rows, headers={"content-type": PARQUET}, timeout=60)
    assert r.status_code == 413 and "max_frames" in r.text and time.perf_counter() - t0 < 2.0
    r = httpx.post(f"{server}{SCORE}?metrics=" + ",".join(["jitter"] * 30), json={"motion": {"poses": [POSE] * 8}})
    assert r.status_code == 200 and list(r.json()["scores"]) == ["jitter"]  # a set: each metric once
    joints = 5000  # a BVH hierarchy of 5,000 joints (it took 17 s of a work thread to parse, then a 422)
    chain = "".join(f"JOINT j{k}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n" for k in range(joints))
    bvh = _bvh(1, "0.033", ["0 " * (6 + 3 * joints)]).decode()
    wide = bvh.replace("End Site\n", chain + "End Site\n", 1).replace(
        "}\n}\nMOTION", "}\n" + "}\n" * joints + "}\nMOTION"
    )
    for route in (SCORE, MAP):
        t0 = time.perf_counter()
        r = httpx.post(server + route, content=wide, headers={"content-type": "text/plain"}, timeout=60)
        assert r.status_code == 422 and "more than 256 joints" in r.text and time.perf_counter() - t0 < 1.0, r.text


@HYPOTHESIS
@given(
    poses=st.lists(
        st.lists(st.floats(allow_nan=True, allow_infinity=True) | st.integers(), min_size=1, max_size=130),
        min_size=1,
        max_size=6,
    ),
    fps=st.floats(allow_nan=False) | st.integers() | st.text(max_size=3),
    metrics=st.none() | st.lists(st.text(max_size=12), max_size=4),
)
def test_scoring_numeric_extremes(server, poses, fps, metrics):
    body = json.dumps({"motion": {"poses": poses, "fps": fps}, "metrics": metrics})  # NaN/Infinity as JSON tokens
    r = httpx.post(server + SCORE, content=body, headers={"content-type": JSON}, timeout=60)
    assert r.status_code < 500 and "Traceback" not in r.text
    if r.status_code == 200:
        scores = r.json()["scores"]
        assert all(np.isfinite(s.get("mean", s.get("value", 0.0))) for s in scores.values())


@HYPOTHESIS
@given(
    value=st.floats(allow_nan=True, allow_infinity=True) | st.integers(min_value=-(10**400), max_value=10**400),
    where=st.tuples(st.integers(0, 89), st.integers(0, 5), st.integers(0, 6)),
    fps=st.floats(min_value=1, max_value=1000) | st.floats(),
)
def test_mapping_numeric_extremes(server, value, where, fps):
    trackers = [[list(row) for row in QUIET] for _ in range(90)]
    t, k, c = where
    trackers[t][k][c] = value
    body = json.dumps({"fps": fps, "trackers": trackers})
    r = httpx.post(server + MAP, content=body, headers={"content-type": JSON}, timeout=60)
    assert r.status_code < 500 and "Traceback" not in r.text


@HYPOTHESIS
@given(
    frames=st.integers(-3, 4) | st.text(max_size=4),
    frame_time=st.sampled_from(["0.01", "1e300", "1e-300", "nan", "inf", "-0.01", "0", "x"]),
    rows=st.lists(st.lists(st.floats() | st.text(max_size=2), min_size=0, max_size=7), max_size=4),
)
def test_bvh_bodies(server, frames, frame_time, rows):
    body = _bvh(frames, frame_time, [" ".join(map(str, row)) for row in rows])
    for path in (SCORE, MAP):
        r = httpx.post(server + path, content=body, headers={"content-type": BVH}, timeout=60)
        _assert_client_error(r)


async def _replies(url: str, frames: list) -> list[dict]:
    async with websockets.connect(url.replace("http", "ws") + "/v1/map/stream") as ws:
        out = []
        for frame in frames:
            await ws.send(frame)
            out.append(json.loads(await asyncio.wait_for(ws.recv(), 30)))
        return out


BAD_FRAMES = [
    b"\x00\x01binary",
    '{"t": Infinity, "trackers": ' + json.dumps(QUIET) + "}",
    json.dumps({"t": 1e308, "trackers": QUIET}),
    '{"t": 1' + "0" * 400 + ', "trackers": ' + json.dumps(QUIET) + "}",
    "[" * 5000 + "]" * 5000,
    json.dumps({"t": "soon", "trackers": QUIET}),
    json.dumps({"t": 0.5, "trackers": [[1e308, 0, 0, 0, 0, 0, 1]] * 6}),
    json.dumps([1, 2, 3]),
]


def test_every_bad_live_frame_is_answered_and_the_session_goes_on(server):
    frames = [json.dumps({"t": 0.0, "trackers": QUIET}), *BAD_FRAMES, json.dumps({"t": 1e20, "trackers": QUIET})]
    frames.append(json.dumps({"t": 0.05, "trackers": QUIET}))  # the 1e20 frame did not move the session's clock
    replies = asyncio.run(_replies(server, frames))
    assert "error" not in replies[0] and "error" not in replies[-1]
    assert all("error" in r and "Traceback" not in r["error"] for r in replies[1:-1])


@HYPOTHESIS
@given(
    frame=st.recursive(
        st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
        lambda inner: st.lists(inner, max_size=7) | st.dictionaries(st.sampled_from(["t", "trackers", "x"]), inner),
        max_leaves=30,
    )
)
def test_live_frames_of_any_shape(server, frame):
    good = json.dumps({"t": 0.0, "trackers": QUIET})
    replies = asyncio.run(_replies(server, [json.dumps(frame), good]))
    assert "error" not in replies[-1]


def test_a_live_flood_is_coalesced_not_replayed(server):
    async def flood() -> tuple[int, float, dict]:
        async with websockets.connect(server.replace("http", "ws") + "/v1/map/stream") as ws:
            for k in range(5000):
                await ws.send(json.dumps({"t": 0.001 * k, "trackers": QUIET}))
            stopped, replies, last = time.perf_counter(), 0, {}
            try:
                while True:
                    last = json.loads(await asyncio.wait_for(ws.recv(), 1.0))
                    replies, answered = replies + 1, time.perf_counter()
            except TimeoutError:
                pass
            return replies, answered - stopped, last

    replies, after_s, last = asyncio.run(flood())
    assert replies < 2500 and after_s < 1.0 and last.get("coalesced", 0) > 0


@pytest.fixture(scope="module")
def tight_server(served_store):
    """A server with one work thread, a queue of one, 2 s to send a request and 2 s of live idleness."""
    proc, url = start_server(
        served_store, "--work-threads", "1", "--work-queue", "1", "--request-timeout", "2", "--live-idle", "2"
    )
    yield url, proc
    proc.terminate()
    out = proc.communicate(timeout=20)[0].decode()
    assert "Traceback" not in out, out[-3000:]  # a client gone mid-body is not an error of the service


def test_a_full_pool_answers_503_with_retry_after_and_health_stays_fast(tight_server):
    url, _ = tight_server
    ids = [
        httpx.post(url + SCORE, json={"motion": {"poses": [POSE] * 30}, "metrics": ["jitter"]}).json()["report_id"]
        for _ in range(5)
    ]
    with ThreadPoolExecutor(6) as pool:  # first renders spawn the rendering child: the one thread is busy
        gets = [pool.submit(httpx.get, f"{url}/v1/reports/{i}", timeout=60) for i in ids]
        time.sleep(0.2)
        t0 = time.perf_counter()
        health = httpx.get(url + "/health")
        health_s = time.perf_counter() - t0
        statuses = [g.result() for g in gets]
    assert health.status_code == 200 and health_s < 0.5
    busy = [r for r in statuses if r.status_code == 503]
    assert busy and all(r.headers["retry-after"] == "1" and "busy" in r.json()["detail"] for r in busy)
    assert all(r.status_code in (200, 503) for r in statuses)


def _closed_within(port: int, send, timeout_s: float) -> float:
    """Seconds until the server closes a connection that ``send(socket)`` keeps incomplete."""
    with socket.create_connection(("127.0.0.1", port)) as s:
        s.settimeout(timeout_s)
        t0 = time.perf_counter()
        send(s)
        try:
            while s.recv(4096):
                pass
        except (ConnectionResetError, TimeoutError):
            pass
        return time.perf_counter() - t0


def test_slow_headers_and_bodies_are_cut_off(tight_server):
    url, _ = tight_server
    port = int(url.rsplit(":", 1)[1])
    assert _closed_within(port, lambda s: s.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n"), 10) < 4
    body = b"POST /v1/eval/score HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{"
    assert _closed_within(port, lambda s: s.sendall(body), 10) < 4
    assert _closed_within(port, lambda s: None, 10) < 4  # a connection that sends nothing


def test_idle_and_oversized_live_sessions_get_a_close_frame(tight_server):
    url, _ = tight_server

    async def idle() -> int:
        async with websockets.connect(url.replace("http", "ws") + "/v1/map/stream") as ws:
            await ws.send(json.dumps({"t": 0.0, "trackers": QUIET}))
            await ws.recv()
            with pytest.raises(websockets.ConnectionClosed) as closed:
                await asyncio.wait_for(ws.recv(), 10)
            return closed.value.rcvd.code

    async def oversized() -> int:
        async with websockets.connect(url.replace("http", "ws") + "/v1/map/stream", max_size=None) as ws:
            await ws.send("x" * 200_000)
            with pytest.raises(websockets.ConnectionClosed) as closed:
                await asyncio.wait_for(ws.recv(), 10)
            return closed.value.rcvd.code

    assert asyncio.run(idle()) == 1001
    assert asyncio.run(oversized()) == 1009


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (started by any of its threads)."""
    found = []
    for entry in os.listdir("/proc"):
        try:
            if entry.isdigit() and f"PPid:\t{pid}\n" in open(f"/proc/{entry}/status").read():
                found.append(int(entry))
        except OSError:
            pass
    return found


def test_a_killed_service_leaves_no_rendering_child(served_store):
    proc, url = start_server(served_store)
    try:
        report = httpx.post(url + SCORE, json={"motion": {"poses": [POSE] * 30}, "metrics": ["jitter"]}).json()
        assert httpx.get(f"{url}/v1/reports/{report['report_id']}", timeout=60).status_code == 200
        children = _children(proc.pid)
        assert children  # the rendering child (and multiprocessing's resource tracker)
    finally:
        proc.kill()  # no shutdown of any kind
        proc.wait(timeout=10)
    time.sleep(3)
    assert not [
        p for p in children if os.path.exists(f"/proc/{p}") and "spawn_main" in open(f"/proc/{p}/cmdline").read()
    ]


def test_sigterm_with_work_queued_exits_within_its_grace_and_answers_the_rest_503(served_store):
    """``motionhub serve`` sent SIGTERM while more walks are queued than its one work thread can finish in the
    shutdown grace: the process exits within the grace (plus start-up slack), every client gets an answer, and what
    was not done is a 503 with Retry-After, never a 500."""
    import signal
    import threading

    from api.server import SHUTDOWN_GRACE_S

    proc, url = start_server(served_store)
    body = {"commands": [{"t": 0, "motion": [0, -1]}], "seconds": 60}
    answers: list = []

    def walk() -> None:
        try:
            reply = httpx.post(f"{url}/v1/generate/humanoid-walk", json=body, timeout=120)
            answers.append((reply.status_code, reply.headers.get("retry-after")))
        except httpx.HTTPError as exc:
            answers.append((type(exc).__name__, None))

    clients = [threading.Thread(target=walk) for _ in range(12)]
    for c in clients:
        c.start()
    time.sleep(2)  # all sent, the first ones running
    start = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=120)
    stopped = time.monotonic() - start
    for c in clients:
        c.join(timeout=60)
    assert stopped < SHUTDOWN_GRACE_S + 15, stopped
    assert len(answers) == 12 and all(status in (200, 503) for status, _ in answers), answers
    assert any(status == 503 for status, _ in answers) and all(r == "1" for s, r in answers if s == 503), answers
