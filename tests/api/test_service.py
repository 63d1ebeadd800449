"""The service over a real uvicorn process: HF clients unchanged, catalogue, scoring, security."""

from __future__ import annotations

import gzip
import hashlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import httpx
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from hub.store import HubStore, content_revision
from tests.api.conftest import start_server
from tests.conftest import HUMAN_CLIPS, shared_path

CLIENT_SCRIPT = r"""
import json, logging, sys
logging.getLogger("lerobot.utils.import_utils").setLevel(logging.ERROR)
from huggingface_hub import snapshot_download
from lerobot.datasets.lerobot_dataset import LeRobotDataset
sys.path.insert(0, sys.argv[1])
from eval.gmm import PoseGMM
path = snapshot_download("motionhub/dog-mocap", repo_type="dataset")
ds = LeRobotDataset("motionhub/human-vr-tracks")  # no root: resolves the v3.0 tag and downloads
gmm = PoseGMM.from_pretrained("motionhub/dog-gmm-half-pose")
print(json.dumps({"snapshot": path, "frames": len(ds), "fps": ds.fps, "tracker_dims": int(ds[0]["observation.trackers"].shape[0]), "gmm_dim": gmm.dim}))
"""


def test_unchanged_hf_clients_download_from_the_service(server, served_store, tmp_path):
    env = {
        **os.environ,
        "HF_ENDPOINT": server,
        "HF_HOME": str(tmp_path / "hf"),
        "HF_LEROBOT_HOME": str(tmp_path / "lerobot"),
    }
    env.pop("HF_HUB_OFFLINE", None)
    repo_root = str(__import__("pathlib").Path(__file__).resolve().parents[2])
    result = subprocess.run(
        [sys.executable, "-c", CLIENT_SCRIPT, repo_root], capture_output=True, text=True, env=env, timeout=300
    )
    assert result.returncode == 0, result.stderr[-3000:]
    out = json.loads(result.stdout.strip().splitlines()[-1])
    snapshot = __import__("pathlib").Path(out["snapshot"])
    original = served_store.dataset_dir("motionhub/dog-mocap")
    assert (snapshot / "data/chunk-000/file-000.parquet").read_bytes() == (
        original / "data/chunk-000/file-000.parquet"
    ).read_bytes()
    meta = json.loads((served_store.dataset_dir("motionhub/human-vr-tracks") / "meta/info.json").read_text())
    assert (
        out["frames"] == meta["total_frames"]
        and out["fps"] == 30
        and out["tracker_dims"] == 54
        and out["gmm_dim"] == 48
    )


