"""Datasets built from a few real clips each (fast), loaded with lerobot, validated, published."""

from __future__ import annotations

import gzip
import json
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from hub.constants import MOTIONHUB_META_FILE
from hub.datasets import dataset_spec
from hub.datasets.build import build_dataset
from hub.datasets.frames import read_frames
from hub.datasets.human_vr import expected_frames
from hub.datasets.publish import push_dataset
from hub.datasets.validate import validate_dataset
from hub.datasets.view import record_episode
from hub.errors import BuildError, NotFoundError, PublishRefusedError
from hub.formats import read_bvh
from hub.human_body import TRACKERS, canonical_human
from hub.kinematics import pose_fk
from hub.rerun_views import layout_problems, read_back
from hub.rotations import rot6d_to_matrix
from hub.skeleton import Skeleton
from hub.store import HubStore, content_revision
from tests.conftest import DOG_CLIPS, HUMAN_CLIPS, shared_path

MOTIONHUB = [str(Path(sys.executable).with_name("motionhub"))]


@pytest.fixture(scope="session")
def dog_root(real_store) -> Path:
    return real_store.dataset_dir("motionhub/dog-mocap")


@pytest.fixture(scope="session")
def human_root(real_store) -> Path:
    return real_store.dataset_dir("motionhub/human-vr-tracks")


def _load(root: Path, repo_id: str, monkeypatch):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    monkeypatch.setenv("HF_HUB_OFFLINE", "1")  # a built dataset needs no network
    return LeRobotDataset(repo_id, root=root)


# -- dog-mocap -----------------------------------------------------------------------------------
def test_dog_mocap_has_every_clip_twice_at_60_fps_and_lerobot_loads_it(dog_root, monkeypatch):
    source = shared_path("quadruped/ai4animation_mann_dog_bvh")
    source_frames = sum(read_bvh(source / f"{c}.bvh.gz").num_frames for c in DOG_CLIPS)
    ds = _load(dog_root, "motionhub/dog-mocap", monkeypatch)
    assert ds.fps == 60 and ds.num_episodes == 2 * len(DOG_CLIPS) and len(ds) == 2 * source_frames
    item = ds[10]
    assert item["observation.state"].shape == (129,) and item["observation.joint_positions"].shape == (81,)
    meta = json.loads((dog_root / MOTIONHUB_META_FILE).read_text())
    assert item["task"] == meta["episodes"][0]["task"]
    assert [e["mirrored"] for e in meta["episodes"]] == [False, True] * len(DOG_CLIPS)
    assert [e["clip"] for e in meta["episodes"][::2]] == [e["clip"] for e in meta["episodes"][1::2]]
    frames = read_frames(dog_root)
    assert np.array_equal(np.unique(frames["episode.mirrored"][frames["episode_index"] % 2 == 1]), [1])
    names = ds.meta.features["observation.state"]["names"]
    assert names[:2] == ["Hips.rot6d.0", "Hips.rot6d.1"] and names[-1] == "Hips.pos.z" and "LeftArm.rot6d.0" in names


def test_dog_mocap_rotations_reproduce_positions_through_fk(dog_root):
    skeleton = Skeleton.from_json(dog_root / "meta/skeleton.json")
    frames = read_frames(dog_root)
    fk = pose_fk(skeleton, frames["observation.state"])[0]
    stored = frames["observation.joint_positions"].reshape(len(fk), 27, 3)
    assert np.abs(fk - stored).max() < 1e-5


