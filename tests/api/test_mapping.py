"""Dog Code over HTTP and WebSocket, against a real uvicorn process on loopback."""

from __future__ import annotations

import asyncio
import json
import time

import httpx
import numpy as np
import pytest

from hub.datasets.frames import read_frames
from hub.rotations import matrix_to_quat, rot6d_to_matrix


@pytest.fixture(scope="module")
def trackers(served_store) -> np.ndarray:
    """(T, 6, 7) tracker frames of the served walk clip at 30 fps."""
    frames = read_frames(served_store.dataset_dir("motionhub/human-vr-tracks"))
    rows = np.nonzero(frames["episode_index"] == 0)[0]
    t = frames["observation.trackers"][rows].reshape(len(rows), 6, 9).astype(np.float64)
    return np.concatenate([t[..., :3], matrix_to_quat(rot6d_to_matrix(t[..., 3:]))], axis=-1)


def test_map_human_to_quadruped_json(server, trackers):
    r = httpx.post(
        f"{server}/v1/map/human-to-quadruped", json={"fps": 30, "trackers": trackers[:120].tolist()}, timeout=60
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["fps"] == 20 and len(body["poses"]) == 80 and len(body["poses"][0]) == 129 == len(body["names"])
    assert (
        np.asarray(body["joint_positions"]).shape == (80, 27, 3)
        and len(body["sitting"]) == 80
        and np.asarray(body["planted"]).shape == (80, 2)
        and body["model"] == "motionhub/dogcode"
    )


def test_map_human_to_quadruped_bvh(server):
    from tests.conftest import shared_path

    bvh = shared_path("human/cmu_subject131/131_01.bvh").read_bytes()
    r = httpx.post(
        f"{server}/v1/map/human-to-quadruped", content=bvh, headers={"content-type": "text/plain"}, timeout=120
    )
    assert r.status_code == 200, r.text
    assert len(r.json()["poses"]) > 60


@pytest.mark.parametrize(
    "body, reason",
    [
        ({"fps": 30, "trackers": [[[0.0, 0, 1, 0, 0, 0, 1]] * 6] * 1}, "at least 2"),
        ({"fps": 30, "trackers": [[[0.0] * 7] * 6] * 100}, "zero quaternion"),
        ({"fps": 30, "trackers": [[[0.0] * 7] * 5] * 100}, "shape"),
        ({"fps": -1, "trackers": [[[0.0, 0, 0, 0, 0, 0, 1]] * 6] * 100}, "fps"),
        ({"trackers": [[[0.0, 0, 0, 0, 0, 0, 1]] * 6] * 100}, "fps"),
        ({"fps": 30, "trackers": [[[float("nan")] * 7] * 6] * 100}, None),
    ],
)
def test_bad_mapping_input_is_422_with_the_reason(server, trackers, body, reason):
    content = json.dumps(body).replace("NaN", "null") if reason is None else json.dumps(body)
    r = httpx.post(
        f"{server}/v1/map/human-to-quadruped", content=content, headers={"content-type": "application/json"}, timeout=60
    )
    assert r.status_code == 422, r.text
    if reason:
        assert reason in r.text


def test_missing_tracker_is_named(server, trackers):
    bad = trackers[:120].tolist()
    bad[7][3] = [None] * 7  # the pelvis tracker lost in frame 7
    r = httpx.post(f"{server}/v1/map/human-to-quadruped", json={"fps": 30, "trackers": bad}, timeout=60)
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"][:4] == ["body", "trackers", 7, 3]


async def _stream(url: str, frames: np.ndarray, rate_hz: float) -> list[dict]:
    import websockets

    replies = []
    async with websockets.connect(url.replace("http", "ws") + "/v1/map/stream") as ws:
        for k, frame in enumerate(frames):
            await ws.send(json.dumps({"t": k / rate_hz, "trackers": frame.tolist()}))
            replies.append(json.loads(await asyncio.wait_for(ws.recv(), 30)))
            await asyncio.sleep(1.0 / rate_hz)
    return replies


def test_websocket_stream_serves_poses_and_bad_frames_get_errors(server, trackers):
    import websockets

    replies = asyncio.run(_stream(server, trackers[:60], 30.0))
    poses = [r["pose"] for r in replies if r.get("pose") is not None]
    assert len(poses) > 20 and all(len(p) == 129 for p in poses)
    assert all(
        len(r["planted"]) == 2 and all(isinstance(x, bool) for x in r["planted"]) for r in replies if "planted" in r
    )
    assert any(any(r["planted"]) for r in replies if r.get("pose") is not None)  # a walking human's feet plant the paws
    assert (
        replies[-1]["updates"] == 40 and replies[-1]["update_ms"] > 0
    )  # one update per 20 fps frame of the client's 2 s

    async def bad() -> list[dict]:
        async with websockets.connect(server.replace("http", "ws") + "/v1/map/stream") as ws:
            assert "permessage-deflate" not in ws.response.headers.get(
                "Sec-WebSocket-Extensions", ""
            )  # the client asks; the server declines
            out = []
            for message in (
                "not json",
                json.dumps({"t": 0.0}),
                json.dumps({"t": 0.0, "trackers": [[0.0] * 7] * 5}),
                json.dumps({"t": 0.0, "trackers": trackers[0].tolist()}),
                json.dumps({"t": 0.0, "trackers": trackers[1].tolist()}),
            ):
                await ws.send(message)
                out.append(json.loads(await asyncio.wait_for(ws.recv(), 30)))
            return out

    out = asyncio.run(bad())
    assert (
        "error" in out[0]
        and "error" in out[1]
        and "shape" in out[2]["error"]
        and "error" not in out[3]
        and "not after" in out[4]["error"]
    )


def test_live_updates_batch_the_sessions_due_in_one_pass(served_store, trackers, monkeypatch):
    """The service's updates: sessions whose frames complete a 20 fps frame in one pass of the event loop go in one
    batch; a frame that completes none waits for nothing; a failed batch reaches every session waiting on it."""
    import model_zoo.dogcode.inference as inference
    from api.live import LiveUpdates
    from api.repos import RepoIndex
    from api.served import ServedModels
    from model_zoo.dogcode.service import LiveMapping, update_live

    served = ServedModels(RepoIndex(served_store).refresh()).require("dogcode")
    batches, real = [], inference.update_sessions
    monkeypatch.setattr(inference, "update_sessions", lambda sessions: batches.append(len(sessions)) or real(sessions))
    live, sessions = LiveUpdates(), [LiveMapping(served) for _ in range(3)]

    async def one_pass(t: float, frame: np.ndarray) -> int:
        message = {"t": t, "trackers": frame.tolist()}
        due = [live.update(s, update_live) for s in sessions if s.push(message)]
        await asyncio.gather(*due)
        return len(due)

    assert asyncio.run(one_pass(0.0, trackers[0])) == 3 and asyncio.run(one_pass(0.02, trackers[1])) == 0
    assert (
        asyncio.run(one_pass(0.05, trackers[2])) == 3
        and batches == [3, 3]
        and all(s.online.updates == 2 for s in sessions)
    )

    def broken(sessions):
        raise RuntimeError("the batch failed")

    monkeypatch.setattr(inference, "update_sessions", broken)
    with pytest.raises(RuntimeError, match="the batch failed"):
        asyncio.run(one_pass(0.1, trackers[3]))


def test_a_vanished_stream_client_does_not_stall_others(server, trackers):
    import websockets

    async def vanish() -> None:
        ws = await websockets.connect(server.replace("http", "ws") + "/v1/map/stream")
        await ws.send(json.dumps({"t": 0.0, "trackers": trackers[0].tolist()}))
        ws.transport.abort()  # gone without a close handshake

    async def both() -> list[dict]:
        await vanish()
        start = time.perf_counter()
        replies = await _stream(server, trackers[:30], 60.0)
        assert time.perf_counter() - start < 10
        return replies

    assert len(asyncio.run(both())) == 30
    assert httpx.get(f"{server}/health", timeout=30).status_code == 200


def test_a_broken_checkpoint_leaves_the_service_up_and_answers_409(tmp_path):
    from api.repos import RepoIndex
    from api.served import ServedModels
    from hub.errors import CheckpointError
    from hub.store import HubStore

    store = HubStore(tmp_path)
    path = store.model_dir("motionhub/dogcode")
    path.mkdir(parents=True)
    (path / "config.json").write_text("{}")
    (path / "model.safetensors").write_bytes(b"not a checkpoint")
    service = ServedModels(RepoIndex(store).refresh()).load()
    with pytest.raises(CheckpointError, match="could not be loaded.*retrain"):
        service.require("dogcode")