def test_datasets_pull_from_the_service(server, tmp_path):
    env = {**os.environ, "HF_ENDPOINT": server, "HF_HOME": str(tmp_path / "hf")}
    motionhub = str(__import__("pathlib").Path(sys.executable).with_name("motionhub"))
    result = subprocess.run(
        [motionhub, "datasets", "pull", "motionhub/dog-mocap", "--home", str(tmp_path / "store")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    check = subprocess.run(
        [motionhub, "datasets", "validate", str(tmp_path / "store/datasets/motionhub/dog-mocap")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert check.returncode == 0, check.stdout


def test_revision_refs_tree_and_resolve_headers(server, served_store, tmp_path):
    refs = httpx.get(f"{server}/api/datasets/motionhub/dog-mocap/refs", timeout=30).json()
    assert [t["name"] for t in refs["tags"]] == ["v3.0"]
    info = httpx.get(f"{server}/api/datasets/motionhub/dog-mocap/revision/v3.0", timeout=30).json()
    assert info["sha"] == refs["branches"][0]["targetCommit"] and "meta/info.json" in {
        s["rfilename"] for s in info["siblings"]
    }
    assert info["sha"] == content_revision(served_store.dataset_dir("motionhub/dog-mocap"))  # the revision eval records
    tree = httpx.get(f"{server}/api/datasets/motionhub/dog-mocap/tree/main/meta", timeout=30).json()
    assert {"meta/info.json", "meta/episodes"} <= {e["path"] for e in tree}
    head = httpx.head(f"{server}/datasets/motionhub/dog-mocap/resolve/main/meta/info.json", timeout=30)
    local = served_store.dataset_dir("motionhub/dog-mocap") / "meta/info.json"
    assert head.status_code == 200 and int(head.headers["content-length"]) == local.stat().st_size
    assert head.headers["x-repo-commit"] == info["sha"] and head.headers["etag"].startswith('"')
    part = httpx.get(
        f"{server}/datasets/motionhub/dog-mocap/resolve/{info['sha']}/meta/info.json",
        headers={"Range": "bytes=10-19"},
        timeout=30,
    )
    assert part.status_code == 206 and part.content == local.read_bytes()[10:20]
    missing = httpx.get(f"{server}/api/datasets/motionhub/nope/revision/main", timeout=30)
    assert (
        missing.status_code == 404
        and missing.headers["x-error-code"] == "RepoNotFound"
        and "motionhub/nope" in missing.json()["error"]
    )
    bad_rev = httpx.get(f"{server}/datasets/motionhub/dog-mocap/resolve/v9.9/meta/info.json", timeout=30)
    assert bad_rev.status_code == 404 and bad_rev.headers["x-error-code"] == "RevisionNotFound"
    for ref in ("refs%2Fheads%2Fmain", "refs/heads/main", "refs%2Ftags%2Fv3.0"):  # full refs, encoded as clients do
        r = httpx.get(f"{server}/datasets/motionhub/dog-mocap/resolve/{ref}/meta/info.json", timeout=30)
        assert r.status_code == 200 and r.content == local.read_bytes(), (ref, r.status_code)
        listed = httpx.get(f"{server}/api/datasets/motionhub/dog-mocap/tree/{ref}/meta", timeout=30)
        assert listed.status_code == 200 and {e["path"] for e in listed.json()} == {e["path"] for e in tree}, ref
    assert (
        httpx.get(f"{server}/api/datasets/motionhub/dog-mocap/tree/refs%2Fheads%2Fmain", timeout=30).status_code == 200
    )
    script = (
        "from huggingface_hub import hf_hub_download; print(hf_hub_download('motionhub/dog-mocap', 'meta/info.json', "
        "repo_type='dataset', revision='refs/heads/main', cache_dir='cache'))"
    )
    env = {**os.environ, "HF_ENDPOINT": server, "HF_HUB_DISABLE_PROGRESS_BARS": "1"}
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert Path(done.stdout.strip()).read_bytes() == local.read_bytes()


def test_etags_and_ranges_as_the_hub_clients_rely_on(server, served_store):
    """The ETag is the file's sha256, the same on HEAD and GET and after a restart; ranges answer 206 with
    Content-Range, an unsatisfiable one 416 with ``bytes */size``, a malformed one 400, both in the Hub's error body."""
    path = "meta/info.json"
    local = (served_store.dataset_dir("motionhub/dog-mocap") / path).read_bytes()
    size, url = len(local), f"/datasets/motionhub/dog-mocap/resolve/main/{path}"
    head, get = httpx.head(server + url, timeout=30), httpx.get(server + url, timeout=30)
    assert head.headers["etag"] == get.headers["etag"] == f'"{hashlib.sha256(local).hexdigest()}"'
    proc, again = start_server(served_store)
    try:
        assert httpx.head(again + url, timeout=30).headers["etag"] == head.headers["etag"]
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    for asked, start in (("bytes=10-", 10), ("bytes=-5", size - 5)):
        r = httpx.get(server + url, headers={"Range": asked}, timeout=30)
        assert r.status_code == 206 and r.content == local[start:], asked
        assert r.headers["content-range"] == f"bytes {start}-{size - 1}/{size}", asked
    r = httpx.get(server + url, headers={"Range": f"bytes={size}-"}, timeout=30)
    assert r.status_code == 416 and r.headers["content-range"] == f"bytes */{size}"
    assert r.headers["x-error-code"] == "RangeNotSatisfiable" and str(size) in r.json()["error"]
    r = httpx.get(server + url, headers={"Range": "items=0-1"}, timeout=30)
    assert r.status_code == 400 and r.headers["x-error-code"] == "BadRequest" and "bytes" in r.json()["error"]
    unknown = httpx.get(f"{server}/no/such/route/at/all", timeout=30)
    assert unknown.status_code == 404 and "error" in unknown.json() and "x-error-code" in unknown.headers


def test_catalogue(server):
    datasets = httpx.get(f"{server}/v1/datasets", timeout=30).json()
    assert datasets["count"] == 3 and {d["repo_id"] for d in datasets["data"]} == {
        "motionhub/dog-mocap",
        "motionhub/human-vr-tracks",
        "motionhub/icub-retargets",
    }
    human = httpx.get(f"{server}/v1/datasets/motionhub/human-vr-tracks", timeout=30).json()
    assert human["publishable"] is False and any("Human3.6M" in s["licence"] for s in human["sources"].values())
    assert (
        "observation.trackers" in human["features"]
        and len(human["episode_list"]) == len(HUMAN_CLIPS)
        and "# motionhub/human-vr-tracks" in human["card"]
    )
    models = httpx.get(f"{server}/v1/models", timeout=30).json()
    assert sorted(m["repo_id"] for m in models["data"]) == [
        "motionhub/dog-gmm-half-pose",
        "motionhub/dogcode",
        "motionhub/lifting-stgnet",
        "motionhub/mann-icub",
    ]
    model = httpx.get(f"{server}/v1/models/motionhub/dog-gmm-half-pose", timeout=30).json()
    assert model["config"]["n_components"] == 10
    unknown = httpx.get(f"{server}/v1/datasets/motionhub/nope", timeout=30)
    assert unknown.status_code == 404 and "motionhub/nope" in unknown.json()["detail"]


def test_scoring_json_bvh_parquet_and_report(server, dog_poses, tmp_path):
    r = httpx.post(
        f"{server}/v1/eval/score", json={"motion": {"fps": 60, "poses": dog_poses[:300].tolist()}}, timeout=60
    )
    assert r.status_code == 200, r.text
    assert r.headers["connection"] == "close"  # the next score may go to another worker process
    body = r.json()
    assert body["frames"] == 300 and set(body["scores"]) == {
        "gmm_half_pose"
    }  # the default pose scores that this store has
    with httpx.Client(base_url=server, timeout=60) as client:  # a keep-alive client reconnects by itself
        assert all(
            client.post("/v1/eval/score", json={"motion": {"fps": 60, "poses": dog_poses[:30].tolist()}}).status_code
            == 200
            for _ in range(3)
        )
    assert len(body["scores"]["gmm_half_pose"]["per_frame"]) == 300
    report = httpx.get(f"{server}/v1/reports/{body['report_id']}", timeout=60)
    assert report.status_code == 200 and report.content[:4] == b"RRF2"
    from hub.rerun_views import layout_problems

    (tmp_path / "score.rrd").write_bytes(report.content)
    assert layout_problems(tmp_path / "score.rrd") == []
    bvh = gzip.decompress(shared_path("quadruped/ai4animation_mann_dog_bvh/D1_010_KAN01_002.bvh.gz").read_bytes())
    both = httpx.post(
        f"{server}/v1/eval/score?metrics=gmm_half_pose,jitter",
        json={"motion": {"fps": 60, "poses": dog_poses[:30].tolist()}},
        timeout=30,
    )
    assert (
        set(both.json()["scores"]) == {"gmm_half_pose", "jitter"} and both.json()["scores"]["jitter"]["unit"] == "m/s^3"
    )
    missing = httpx.post(
        f"{server}/v1/eval/score?metrics=gmm_full_window",
        json={"motion": {"fps": 60, "poses": dog_poses[:30].tolist()}},
        timeout=30,
    )
    assert missing.status_code == 409 and "motionhub eval run datasets" in missing.json()["detail"]
    r = httpx.post(
        f"{server}/v1/eval/score?metrics=gmm_half_pose", content=bvh, headers={"content-type": "text/plain"}, timeout=60
    )
    assert r.status_code == 200 and r.json()["frames"] == 155
    buf = io.BytesIO()
    pq.write_table(
        pa.table(
            {
                "observation.state": pa.FixedSizeListArray.from_arrays(
                    pa.array(dog_poses[:50].ravel(), pa.float32()), 129
                ),
                "timestamp": pa.array(np.arange(50) / 60, pa.float32()),
            }
        ),
        buf,
    )
    r = httpx.post(
        f"{server}/v1/eval/score",
        content=buf.getvalue(),
        headers={"content-type": "application/vnd.apache.parquet"},
        timeout=60,
    )
    assert r.status_code == 200 and r.json()["frames"] == 50 and abs(r.json()["fps"] - 60) < 0.01


MALFORMED = [  # (content type, body, what the 4xx says, the status: 422 for what is sent, 415 for its type)
    ("application/json", b"not json", "not valid JSON", 422),
    ("application/json", b'{"motion": {"poses": [[1, 2]]}}', "129 numbers per pose", 422),
    ("application/json", b'{"motion": {"poses": []}}', "at least 1 item", 422),
    ("application/json", b'{"motion": {"fps": -1, "poses": [[0]]}}', "greater than or equal to 1", 422),
    ("application/json", b'{"motion": {"fps": 60}}', "poses", 422),
    ("application/json", b'{"motion": {"poses": [[0]]}, "metrics": ["fid"]}', "metrics", 422),
    ("text/plain", b"HIERARCHY\nROOT Hips\n{\n", "uploaded BVH", 422),
    ("application/vnd.apache.parquet", b"PAR1garbage", "not a readable parquet", 422),
    ("image/png", b"\x89PNG", "content-type", 415),
]


@pytest.mark.parametrize("content_type, body, reason, status", MALFORMED)
def test_malformed_motions_get_4xx_with_the_reason(server, content_type, body, reason, status):
    r = httpx.post(f"{server}/v1/eval/score", content=body, headers={"content-type": content_type}, timeout=30)
    assert r.status_code == status, r.text
    assert reason in r.text


def test_unknown_metric_and_nan_are_422(server, dog_poses):
    r = httpx.post(
        f"{server}/v1/eval/score?metrics=fid", json={"motion": {"poses": dog_poses[:10].tolist()}}, timeout=30
    )
    assert r.status_code == 422 and "unknown ['fid']" in r.json()["detail"]
    poses = dog_poses[:10].tolist()
    poses[3][5] = 1e400  # infinite in JSON
    r = httpx.post(
        f"{server}/v1/eval/score",
        content=json.dumps({"motion": {"poses": poses}}).replace("Infinity", "1e400"),
        headers={"content-type": "application/json"},
        timeout=30,
    )
    assert r.status_code == 422 and "motion.poses[3][5] is not finite" in r.json()["detail"]


HOSTILE = [
    "../../../etc/passwd",
    "..%2F..%2F..%2Fetc%2Fpasswd",
    "%2e%2e/%2e%2e/etc/passwd",
    "meta/../../dog-mocap/meta/info.json",
    "/etc/passwd",
    "%2Fetc%2Fpasswd",
    "meta/..%2F..%2F..%2F..%2Fetc%2Fpasswd",
    "meta/%00info.json",
    "....//....//etc/passwd",
    "meta/info.json/..",
    "~/.bashrc",
    "C:%5Cwindows%5Cwin.ini",
    "meta//info.json%00.parquet",
    "escape.txt",
]


NORMALISED_TO_A_FOLDER = {"meta/info.json/..": "meta"}  # the client removes the dot segment: the folder meta


@pytest.mark.parametrize("path", HOSTILE)
def test_hostile_paths_never_leave_the_store(server, served_store, path):
    """httpx removes dot segments before sending (RFC 3986), so the service sees a path inside the repo or one that is
    not there: every file request is 404, and a tree request is 404 but where the path became one of the repo's
    folders, whose listing holds only the repo's own files."""
    for url in (
        f"{server}/datasets/motionhub/dog-mocap/resolve/main/{path}",
        f"{server}/motionhub/dog-gmm-half-pose/resolve/main/{path}",
    ):
        r = httpx.get(url, timeout=30)
        assert r.status_code == 404, (url, r.status_code, r.text[:200])
        assert b"root:" not in r.content
    r = httpx.get(f"{server}/api/datasets/motionhub/dog-mocap/tree/main/{path}", timeout=30)
    assert r.status_code == (200 if path in NORMALISED_TO_A_FOLDER else 404), (r.status_code, r.text[:200])
    if r.status_code == 200:
        indexed = {
            s["rfilename"]
            for s in httpx.get(f"{server}/api/datasets/motionhub/dog-mocap", timeout=30).json()["siblings"]
        }
        assert r.json() and all(e["path"].startswith(NORMALISED_TO_A_FOLDER[path] + "/") for e in r.json())
        assert all(e["path"] in indexed or any(f.startswith(e["path"] + "/") for f in indexed) for e in r.json())


def test_symlinks_out_of_the_store_are_not_served(served_store, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("top secret")
    link = served_store.dataset_dir("motionhub/dog-mocap") / "escape.txt"
    link.symlink_to(secret)
    try:
        proc, url = start_server(served_store)
        try:
            r = httpx.get(f"{url}/datasets/motionhub/dog-mocap/resolve/main/escape.txt", timeout=30)
            assert r.status_code == 404 and b"top secret" not in r.content
            siblings = httpx.get(f"{url}/api/datasets/motionhub/dog-mocap", timeout=30).json()["siblings"]
            assert "escape.txt" not in {s["rfilename"] for s in siblings}
        finally:
            proc.terminate()
            proc.wait(timeout=20)
    finally:
        link.unlink()


def test_no_route_writes_to_the_store(server):
    for method in ("PUT", "POST", "DELETE", "PATCH"):
        r = httpx.request(method, f"{server}/datasets/motionhub/dog-mocap/resolve/main/meta/info.json", content=b"x")
        assert r.status_code == 405, (method, r.status_code)
    r = httpx.post(f"{server}/api/datasets/motionhub/dog-mocap/commit/main", json={}, timeout=30)
    assert r.status_code in (404, 405)


def test_body_limit_gives_413(served_store):
    proc, url = start_server(served_store, "--max-body-mb", "0.5")
    try:
        r = httpx.post(
            f"{url}/v1/eval/score", content=b"x" * (1024 * 1024), headers={"content-type": "text/plain"}, timeout=30
        )
        assert r.status_code == 413 and "over the limit" in r.json()["detail"]

        def chunks():  # no Content-Length: the limit is counted as the body arrives
            for _ in range(16):
                yield b"x" * 65536

        r = httpx.post(f"{url}/v1/eval/score", content=chunks(), headers={"content-type": "text/plain"}, timeout=30)
        assert r.status_code == 413 and "over the limit" in r.json()["detail"]
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def test_health_ready_and_docs(server):
    assert httpx.get(f"{server}/health", timeout=30).json() == {"status": "ok"}
    ready = httpx.get(f"{server}/ready", timeout=30).json()
    assert ready["ready"] and ready["datasets"] == 3 and ready["metrics"] == ["gmm_half_pose", "jitter"]
    assert httpx.get(f"{server}/docs", timeout=30).status_code == 200
    openapi = httpx.get(f"{server}/openapi.json", timeout=30).json()
    assert "/v1/eval/score" in openapi["paths"]
    assert "frames of a motion in: 100000" in openapi["info"]["description"]  # the limits, from the settings
    body = openapi["paths"]["/v1/eval/score"]["post"]["requestBody"]["content"]["application/json"]["schema"]
    assert "$ref" not in json.dumps(body) and body["properties"]["motion"]["properties"]["fps"]["minimum"] == 1


def _snapshot(url: str, repo_id: str, cache: Path) -> subprocess.CompletedProcess:
    """The unchanged ``snapshot_download`` of a model repository from the service, in a fresh process and cache."""
    script = f"from huggingface_hub import snapshot_download; print(snapshot_download({repo_id!r}, cache_dir={str(cache)!r}))"
    env = {**os.environ, "HF_ENDPOINT": url, "HF_HUB_DISABLE_PROGRESS_BARS": "1"}
    env.pop("HF_HUB_OFFLINE", None)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)


def test_a_checkpoint_trained_while_serving_is_served_without_a_restart(served_store, tmp_path):
    """A store without Dog Code: the service answers 409 for mapping; ``motionhub models train`` writes the checkpoint
    while it runs; then the catalogue lists it, snapshot_download gets it, mapping uses it, and a rewritten card is
    served with its new sha and ETag, all without a restart."""
    import shutil
    import time

    from model_zoo.registry import method, refresh_card

    home = tmp_path / "hub"
    for sub in ("datasets/motionhub/dog-mocap", "datasets/motionhub/human-vr-tracks"):
        shutil.copytree(served_store.root / sub, home / sub)
    proc, url = start_server(HubStore(home))
    try:
        from hub.datasets.frames import episode_frames, read_frames
        from hub.rotations import matrix_to_quat, rot6d_to_matrix

        real = episode_frames(read_frames(home / "datasets/motionhub/human-vr-tracks"), 0)["observation.trackers"]
        real = real[:120].reshape(-1, 6, 9).astype(np.float64)  # 4 s of a real walk's six trackers
        quats = matrix_to_quat(rot6d_to_matrix(real[..., 3:]))
        trackers = {"fps": 30, "trackers": np.concatenate([real[..., :3], quats], axis=-1).tolist()}
        assert httpx.post(f"{url}/v1/map/human-to-quadruped", json=trackers, timeout=30).status_code == 409
        train = [str(Path(sys.executable).with_name("motionhub")), "models", "train", "dogcode", "--home", str(home)]
        done = subprocess.run(
            [*train, "--steps", "4", "--set", "rear_steps=2"], capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr
        time.sleep(1.1)  # the index re-reads the store at most once a second
        listed = httpx.get(f"{url}/v1/models", timeout=30).json()["data"]
        assert "motionhub/dogcode" in [m["repo_id"] for m in listed]
        fetched = _snapshot(url, "motionhub/dogcode", tmp_path / "cache")
        assert fetched.returncode == 0, fetched.stderr
        local = Path(fetched.stdout.strip().splitlines()[-1])
        path = home / "models/motionhub/dogcode"
        assert (local / "model.safetensors").read_bytes() == (path / "model.safetensors").read_bytes()
        mapped = httpx.post(f"{url}/v1/map/human-to-quadruped", json=trackers, timeout=60)
        assert mapped.status_code == 200 and mapped.json()["revision"] == content_revision(path)

        refresh_card(
            method("dogcode"),
            path,
            {
                "table": {"full_pose": {"method": 1.0, "IK": 2.0}},
                "test_clips": ["x"],
                "test_seconds": 1.0,
                "date": "2026-12-15",
            },
        )
        time.sleep(1.1)
        info = httpx.get(f"{url}/api/models/motionhub/dogcode", timeout=30).json()
        head = httpx.head(f"{url}/motionhub/dogcode/resolve/main/README.md", timeout=30)
        assert info["sha"] == content_revision(path) != mapped.json()["revision"]
        assert {"model.safetensors", "README.md", "config.json"} <= {s["rfilename"] for s in info["siblings"]}
        assert head.headers["etag"].strip('"') == hashlib.sha256((path / "README.md").read_bytes()).hexdigest()
        assert int(head.headers["content-length"]) == (path / "README.md").stat().st_size
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def test_reports_are_found_by_every_worker(served_store, dog_poses):
    """With ``serve --workers 2`` each scoring reply closes its connection, so the report requests land on either
    worker: every one must find its report (they live in the store's reports/ folder, not in a worker's memory)."""
    proc, url = start_server(served_store, "--workers", "2")
    try:
        ids = [
            httpx.post(
                f"{url}/v1/eval/score",
                json={"motion": {"fps": 60, "poses": dog_poses[k : k + 20].tolist()}},
                timeout=60,
            ).json()["report_id"]
            for k in range(6)
        ]
        for report_id in ids * 2:  # a new connection each, the second round served from the rendered files
            r = httpx.get(f"{url}/v1/reports/{report_id}", timeout=60)
            assert r.status_code == 200 and r.content[:4] == b"RRF2", (report_id, r.status_code)
    finally:
        proc.terminate()
        proc.wait(timeout=20)