def test_dog_mocap_tasks_contacts_and_root_trajectory(dog_root):
    frames = read_frames(dog_root)
    tasks = pq.read_table(dog_root / "meta/tasks.parquet").to_pandas()
    assert {"running", "sitting"} <= set(tasks.index)
    episodes = json.loads((dog_root / MOTIONHUB_META_FILE).read_text())["episodes"]
    index = {e["clip"]: e["episode_index"] for e in episodes if not e["mirrored"]}
    by_clip = {e["clip"]: e for e in episodes if not e["mirrored"]}
    run = frames["episode_index"] == index["D1_010_KAN01_002"]
    assert (
        _task_of(dog_root, index["D1_010_KAN01_002"]) == "running"
        and _task_of(dog_root, index["D1_003_KAN01_001"]) == "sitting"
    )
    # measured, the source's name beside it: "sit_stand" whose hips never go below 0.44 m (clips.csv) stands
    assert (
        by_clip["D1_001_KAN01_001"]["source_task"] == "sit_stand" and by_clip["D1_001_KAN01_001"]["task"] == "standing"
    )
    assert by_clip["D1_001_KAN01_001"]["behaviours"].get("sitting", 0.0) == 0.0
    assert sum(by_clip["D1_049_KAN01_001"]["behaviours"].values()) == pytest.approx(1.0, abs=1e-3)
    speed = np.hypot(frames["observation.root_trajectory"][run, 3], frames["observation.root_trajectory"][run, 4])
    assert 3.0 < np.median(speed) < 5.0  # SOURCES: D1_010_KAN01_002 canters at about 4.1 m/s
    sit = frames["episode_index"] == index["D1_003_KAN01_001"]
    assert frames["observation.foot_contacts"][sit][:, 2:].mean() > 0.9  # sitting: hind paws planted
    assert (dog_root / "README.md").read_text().count("CC BY-NC 4.0") >= 1


def _task_of(root: Path, episode: int) -> str:
    return json.loads((root / MOTIONHUB_META_FILE).read_text())["episodes"][episode]["task"]


# -- human-vr-tracks -----------------------------------------------------------------------------
def test_human_vr_tracks_accounts_for_every_clip_after_resampling(human_root, monkeypatch):
    meta = json.loads((human_root / MOTIONHUB_META_FILE).read_text())
    clips = [e["clip"] for e in meta["episodes"]]
    assert len(clips) == len(HUMAN_CLIPS) and set(clips) == set(HUMAN_CLIPS)  # each clip once, none missing
    for e in meta["episodes"]:
        assert e["frames"] == expected_frames(e["source_duration_s"]), e["clip"]
    ds = _load(human_root, "motionhub/human-vr-tracks", monkeypatch)
    assert (
        ds.fps == 30 and ds.num_episodes == len(HUMAN_CLIPS) and len(ds) == sum(e["frames"] for e in meta["episodes"])
    )
    tasks = {e["clip"]: e["task"] for e in meta["episodes"]}
    assert tasks["bandai_namco/dataset-2-takes/dataset-2_wave-left-hand_active_002"] == "wave-left-hand"
    assert tasks["cmu_subject131/131_03"] == "start-hop-stop" and tasks["reactidle/003_genuine"] == "idle"


def test_human_vr_trackers_are_rigid_offsets_of_the_body(human_root):
    skeleton = Skeleton.from_json(human_root / "meta/skeleton.json")
    assert skeleton == canonical_human()
    frames = read_frames(human_root)
    body = frames["reference.mask"].reshape(-1) > 0.5
    pose = frames["reference.pose"][body].astype(np.float64)
    trackers = frames["observation.trackers"][body].reshape(-1, 6, 9).astype(np.float64)
    from hub.kinematics import forward_kinematics_matrices

    n = len(pose)
    mats = np.tile(np.eye(3), (n, skeleton.num_joints, 1, 1))
    rotating = np.nonzero(skeleton.rotating)[0]
    mats[:, rotating] = rot6d_to_matrix(pose[:, :-3].reshape(n, -1, 6))
    pos, world = forward_kinematics_matrices(skeleton, mats, pose[:, -3:])
    for k, tracker in enumerate(TRACKERS):
        j = skeleton.index(tracker.joint)
        expected = pos[:, j] + np.einsum("tij,j->ti", world[:, j], tracker.offset)
        assert np.abs(trackers[:, k, :3] - expected).max() < 1e-5, tracker.name
        assert np.abs(rot6d_to_matrix(trackers[:, k, 3:]) - world[:, j]).max() < 1e-5, tracker.name
    assert frames["observation.tracker_mask"][body].min() == 1.0


