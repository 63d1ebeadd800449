"""The ``datasets`` suite on small real datasets, its report, and the eval CLI."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from eval.gmm import PoseGMM
from eval.reports import write_report
from eval.suites.datasets import DatasetsSuiteConfig, datasets_suite
from hub.rerun_views import layout_problems, read_back
from hub.store import HubStore, content_revision
from tests.conftest import DOG_CLIPS, copy_store

QUICK = DatasetsSuiteConfig(max_samples=8000, max_window_samples=1500, max_iter=40)
MOTIONHUB = [str(Path(sys.executable).with_name("motionhub"))]


@pytest.fixture(scope="module")
def store(real_store, tmp_path_factory) -> HubStore:
    return copy_store(real_store, tmp_path_factory.mktemp("suites") / "hub")  # the suite stores its GMM fits


@pytest.fixture(scope="module")
def result(store):
    return datasets_suite(store, QUICK)


def test_gmm_orders_real_noisy_and_stiff_motion(result):
    assert result.results["split"]["held_out_clips"] == [sorted(DOG_CLIPS)[4]]  # the 5th clip by name
    for name, scores in result.results["gmm"].items():
        assert scores["real"] < scores["noisy"] and scores["real"] < scores["stiff"], (name, scores)
    assert all(result.checks.values()), result.checks
    assert set(result.results["gmm"]) == {
        "dog-gmm-half-pose",
        "dog-gmm-half-window5-60fps",
        "dog-gmm-full-pose",
        "dog-gmm-full-window5-60fps",
    }


def test_fits_are_stored_as_reproducible_model_repos(result, store):
    gmm = PoseGMM.from_pretrained(store.model_dir("motionhub/dog-gmm-half-pose"))
    assert (
        gmm.config.dataset_revision
        == result.revisions["motionhub/dog-mocap"]
        == content_revision(store.dataset_dir("motionhub/dog-mocap"))
    )
    assert gmm.config.seed == 0 and gmm.config.train_episodes and len(gmm.config.feature_names) == 48
    assert "CC BY-NC 4.0" in (store.model_dir("motionhub/dog-gmm-half-pose") / "README.md").read_text()


def test_sanity_figures(result):
    assert result.results["dog_self_synchrony"]["precision"] == 1.0
    assert 0.0 <= result.results["dog_foot_skating"]["fraction"] < 0.2
    assert 0.0 <= result.results["human_foot_skating"]["fraction"] < 0.3
    assert result.results["human_vr_tracker_coverage"][3:] == [0.0, 0.0, 0.0]
    assert 0.0 <= result.results["aliengo_video_foot_skating"]["fraction"] < 0.5


def test_report_files_and_recording(result, tmp_path):
    import rerun as rr
    from rerun.experimental import RrdReader

    paths = write_report(result, tmp_path, command="motionhub eval run datasets")
    payload = json.loads(paths["json"].read_text())
    assert payload["rerun_sdk"] == rr.__version__ and payload["dataset_revisions"] == result.revisions
    assert "| dog-gmm-half-pose score, held-out real |" in paths["markdown"].read_text()
    store = RrdReader(str(paths["rrd"])).store()
    entities = store.schema().entity_paths()
    for path in (
        "/world/dog/real/joints",
        "/world/dog/stiff/bones",
        "/world/human/trackers",
        "/metrics/dog-gmm-half-pose/real",
        "/metrics/dog-gmm-full-window5-60fps/stiff",
        "/report",
        "/world/aliengo",
        "/world/aliengo/base",
    ):
        assert path in entities, path
    frames = len(result.series["metrics/dog-gmm-half-pose/real"])
    assert frames == result.skeletons[0]["positions"].shape[0]
    robots = {d["path"]: (d["urdf"], d["package_path"]) for d in result.skeletons if "urdf" in d}
    assert layout_problems(paths["rrd"], robots) == []
    views, data = read_back(paths["rrd"])
    assert len([v for v in views if v["class"] == "TimeSeries"]) == 4  # the four GMM variants
    # the human ends before the dogs: cleared, and its label says when
    last = read_back(paths["rrd"], which="last")[1]
    human_s = len(result.skeletons[2]["positions"]) / result.skeletons[2]["fps"]
    assert result.skeletons[2]["path"] == "world/human" and human_s < len(result.skeletons[0]["positions"]) / 60
    assert last["/world/human_label"]["Points3D:labels"] == [
        f"{result.skeletons[2]['label']} (ended at {human_s:.1f} s)"
    ]
    assert "Clear:is_recursive" in data["/world/human"]
    assert "(ended at" not in str(last["/world/dog/real_label"]["Points3D:labels"])


def test_eval_cli(store, tmp_path):
    env = {"MOTIONHUB_HOME": str(store.root), "PATH": str(Path(sys.executable).parent)}
    listing = subprocess.run(MOTIONHUB + ["eval", "list"], capture_output=True, text=True, timeout=60, env=env)
    assert listing.returncode == 0 and "datasets" in listing.stdout
    view = subprocess.run(
        MOTIONHUB + ["eval", "view", str(tmp_path / "missing.rrd")], capture_output=True, text=True, timeout=60, env=env
    )
    assert view.returncode == 1 and "does not exist" in view.stderr
    for verb in ("run", "view", "list"):
        assert subprocess.run(MOTIONHUB + ["eval", verb, "--help"], capture_output=True, timeout=60).returncode == 0
    bad = subprocess.run(
        MOTIONHUB + ["eval", "run", "nope", "--home", str(store.root)],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert bad.returncode == 1 and "unknown suite 'nope'; available: datasets" in bad.stderr
