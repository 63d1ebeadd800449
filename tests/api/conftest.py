"""A real uvicorn process on a loopback port, serving a small store built from real data."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from api.readiness import wait_until_ready
from eval.gmm import GMMConfig, PoseGMM, pose_features
from hub.datasets.frames import read_frames
from hub.store import HubStore
from tests.conftest import copy_store

MOTIONHUB = str(Path(sys.executable).with_name("motionhub"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def served_store(real_store, tmp_path_factory) -> HubStore:
    """The real store plus a GMM fit and a tiny Dog Code checkpoint: what the service serves in the tests."""
    store = copy_store(real_store, tmp_path_factory.mktemp("served") / "hub")
    dog = store.dataset_dir("motionhub/dog-mocap")
    info_names = __import__("json").loads((dog / "meta/info.json").read_text())["features"]["observation.state"][
        "names"
    ]
    frames = read_frames(dog)
    features, names = pose_features(frames["observation.state"], info_names, "half")
    gmm = PoseGMM.fit(features, GMMConfig(part="half", feature_names=names, max_iter=50))
    gmm.save_pretrained(store.model_dir(f"motionhub/{gmm.config.name}"))
    _tiny_dogcode(store)
    _tiny_lifting(store)
    _tiny_mann(store)
    return store


def _tiny_dogcode(store: HubStore) -> None:
    """A Dog Code checkpoint trained for a few steps on the served data (the routes, not the quality, are under test)."""
    from model_zoo.dogcode.configuration import preset
    from model_zoo.dogcode.method import METHOD, repo_id
    from model_zoo.dogcode.training import train
    from model_zoo.registry import save_checkpoint

    cfg = preset("budget", encoder_hidden=16, decoder_hidden=24, batch_size=8, steps=4, rear_steps=2, test_clips=())
    model, record, info = train(
        cfg, store.dataset_dir("motionhub/dog-mocap"), store.dataset_dir("motionhub/human-vr-tracks")
    )
    save_checkpoint(METHOD, model, store.model_dir(repo_id("ours")), record, info, preset="test", dataset_revisions={})


def _tiny_lifting(store: HubStore) -> None:
    """An STGNet trained a few steps on the served data (``POST /v1/lift``'s plumbing, not its accuracy)."""
    from model_zoo.registry import method, train_into_store

    lifting = method("lifting")
    overrides = {"steps": 3, "batch_size": 16, "joint_features": 4, "test_clips": ("D1_049_KAN01_001",)}
    train_into_store(lifting, store, "stgnet", lifting.config("budget", "stgnet", overrides), "budget")


def _tiny_mann(store: HubStore) -> None:
    """A MANN trained one small epoch on the served iCub retargets (the generation routes, not the walking)."""
    from model_zoo.registry import method, train_into_store

    mann = method("mann")
    train_into_store(
        mann,
        store,
        "episodes",
        mann.config("budget", "episodes", {"hidden": 32, "gating_hidden": 8, "epochs": 1, "candidates": 1}),
        "budget",
    )


def start_server(store: HubStore, *extra: str) -> tuple[subprocess.Popen, str]:
    port = _free_port()
    proc = subprocess.Popen(
        [MOTIONHUB, "serve", "--port", str(port), "--home", str(store.root), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        env={**os.environ, "MOTIONHUB_HOME": str(store.root)},
    )
    url = f"http://127.0.0.1:{port}"
    if wait_until_ready(url, timeout_s=60):
        return proc, url
    proc.kill()
    raise RuntimeError(f"motionhub serve did not become ready: {proc.stdout.read().decode()[-2000:]}")


@pytest.fixture(scope="session")
def server(served_store):
    proc, url = start_server(served_store)
    yield url
    proc.terminate()
    proc.wait(timeout=20)


@pytest.fixture(scope="session")
def dog_poses(served_store) -> np.ndarray:
    frames = read_frames(served_store.dataset_dir("motionhub/dog-mocap"))
    return frames["observation.state"][frames["episode_index"] == 0]


# what a card may hold that a page must show as text
HOSTILE = "<script>document.title='pwned'</script> <img src=x onerror=alert(1)>"


@pytest.fixture(scope="session")
def page_store(served_store, tmp_path_factory):
    """The served store, its dog-mocap card carrying HTML a page must show as text, and a suite's report."""
    from eval.registry import SuiteResult
    from eval.reports import write_report

    store = copy_store(served_store, tmp_path_factory.mktemp("pages") / "hub")
    card = store.dataset_dir("motionhub/dog-mocap") / "README.md"
    card.write_text(card.read_text() + f"\n\n## Notes\n\n{HOSTILE}\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
    result = SuiteResult("datasets", {"episodes": 3}, [("episodes", 3, "")], checks={"built": True})
    write_report(result, store.root / "eval" / "datasets", command="motionhub eval run datasets")
    return store


@pytest.fixture(scope="session")
def site(page_store):
    proc, url = start_server(page_store)
    yield url
    proc.terminate()
    proc.wait(timeout=20)