def test_human_vr_headset_is_in_front_of_the_eyes_and_feet_trackers_low(human_root):
    frames = read_frames(human_root)
    meta = json.loads((human_root / MOTIONHUB_META_FILE).read_text())
    walk = frames["episode_index"] == next(
        e["episode_index"] for e in meta["episodes"] if e["clip"].endswith("walk_normal_001")
    )
    t = frames["observation.trackers"][walk].reshape(-1, 6, 9)
    assert 1.55 < np.median(t[:, 0, 2]) < 1.8  # headset height while walking
    assert np.median(t[:, 4:, 2]) < 0.2 and 0.8 < np.median(t[:, 3, 2]) < 1.1  # feet low, pelvis at the hips
    head_forward = rot6d_to_matrix(t[:, 0, 3:].astype(np.float64))[:, :, 0]
    velocity = np.diff(t[:, 3, :2], axis=0)
    heading = velocity / np.linalg.norm(velocity, axis=1, keepdims=True)
    assert np.median(np.sum(head_forward[1:, :2] * heading, axis=1)) > 0.9  # the headset looks where the walker goes


def test_real_vr_episode_marks_missing_trackers(human_root):
    frames = read_frames(human_root)
    meta = json.loads((human_root / MOTIONHUB_META_FILE).read_text())
    vr = next(e for e in meta["episodes"] if e["vr_only"])
    rows = frames["episode_index"] == vr["episode_index"]
    mask = frames["observation.tracker_mask"][rows]
    assert mask[:, 3:].max() == 0.0 and frames["reference.mask"][rows].max() == 0.0  # pelvis, feet, body: missing
    assert mask[:, 0].mean() > 0.99 and 0.3 < mask[:, 1].mean() < 0.95  # left hand untracked at the start
    assert np.all(frames["observation.trackers"][rows].reshape(-1, 6, 9)[:, 3:, :3] == 0)


def test_human_vr_card_marks_human36m_and_push_refuses_it(human_root, caplog):
    meta = json.loads((human_root / MOTIONHUB_META_FILE).read_text())
    assert meta["publishable"] is False
    assert "never be published" in (human_root / "README.md").read_text().lower()
    with pytest.raises(PublishRefusedError, match="Human3.6M"):
        push_dataset(human_root, "someone/human-vr-tracks")


def test_push_with_the_flag_warns_and_uses_hf_endpoint(human_root, monkeypatch, caplog):
    from hub.errors import MotionhubError

    monkeypatch.setenv("HF_ENDPOINT", "http://127.0.0.1:9")  # nothing listens on the discard port
    monkeypatch.setenv("HF_TOKEN", "hf_test")
    with (
        caplog.at_level(logging.WARNING, logger="motionhub.datasets"),
        pytest.raises(MotionhubError, match=r"push to http://127.0.0.1:9 failed"),
    ):
        push_dataset(human_root, "someone/human-vr-tracks", allow_unpublishable=True)
    assert any("forbids redistribution" in r.message and "Human3.6M" in r.message for r in caplog.records)


