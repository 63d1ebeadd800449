"""Batch work on Ray (``hub.distributed``), with a real Ray: a local one started by the command, a two-node cluster
started by the test; the in-process and Ray paths write the same bytes, a killed worker is restarted, a bad file is
reported with its reason and the others written. (The lifting batch on Ray: tests/model_zoo/test_lifting.py.)"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from api.cli.main import main as cli
from tests.conftest import ICUB_CLIPS, shared_path

pytest.importorskip("ray", reason='Ray is not installed (pip install -e ".[ray]"): the Ray tests are skipped')

DOG_BVH = "quadruped/ai4animation_mann_dog_bvh"
RAY = str(Path(sys.executable).parent / "ray")


def _dog_folder(tmp_path: Path, clips: int, corrupt: bool = True) -> Path:
    """``clips`` real dog BVHs (and a truncated one) in a folder."""
    folder = tmp_path / "dogs"
    folder.mkdir()
    for path in sorted(shared_path(DOG_BVH).glob("D1_0*_KAN01_001.bvh.gz"))[:clips]:
        shutil.copy(path, folder / path.name)
    if corrupt:
        (folder / "cut.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n")
    return folder


def _outputs(folder: Path) -> dict[str, bytes]:
    """The batch's output files (not its summary) by name."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.name != "summary.json"}


def test_retarget_a_folder_on_ray_writes_what_the_serial_run_writes_and_reports_the_bad_file(tmp_path, capsys):
    folder = _dog_folder(tmp_path, 3)
    args = ["retarget", str(folder), "--robot", "aliengo", "--out-dir"]
    assert cli([*args, str(tmp_path / "serial")]) == 1
    assert "4 inputs: 3 retargeted, 0 already done, 1 failed" in capsys.readouterr().out
    assert cli([*args, str(tmp_path / "ray"), "--ray", "--workers", "2"]) == 1
    printed = capsys.readouterr().out
    assert "4 inputs: 3 retargeted, 0 already done, 1 failed" in printed and "on a local Ray (2 workers)" in printed
    serial, on_ray = _outputs(tmp_path / "serial"), _outputs(tmp_path / "ray")
    assert len(serial) == 3 and serial == on_ray
    summary = json.loads((tmp_path / "ray" / "summary.json").read_text())
    assert [Path(f["file"]).name for f in summary["failed"]] == ["cut.bvh"]
    assert "cut.bvh" in summary["failed"][0]["error"] and "SourceFormatError" in summary["failed"][0]["error"]
    assert len(summary["workers"]) == 2  # both actors took files
    assert json.loads(serial["D1_001_KAN01_001.json"])["LoopMode"] == "Clamp"


def test_a_worker_killed_mid_batch_is_restarted_and_every_output_is_right(tmp_path):
    """The first worker to finish a file is killed (SIGKILL) while it holds the next: Ray restarts it and sends the
    file again; every output equals the serial one and no temporary file is left in OUT."""
    from api.cli.retarget import Retarget
    from hub.batch import plan_jobs, run_batch
    from hub.distributed import Runner

    folder = _dog_folder(tmp_path, 6, corrupt=False)
    suffixes = (".bvh.gz",)
    serial = run_batch(plan_jobs(folder, tmp_path / "serial", suffixes, ".json"), lambda: Retarget("aliengo"))
    killed: list[int] = []

    def kill_the_first(index, result, worker) -> None:
        if not killed:
            killed.append(worker.pid)
            os.kill(worker.pid, signal.SIGKILL)

    jobs = plan_jobs(folder, tmp_path / "ray", suffixes, ".json")
    summary = run_batch(jobs, lambda: Retarget("aliengo"), Runner("local", 2), on_done=kill_the_first)
    assert killed and not summary.failed and len(summary.written) == len(serial.written) == 6
    assert _outputs(tmp_path / "ray") == _outputs(tmp_path / "serial")
    assert not [p for p in (tmp_path / "ray").iterdir() if p.name.startswith(".")]
    assert len(summary.workers) >= 2  # the killed worker's files were redone by its restarted process or the other


def _readme_without_timing(text: str) -> str:
    return "\n".join(line for line in text.splitlines() if not line.startswith(("- Build time:", "- Command:")))


