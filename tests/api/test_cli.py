"""The motionhub command line, run as a user runs it (a subprocess of the installed console script)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hub.formats import read_bvh
from hub.formats.positions_csv import read_positions_csv
from tests.conftest import shared_path

MOTIONHUB = [str(Path(sys.executable).with_name("motionhub"))]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(MOTIONHUB + list(args), capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "command",
    [
        [],
        ["motion"],
        ["motion", "info"],
        ["motion", "export"],
        ["demo"],
        ["serve"],
        ["eval"],
        ["datasets"],
        ["models"],
        ["models", "train"],
        ["map"],
        ["retarget"],
    ],
)
def test_every_command_has_help(command):
    result = run(*command, "--help")
    assert result.returncode == 0 and "usage: motionhub" in result.stdout


def test_motion_info_reports_frames_fps_joints_duration_units():
    result = run(
        "motion", "info", str(shared_path("quadruped/ai4animation_mann_dog_bvh/D1_010_KAN01_002.bvh.gz")), "--json"
    )
    assert result.returncode == 0, result.stderr
    import json

    info = json.loads(result.stdout)
    assert (info["frames"], info["fps"], info["joints"], info["end_sites"], info["units"]) == (155, 60, 21, 6, "cm")
    assert abs(info["duration_s"] - 154 / 60) < 1e-3


def test_motion_export_positions_csv_and_bvh(tmp_path):
    src = shared_path("human/cmu_subject131/131_01.bvh")
    out = tmp_path / "walk.csv"
    assert run("motion", "export", str(src), "--to", "positions-csv", "--out", str(out)).returncode == 0
    names, times, positions = read_positions_csv(out)
    motion = read_bvh(src)
    assert names == list(motion.skeleton.names) and np.abs(positions - motion.positions()).max() < 1e-6
    assert abs(times[1] - 1 / 120) < 1e-6
    header = out.read_text().splitlines()[0].split(",")
    assert header[:5] == ["frame", "time_s", "Hips_x", "Hips_y", "Hips_z"]
    bvh = tmp_path / "walk.bvh"
    assert run("motion", "export", str(src), "--to", "bvh", "--out", str(bvh)).returncode == 0
    assert np.abs(read_bvh(bvh).positions() - motion.positions()).max() < 1e-6


def test_motion_export_amp_json_between_leg_orders(tmp_path):
    src = shared_path("quadruped/amp_for_hardware/zerenluo123_a1/datasets/mocap_motions_a1/trot0.txt")
    out = tmp_path / "trot0_fr.txt"
    result = run(
        "motion",
        "export",
        str(src),
        "--leg-order",
        "FL_FR_RL_RR",
        "--to",
        "amp-json",
        "--out-leg-order",
        "FR_FL_RR_RL",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    assert run("motion", "info", str(out), "--leg-order", "FR_FL_RR_RL").returncode == 0


def test_bad_input_is_one_clear_line_and_leaves_no_file(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text(shared_path("human/cmu_subject131/131_01.bvh").read_text()[:-5000])
    out = tmp_path / "out.csv"
    result = run("motion", "export", str(bad), "--to", "positions-csv", "--out", str(out))
    assert result.returncode == 1
    assert result.stderr.startswith("error: broken.bvh:") and "Traceback" not in result.stderr
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["broken.bvh"]


def test_export_of_a_skeleton_motion_to_amp_json_explains_why_not(tmp_path):
    result = run(
        "motion",
        "export",
        str(shared_path("quadruped/ai4animation_mann_dog_bvh/D1_010_KAN01_002.bvh.gz")),
        "--to",
        "amp-json",
        "--out",
        str(tmp_path / "x.txt"),
    )
    assert result.returncode == 1 and "retargeting onto a robot" in result.stderr
    assert not (tmp_path / "x.txt").exists()


def test_demo_runs_on_procedural_motions_without_shared_data(tmp_path):
    import os

    env = dict(os.environ, MOTIONHUB_SHARED_DATA=str(tmp_path / "absent"))
    from tests.api.conftest import _free_port

    result = subprocess.run(
        MOTIONHUB
        + [
            "demo",
            "--out",
            str(tmp_path / "demo"),
            "--home",
            str(tmp_path / "hub"),
            "--no-serve",
            "--port",
            str(_free_port()),
            "--train-steps",
            "10",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    assert "procedural demo motions" in result.stderr
    assert len(list((tmp_path / "demo").glob("demo_*.bvh"))) == 7
    assert "motionhub/dog-mocap" in result.stderr and "validate OK" in result.stderr
    assert sorted(p.name for p in (tmp_path / "hub/datasets/motionhub").iterdir()) == [
        "dog-mocap",
        "human-vr-tracks",
        "icub-retargets",
    ]
    assert (
        "snapshot_download('motionhub/dog-mocap'" in result.stderr
        and "/v1/eval/score (120 dog poses) -> {" in result.stderr
    )
    assert (
        "motionhub/dogcode: trained" in result.stderr
        and "/v1/map/human-to-quadruped (" in result.stderr
        and "dog poses at 20 fps" in result.stderr
    )
    for trained in ("motionhub/lifting-stgnet", "motionhub/mann-icub"):
        assert f"{trained}: trained" in result.stderr
    # MANN trained on the 4 s procedural walk diverges: the answer says so (409 and the remedy), never a 500
    assert "/v1/generate/humanoid-walk (a 10 s joypad script) -> " in result.stderr
    assert "internal error" not in result.stderr
    assert "video-lifted-animal: not built" in result.stderr and "the hub's web page: http://" in result.stderr
    assert "(HF_ENDPOINT" not in result.stderr and (tmp_path / "demo" / "huggingface" / "hub").is_dir()


def test_models_train_and_map_a_bvh_to_a_dog_bvh(served_store, tmp_path):
    import json
    import shutil

    home = tmp_path / "hub"
    for sub in ("datasets/motionhub/dog-mocap", "datasets/motionhub/human-vr-tracks"):
        shutil.copytree(served_store.root / sub, home / sub)
    train = subprocess.run(
        MOTIONHUB + ["models", "train", "dogcode", "--home", str(home), "--steps", "4", "--set", "rear_steps=2"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert train.returncode == 0, train.stderr
    assert (
        "trained motionhub/dogcode" in train.stdout and (home / "models/motionhub/dogcode/model.safetensors").exists()
    )
    card = (home / "models/motionhub/dogcode/README.md").read_text()
    assert "license: cc-by-nc-4.0" in card and "motionhub/dog-mocap" in card
    out = tmp_path / "dog.bvh"
    human = shared_path("human/cmu_subject131/131_01.bvh")
    done = subprocess.run(
        MOTIONHUB + ["map", str(human), "--out", str(out), "--home", str(home)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    dog = read_bvh(out)
    assert dog.fps == 20 and dog.skeleton.names[:3] == ("Hips", "Spine", "Spine1") and dog.num_frames > 100
    assert np.isfinite(dog.positions()).all()
    as_json = tmp_path / "dog.json"
    assert (
        subprocess.run(
            MOTIONHUB + ["map", str(human), "--out", str(as_json), "--home", str(home)],
            capture_output=True,
            timeout=300,
        ).returncode
        == 0
    )
    assert len(json.loads(as_json.read_text())["poses"][0]) == 129
    bad = subprocess.run(
        MOTIONHUB + ["map", str(tmp_path / "nope.bvh"), "--out", str(tmp_path / "x.bvh"), "--home", str(home)],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert bad.returncode == 1 and "nope.bvh" in bad.stderr and not (tmp_path / "x.bvh").exists()


def test_store_verbs_list_info_view_and_eval_run(served_store, tmp_path):
    """``datasets list|info|view --save``, ``models list`` and ``eval run`` (with and without ``--write-cards``), once
    each for real on a copy of the served store."""
    import json
    import shutil

    from rerun.experimental import RrdReader

    home = tmp_path / "hub"
    shutil.copytree(served_store.root, home, ignore=shutil.ignore_patterns("tmp"))
    listed = run("datasets", "list", "--home", str(home))
    assert (
        listed.returncode == 0
        and "motionhub/dog-mocap" in listed.stdout
        and "motionhub/human-vr-tracks" in listed.stdout
    )
    info = run("datasets", "info", "dog-mocap", "--home", str(home))
    meta = json.loads((home / "datasets/motionhub/dog-mocap/meta/motionhub.json").read_text())
    assert (
        info.returncode == 0
        and "CC BY-NC 4.0" in info.stdout
        and f"episodes {len(meta['episodes'])}," in info.stdout
        and "observation.state" in info.stdout
    )
    models = run("models", "list", "--home", str(home))
    assert (
        models.returncode == 0
        and "motionhub/dogcode" in models.stdout
        and "dogcode" in models.stdout.split("motionhub/dogcode")[1]
    )
    view = run(
        "datasets", "view", "dog-mocap", "--episode", "1", "--save", str(tmp_path / "ep1.rrd"), "--home", str(home)
    )
    assert (
        view.returncode == 0
        and "/world/skeleton/joints" in RrdReader(str(tmp_path / "ep1.rrd")).store().schema().entity_paths()
    )
    card = home / "models/motionhub/dogcode/README.md"
    before = card.read_text()
    out = tmp_path / "eval"
    suite = subprocess.run(
        MOTIONHUB + ["eval", "run", "datasets", "--out", str(out), "--home", str(home)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert suite.returncode in (0, 1), suite.stderr  # 1: a check failed on this small store, the files are written
    results = json.loads((out / "results.json").read_text())["results"]
    assert set(results["gmm"]) == {
        "dog-gmm-half-pose",
        "dog-gmm-half-window5-60fps",
        "dog-gmm-full-pose",
        "dog-gmm-full-window5-60fps",
    }
    assert (out / "report.rrd").stat().st_size > 0 and "dog-gmm-full-pose score" in (out / "results.md").read_text()
    assert card.read_text() == before  # no suite rewrites a model card unless asked


def test_generate_walk_with_each_network_step_and_an_unknown_one_refused(served_store, tmp_path):
    """``motionhub generate walk --network``: the float32 steps write the same walk, int8 one of the same length; an
    unknown network is refused by name, with nothing written."""
    import json

    script = tmp_path / "script.json"
    script.write_text(json.dumps({"commands": [{"t": 0, "motion": [0, -1]}, {"t": 1, "motion": [0, 0]}]}))
    walks = {}
    for network in ("numpy", "onnx", "onnx-int8"):
        out = tmp_path / f"{network}.json"
        args = ["--commands", str(script), "--seconds", "2", "--out", str(out), "--home", str(served_store.root)]
        result = run("generate", "walk", *args, "--network", network)
        assert result.returncode == 0, result.stderr
        walks[network] = np.array(json.loads(out.read_text())["joints"])
    assert walks["numpy"].shape == walks["onnx-int8"].shape == (101, 32)
    assert np.abs(walks["onnx"] - walks["numpy"]).max() < 1e-3
    bad = tmp_path / "bad.json"
    result = run("generate", "walk", *args[:5], str(bad), "--home", str(served_store.root), "--network", "tensorrt")
    assert result.returncode != 0 and "onnx-int8" in result.stderr and "tensorrt" in result.stderr
    assert not bad.exists()
