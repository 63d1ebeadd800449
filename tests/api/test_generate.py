"""``POST /v1/generate/humanoid-walk`` and ``WS /v1/generate/stream`` on a real uvicorn: a command script walked,
the bad-input cases (422 naming the field), live sessions batched, one of them vanishing mid-stream."""

from __future__ import annotations

import asyncio
import json

import httpx
import numpy as np
import pytest

websockets = pytest.importorskip("websockets")

WALK = "/v1/generate/humanoid-walk"
STREAM = "/v1/generate/stream"


def test_a_command_script_is_walked(server):
    body = {
        "commands": [
            {"t": 0, "motion": [0, -1]},
            {"t": 1, "motion": [0, -1], "facing": [1, 0]},
            {"t": 1.5, "velocity": [0, 0]},
        ],
        "seconds": 2,
    }
    r = httpx.post(server + WALK, json=body, timeout=120)
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["fps"] == 50 and doc["frames"] == 101 and np.shape(doc["joints"]) == (101, 32)
    assert len(doc["joint_names"]) == 32 and doc["joint_names"][0] == "l_hip_pitch"
    assert np.shape(doc["postural"]["com"]) == (201, 3) and doc["postural"]["fps"] == 100
    assert doc["walking_type"][1] == "forward" and doc["walking_type"][-1] == "idle"
    assert doc["footsteps"] and {"foot", "activation", "deactivation", "position", "yaw"} <= set(doc["footsteps"][0])
    assert 0 <= doc["zmp"]["fraction_inside"] <= 1 and doc["model"] == "motionhub/mann-icub"
    assert np.allclose(np.linalg.norm(doc["base_quaternion"], axis=1), 1.0, atol=1e-5)


@pytest.mark.parametrize(
    "body, field",
    [
        ({"commands": [{"t": 0, "motion": [0, -2]}], "seconds": 1}, "motion"),
        ({"commands": [{"t": 0, "motion": [0, -1]}], "seconds": 1, "speed": 3}, "speed"),
        ({"commands": [{"t": 0, "motion": [0, -1], "knee": 1}], "seconds": 1}, "knee"),
        ({"commands": [], "seconds": 1}, "commands"),
        ({"commands": [{"t": 0, "motion": [0, -1]}], "seconds": 0}, "seconds"),
        ({"commands": [{"t": 0, "velocity": [0, 0]}], "seconds": 5e-324}, "seconds"),
        ({"commands": [{"t": 2, "motion": [0, -1]}, {"t": 1, "motion": [0, 1]}], "seconds": 3}, "commands[1].t"),
        ({"commands": [{"t": 0}], "seconds": 1}, "either motion"),
    ],
)
def test_bad_scripts_are_422_naming_the_field(server, body, field):
    r = httpx.post(server + WALK, json=body, timeout=60)
    assert r.status_code == 422 and field in r.text, r.text


def test_nan_and_a_walk_over_the_limits(server):
    r = httpx.post(
        server + WALK,
        content=b'{"commands": [{"t": 0, "motion": [NaN, -1]}], "seconds": 1}',
        timeout=60,
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 422 and "motion" in r.text
    r = httpx.post(server + WALK, json={"commands": [{"t": 0, "motion": [0, -1]}], "seconds": 61}, timeout=60)
    assert r.status_code == 422 and "seconds" in r.text  # longer walks: the live stream or the command line


async def _session(url: str, frames: list[dict], vanish_after: int | None = None) -> list[dict]:
    async with websockets.connect(url.replace("http", "ws") + STREAM) as ws:
        out = []
        for k, frame in enumerate(frames):
            await ws.send(json.dumps(frame))
            if vanish_after is not None and k == vanish_after:
                return out  # gone without a close handshake's reply being awaited
            out.append(json.loads(await asyncio.wait_for(ws.recv(), 30)))
        return out


def test_live_sessions_step_at_50_hz_of_their_clock_and_a_vanished_one_stalls_none(server):
    forward = [{"t": 0.1 * k, "motion": [0, -1]} for k in range(11)]
    bad = [{"t": 1.2, "motion": [0, 3]}, {"t": 1.3}, {"t": float("inf"), "motion": [0, -1]}]

    async def run():
        return await asyncio.gather(
            _session(server, forward + [{"t": 1.5, "velocity": [0, 0]}]),
            _session(server, forward[:4], vanish_after=2),
            _session(
                server, [{"t": 0.0, "velocity": [0.0, 0.3], "facing_deg": 10}, *bad, {"t": 2.0, "velocity": [0, 0.3]}]
            ),
        )

    steady, vanished, odd = asyncio.run(run())
    assert [r["steps"] for r in steady[:11]] == [5 * k for k in range(11)]  # 0.1 s a frame: 5 steps of 0.02 s
    assert steady[-1]["steps"] == 75 and steady[-1]["walking_type"] == "idle"
    assert np.shape(steady[-1]["joints"]) == (32,) and len(steady[-1]["base_quaternion"]) == 4
    assert sum(len(r["footsteps"]) for r in steady) >= 2  # the two standing feet at least, as they start
    assert len(vanished) == 2
    assert "error" not in odd[0] and all("error" in r for r in odd[1:4]) and odd[-1]["steps"] == 25
    assert odd[-1]["skipped"] == 75  # 2 s after the start: at most 0.5 s of steps are caught up in one frame