def test_datasets_push_uploads_every_file_and_tags_v3_0(dog_root, tmp_path):
    """``motionhub datasets push`` with the unchanged huggingface_hub against a Hub write API on a loopback port: every
    file of the dataset arrives byte for byte, and the repository is tagged v3.0 as LeRobot's loader expects."""
    import hashlib

    from tests import hub_write_api

    url, received, server = hub_write_api.start(tmp_path / "hub")
    try:
        env = {**os.environ, "HF_ENDPOINT": url, "HF_TOKEN": "hf_test", "HF_HUB_DISABLE_PROGRESS_BARS": "1"}
        home = dog_root.parent.parent.parent
        done = subprocess.run(
            MOTIONHUB + ["datasets", "push", "dog-mocap", "--repo-id", "someone/dog-mocap", "--home", str(home)],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
    finally:
        server.should_exit = True
    assert done.returncode == 0, done.stderr
    repo = received["repos"]["someone/dog-mocap"]
    local = {
        p.relative_to(dog_root).as_posix(): p for p in dog_root.rglob("*") if p.is_file() and ".cache" not in p.parts
    }
    assert set(repo["files"]) == set(local) and repo["tags"] == ["v3.0"] and "tagged v3.0" in done.stdout
    assert all(repo["files"][k] == hashlib.sha256(p.read_bytes()).hexdigest() for k, p in local.items())


# -- validate --------------------------------------------------------------------------------------
def test_validate_passes_on_both(dog_root, human_root):
    for root in (dog_root, human_root):
        report = validate_dataset(root)
        assert report.ok, report.text()


def _copy(root: Path, tmp_path: Path) -> Path:
    out = tmp_path / root.name
    shutil.copytree(root, out)
    return out


def _rewrite(path: Path, column: str, edit) -> None:
    table = pq.read_table(path)
    values = edit(table.column(column).combine_chunks())
    pq.write_table(table.set_column(table.schema.get_field_index(column), column, values), path)


def test_validate_fails_on_a_removed_parquet_file(dog_root, tmp_path):
    root = _copy(dog_root, tmp_path)
    (root / "data/chunk-000/file-000.parquet").unlink()
    report = validate_dataset(root)
    assert not report.ok and "missing: data/chunk-000/file-000.parquet" in report.text()


def test_validate_fails_on_a_nan(dog_root, tmp_path):
    root = _copy(dog_root, tmp_path)

    def put_nan(col):
        flat = col.flatten().to_numpy().copy()
        flat[7 * 81 + 5] = np.nan
        return pa.FixedSizeListArray.from_arrays(pa.array(flat, pa.float32()), 81)

    _rewrite(root / "data/chunk-000/file-000.parquet", "observation.joint_positions", put_nan)
    report = validate_dataset(root)
    assert not report.ok and "FAIL  no NaN or infinite values: in observation.joint_positions (row 7)" in report.text()


def test_validate_fails_on_a_non_monotonic_timestamp(dog_root, tmp_path):
    root = _copy(dog_root, tmp_path)

    def swap(col):
        ts = col.to_numpy().copy()
        ts[[20, 21]] = ts[[21, 20]]
        return pa.array(ts, pa.float32())

    _rewrite(root / "data/chunk-000/file-000.parquet", "timestamp", swap)
    report = validate_dataset(root)
    assert not report.ok and "timestamp not monotonic at frame 21" in report.text()


def test_validate_cli_exits_nonzero_with_the_problem(dog_root, tmp_path):
    root = _copy(dog_root, tmp_path)
    (root / "meta/skeleton.json").unlink()
    result = subprocess.run(
        MOTIONHUB + ["datasets", "validate", str(root)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 1 and "FAIL  meta/skeleton.json present and valid" in result.stdout


# -- builds ----------------------------------------------------------------------------------------
def test_build_is_idempotent(tmp_path):
    store, spec = (
        HubStore(tmp_path / "hub"),
        lambda: dataset_spec(
            "dog-mocap", shared_path("quadruped/ai4animation_mann_dog_bvh"), clips=["D1_009_KAN01_002"]
        ),
    )
    first = build_dataset(spec(), store)
    before = pq.read_table(first / "data/chunk-000/file-000.parquet")
    again = build_dataset(spec(), store)
    assert again == first and pq.read_table(again / "data/chunk-000/file-000.parquet").equals(before)
    assert not list((store.root / "tmp").iterdir())


def _dog_source(folder: Path, broken: bool) -> Path:
    """Two real dog clips, the second cut short when ``broken`` (a source file broken mid-way)."""
    folder.mkdir()
    real = shared_path("quadruped/ai4animation_mann_dog_bvh")
    for clip in ("D1_001_KAN01_001", "D1_003_KAN01_001"):
        data = gzip.decompress((real / f"{clip}.bvh.gz").read_bytes())
        cut = broken and clip == "D1_003_KAN01_001"
        (folder / f"{clip}.bvh.gz").write_bytes(gzip.compress(data[:-20000] if cut else data))
    lines = (real / "clips.csv").read_text().splitlines()
    kept = [line for line in lines[1:] if line.split(",")[1] in ("D1_001_KAN01_001", "D1_003_KAN01_001")]
    (folder / "clips.csv").write_text("\n".join([lines[0], *kept]) + "\n")
    return folder


def test_failed_build_leaves_nothing(tmp_path):
    store = HubStore(tmp_path / "hub")
    with pytest.raises(BuildError, match=r"D1_003_KAN01_001.bvh.gz:\d+: .*nothing was written"):
        build_dataset(dataset_spec("dog-mocap", _dog_source(tmp_path / "dog", broken=True)), store)
    assert not store.dataset_dir("motionhub/dog-mocap").exists() and not list((store.root / "tmp").iterdir())


def test_failed_rebuild_keeps_the_previous_version_served(tmp_path):
    store = HubStore(tmp_path / "hub")
    root = build_dataset(dataset_spec("dog-mocap", _dog_source(tmp_path / "good", broken=False)), store)
    before = content_revision(root)
    with pytest.raises(BuildError, match="nothing was written"):
        build_dataset(dataset_spec("dog-mocap", _dog_source(tmp_path / "bad", broken=True)), store)
    assert content_revision(root) == before and validate_dataset(root).ok
    assert not list((store.root / "tmp").iterdir())


def test_demo_build_without_shared_data(tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("MOTIONHUB_SHARED_DATA", str(tmp_path / "absent"))
    with caplog.at_level(logging.WARNING, logger="motionhub.datasets"):
        spec = dataset_spec("dog-mocap")
    assert spec.from_demo and any("procedural demo motions" in r.message for r in caplog.records)
    root = build_dataset(spec, HubStore(tmp_path / "hub"))
    assert validate_dataset(root).ok
    assert "NOT captured motion" in (root / "README.md").read_text()


# -- view ------------------------------------------------------------------------------------------
def test_view_writes_a_rerun_recording_at_the_dataset_fps(human_root, dog_root, tmp_path):
    from rerun.experimental import RrdReader

    for root, episode in ((dog_root, 0), (human_root, 0)):
        out = record_episode(root, episode, tmp_path / f"{root.name}.rrd")
        schema = RrdReader(str(out)).store().schema()
        assert "/world/skeleton/joints" in schema.entity_paths()
        assert {"frame", "time"} <= {str(c).split(":")[-1].rstrip(")") for c in schema.index_columns()}
        # the time column read back: frame k at k / fps seconds, the dataset's own fps (60 for the dog, 30 for the human)
        fps = json.loads((root / "meta/info.json").read_text())["fps"]
        batches = [
            c.to_record_batch()
            for c in RrdReader(str(out)).store().stream()
            if c.entity_path == "/world/skeleton/joints" and not c.is_static  # the colour and radius are static
        ]
        frames = np.concatenate([b.column("frame").to_numpy() for b in batches])
        seconds = np.concatenate([[t.total_seconds() for t in b.column("time").to_pylist()] for b in batches])
        assert len(frames) > 10 and np.allclose(seconds, frames / fps, atol=1e-6), root.name
        assert layout_problems(out) == [], root.name
    views, data = read_back(tmp_path / f"{dog_root.name}.rrd")
    assert data["/plots/contacts/LeftHand_end"]["SeriesLines:names"] == ["LeftHand_end"]  # the feature's name
    assert {v["origin"] for v in views if v["class"] == "TimeSeries"} == {"plots/contacts", "plots/speed"}
    views, data = read_back(tmp_path / f"{human_root.name}.rrd")
    assert not [v for v in views if v["class"] == "TimeSeries"]  # nothing to plot: no empty panel
    assert data["/world/skeleton_label"]["Points3D:labels"] == ["the human mocap its trackers (green) come from"]
    with pytest.raises(NotFoundError, match="episode 99 does not exist"):
        record_episode(dog_root, 99, tmp_path / "x.rrd")


@pytest.mark.parametrize("verb", ["build", "list", "info", "validate", "push", "pull", "view"])
def test_datasets_verbs_have_help(verb):
    result = subprocess.run(MOTIONHUB + ["datasets", verb, "--help"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and "usage: motionhub datasets" in result.stdout