def test_an_icub_build_on_ray_is_the_serial_build_byte_for_byte(tmp_path):
    """``datasets build icub-retargets --ray``: the clips retargeted on two Ray workers, the episodes written here in
    the clips' order; every file of the dataset (its card but for the build time) is the serial build's."""
    human = str(shared_path("human"))
    clips = ",".join(ICUB_CLIPS[:2])
    base = ["datasets", "build", "icub-retargets", "--source", human, "--clips", clips, "--out"]
    assert cli([*base, str(tmp_path / "serial")]) == 0
    assert cli([*base, str(tmp_path / "ray"), "--ray", "--workers", "2"]) == 0
    roots = [tmp_path / store / "datasets" / "motionhub" / "icub-retargets" for store in ("serial", "ray")]
    files = [sorted(p.relative_to(r) for p in r.rglob("*") if p.is_file()) for r in roots]
    assert files[0] == files[1] and len(files[0]) > 5
    for relative in files[0]:
        a, b = ((r / relative).read_bytes() for r in roots)
        if relative.name == "README.md":
            a, b = (_readme_without_timing(x.decode()) for x in (a, b))
        assert a == b, relative
    meta = json.loads((roots[1] / "meta" / "motionhub.json").read_text())
    assert len(meta["episodes"]) == 4 and [e["mirrored"] for e in meta["episodes"]] == [False, True] * 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_cluster(temp_dir: str, port: int) -> None:
    """End the processes of the cluster the test started (those naming its temp dir or its port, and theirs), not
    every Ray of the machine as ``ray stop`` would (a user's own cluster, another test run)."""
    import psutil

    def ours(p) -> bool:
        return any(temp_dir in c or f":{port}" in c or f"={port}" in c for c in p.info["cmdline"] or ())

    started = [p for p in psutil.process_iter(["cmdline"]) if ours(p)]
    for process in {q.pid: q for p in started for q in (p, *p.children(recursive=True))}.values():
        try:
            process.kill()
        except psutil.NoSuchProcess:
            pass


def test_a_two_node_cluster_on_this_machine_gets_the_work(tmp_path, capsys):
    """``ray start --head`` and a second ``ray start --address`` (one CPU each), the batch sent with ``--ray
    HOST:PORT``: files done on both nodes; the cluster's processes ended at the end whatever happens."""
    import tempfile

    folder = _dog_folder(tmp_path, 4, corrupt=False)
    port = _free_port()
    address, temp_dir = f"127.0.0.1:{port}", tempfile.mkdtemp(prefix="mh-ray-", dir="/tmp")  # short: Ray's sockets
    node = ["--num-cpus", "1", "--node-ip-address", "127.0.0.1", "--disable-usage-stats"]
    head = ["--head", "--port", str(port), "--include-dashboard", "false", "--temp-dir", temp_dir]
    try:
        subprocess.run([RAY, "start", *head, *node], check=True, capture_output=True, timeout=120)
        subprocess.run([RAY, "start", "--address", address, *node], check=True, capture_output=True, timeout=120)
        out = tmp_path / "out"
        args = ["retarget", str(folder), "--robot", "a1", "--out-dir", str(out), "--ray", address, "--workers", "2"]
        assert cli(args) == 0
        assert f"on the Ray cluster at {address} (2 workers)" in capsys.readouterr().out
        summary = json.loads((out / "summary.json").read_text())
        nodes = {w.split(":")[0] for w in summary["workers"]}
        assert len(summary["written"]) == 4 and len(nodes) == 2, summary["workers"]
    finally:
        _stop_cluster(temp_dir, port)
        shutil.rmtree(temp_dir, ignore_errors=True)


def test_runner_options_are_checked(tmp_path, capsys):
    folder = _dog_folder(tmp_path, 1, corrupt=False)
    args = ["retarget", str(folder), "--robot", "aliengo", "--out-dir", str(tmp_path / "o")]
    assert cli([*args, "--workers", "2"]) == 1 and "--workers goes with --ray" in capsys.readouterr().err
    assert cli([*args, "--ray", "--workers", "0"]) == 1 and "at least 1" in capsys.readouterr().err
    assert cli([*args, "--out-format", "csv"]) == 1 and "json, txt, npz" in capsys.readouterr().err
    one = ["retarget", str(next(folder.iterdir())), "--robot", "aliengo", "--out", str(tmp_path / "x.json")]
    assert cli([*one, "--ray"]) == 1 and "--ray goes with --out-dir" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
