"""``motionhub/video-lifted-animal`` built from real 2D keypoints (a subset, a few-step STGNet): validated, loaded with
LeRobotDataset, downloaded from a real ``motionhub serve`` with ``snapshot_download``, viewed; push refuses it when
built with the unpublishable horse tracks."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hub.datasets import dataset_spec
from hub.datasets.build import build_dataset
from hub.datasets.publish import push_dataset, unpublishable_sources
from hub.datasets.validate import validate_dataset
from hub.errors import PublishRefusedError
from model_zoo.registry import dataset_kinds
from tests.api.conftest import start_server
from tests.conftest import copy_store, shared_path

MOTIONHUB = str(Path(sys.executable).with_name("motionhub"))
CLIPS = "badja/rs_dog,badja/cat_jump,tleap/001,benchmark/*"  # the few-step STGNet holds out D1_049_KAN01_001
REPO = "motionhub/video-lifted-animal"


def _motionhub(*args: str, home: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MOTIONHUB_HOME": str(home)}
    return subprocess.run([MOTIONHUB, *args], capture_output=True, text=True, timeout=600, env=env)


@pytest.fixture(scope="module")
def video_store(served_store, tmp_path_factory):
    shared_path("video2d/badja/joint_annotations/rs_dog.json")
    store = copy_store(served_store, tmp_path_factory.mktemp("video") / "hub")  # has a few-step STGNet
    kinds = dataset_kinds()
    spec = dataset_spec("video-lifted-animal", shared_path("video2d"), clips=CLIPS.split(","), kinds=kinds, store=store)
    build_dataset(spec, store, kinds=kinds)  # in-process (the command line is run below, with --with-unpublishable)
    return store


def test_it_validates_and_says_what_each_episode_is(video_store):
    root = video_store.dataset_dir(REPO)
    report = validate_dataset(root, dataset_kinds())
    assert report.ok, report.text()
    meta = json.loads((root / "meta/motionhub.json").read_text())
    episodes = {e["clip"]: e for e in meta["episodes"]}
    assert {"badja/rs_dog", "badja/cat_jump", "tleap/001"} <= set(episodes)
    assert episodes["badja/rs_dog"]["annotated_frames"] == episodes["badja/rs_dog"]["frames"] == 201
    cat = episodes["badja/cat_jump"]
    assert 0 < cat["annotated_frames"] < cat["frames"] and cat["animal"] == "cat"
    bench = [e for c, e in episodes.items() if c.startswith("benchmark/")]
    assert bench and all(e["ground_truth"] and e["camera"]["image_size_known"] for e in bench)
    assert meta["publishable"] is True and {s["licence"] for s in meta["sources"].values()} == {
        "MIT",
        "Apache-2.0",
        "CC BY-NC 4.0",
    }
    assert "CC BY-NC 4.0" in (root / "README.md").read_text()


def test_lerobot_loads_it_and_snapshot_download_fetches_it(video_store, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = video_store.dataset_dir(REPO)
    ds = LeRobotDataset(REPO, root=root)
    assert ds.fps == 30 and ds[0]["observation.state"].shape[0] == 19 and ds[0]["action"].shape[0] == 12
    truth = np.array([float(ds[k]["reference.has_truth"].reshape(-1)[0]) for k in range(0, len(ds), 10)])
    assert truth.any() and not truth.all()
    proc, url = start_server(video_store)
    try:
        script = (
            "from huggingface_hub import snapshot_download; "
            f"print(snapshot_download({REPO!r}, repo_type='dataset', cache_dir={str(tmp_path / 'hf')!r}))"
        )
        env = {**os.environ, "HF_ENDPOINT": url}
        env.pop("HF_HUB_OFFLINE", None)
        got = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert got.returncode == 0, got.stderr[-3000:]
    snapshot = Path(got.stdout.strip().splitlines()[-1])
    assert (snapshot / "meta/info.json").read_bytes() == (root / "meta/info.json").read_bytes()


def test_view_draws_the_dog_aliengo_and_the_2d(video_store, tmp_path):
    from hub.rerun_views import read_back

    out = tmp_path / "v.rrd"
    viewed = _motionhub(
        "datasets", "view", "video-lifted-animal", "--episode", "0", "--save", str(out), home=video_store.root
    )
    assert viewed.returncode == 0, viewed.stderr[-3000:]
    _, data = read_back(out)
    assert any(p.startswith("/world/aliengo") for p in data) and "/world/keypoints_2d" in data


def test_with_the_horse_tracks_it_cannot_be_pushed(served_store, tmp_path):
    store = copy_store(served_store, tmp_path / "hub")
    built = _motionhub(
        "datasets",
        "build",
        "video-lifted-animal",
        "--with-unpublishable",
        "--clips",
        "auburn/20210201_Charles*",
        home=store.root,
    )
    assert built.returncode == 0, built.stderr[-3000:]
    root = store.dataset_dir(REPO)
    assert unpublishable_sources(root) == ["Auburn horse gait DeepLabCut tracks (CC BY-NC-ND 4.0)"]
    with pytest.raises(PublishRefusedError, match="CC BY-NC-ND"):
        push_dataset(root, "someone/video-lifted-animal")
    demo = _motionhub(
        "datasets", "build", "video-lifted-animal", "--source", str(tmp_path / "nowhere"), home=store.root
    )
    assert demo.returncode == 1 and "does not exist" in demo.stderr
