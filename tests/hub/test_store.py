"""The store keeps what it had when a build fails: an exception, a process killed while building, or killed just
after the new version went in (the old one not yet deleted)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from hub.store import HubStore

ROOT = Path(__file__).resolve().parents[2]

# A child that builds a new version of datasets/motionhub/x in the store's staging and is killed at the chosen moment:
# "build" while writing it, "swap" right after the exchange (before the old version is deleted).
CHILD = r"""
import shutil, sys, time
from pathlib import Path
from hub.store import HubStore
store, moment = HubStore(sys.argv[1]), sys.argv[2]
if moment == "swap":
    shutil.rmtree = lambda *a, **k: (print("swapped", flush=True), time.sleep(60))
with store.staging(store.dataset_dir("motionhub/x")) as tmp:
    tmp.mkdir()
    (tmp / "part-1").write_text("new")
    if moment == "build":
        print("building", flush=True)
        time.sleep(60)
    (tmp / "part-2").write_text("new")
"""


def _version(store: HubStore) -> dict[str, str]:
    root = store.dataset_dir("motionhub/x")
    return {p.name: p.read_text() for p in sorted(root.iterdir())}


def _old(store: HubStore) -> None:
    with store.staging(store.dataset_dir("motionhub/x")) as tmp:
        tmp.mkdir()
        for name in ("part-1", "part-2"):
            (tmp / name).write_text("old")


def _killed_at(store: HubStore, moment: str) -> None:
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(store.root), moment],
        stdout=subprocess.PIPE,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert child.stdout.readline().strip() in (b"building", b"swapped")
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=10)


def test_an_exception_while_building_keeps_the_old_version(tmp_path):
    store = HubStore(tmp_path)
    _old(store)
    try:
        with store.staging(store.dataset_dir("motionhub/x")) as tmp:
            tmp.mkdir()
            (tmp / "part-1").write_text("new")
            raise RuntimeError("a source file broken mid-way")
    except RuntimeError:
        pass
    assert _version(store) == {"part-1": "old", "part-2": "old"} and not list((tmp_path / "tmp").iterdir())


def test_a_build_killed_midway_keeps_the_old_version_and_its_leftovers_go(tmp_path):
    store = HubStore(tmp_path)
    _old(store)
    _killed_at(store, "build")
    assert _version(store) == {"part-1": "old", "part-2": "old"}
    assert len(list((tmp_path / "tmp").iterdir())) == 1  # the killed build's half
    _old(store)  # the next build clears it
    assert not list((tmp_path / "tmp").iterdir())


def test_killed_right_after_the_swap_the_new_version_is_whole(tmp_path):
    store = HubStore(tmp_path)
    _old(store)
    _killed_at(store, "swap")
    assert _version(store) == {"part-1": "new", "part-2": "new"}  # never a mix, never none
    time.sleep(0.1)
    _old(store)
    assert not list((tmp_path / "tmp").iterdir())
