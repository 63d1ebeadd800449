"""Shared fixtures: the real data beside the checkout, skipped with a reason when absent."""

from __future__ import annotations

from pathlib import Path

import pytest

from hub.paths import shared_data_dir
from hub.store import HubStore

SHARED = shared_data_dir()

# The real clips of the one store the tests read (``real_store``): a run, a sit, walks and a sit-stand of the dog; a
# walk, a wave, a start-hop-stop, Human3.6M sitting, ReActIdle, DeepMimic, the CMU 14 sitting and two real VR
# recordings of the human.
DOG_CLIPS = (
    "D1_001_KAN01_001",
    "D1_003_KAN01_001",
    "D1_007_KAN01_001",
    "D1_010_KAN01_002",
    "D1_049_KAN01_001",
)
HUMAN_CLIPS = (
    "bandai_namco/dataset-2/dataset-2_walk_normal_001",
    "bandai_namco/dataset-2-takes/dataset-2_wave-left-hand_active_002",
    "cmu_subject131/131_03",
    "cmu_subject14/14_30",
    "h36m_expmap/S8/sittingdown_1",
    "reactidle/003_genuine",
    "deepmimic/humanoid3d_walk",
    "xr_motion_samples/liebers_beatsaber23__fixed",
    "xr_motion_samples/who_is_alyx__fixed_cutout",
)


def shared_path(relative: str) -> Path:
    """A path under ../shared/data; the test is skipped (with the reason) when the shared data is absent, and fails
    when the shared data is there but lacks the file (a renamed or lost source must not pass as skipped)."""
    if SHARED is None:
        pytest.skip("../shared/data is absent (a fresh clone without the shared data): real-data test skipped")
    path = SHARED / relative
    if not path.exists():
        pytest.fail(f"{path} is missing although {SHARED} is there: the test's source file was renamed or lost")
    return path


@pytest.fixture
def dog_bvh_dir() -> Path:
    return shared_path("quadruped/ai4animation_mann_dog_bvh")


@pytest.fixture
def human_dir() -> Path:
    return shared_path("human")


# MANN's held-out clips (a forward walk, a turn, a start-stop, a backward and a diagonal walk, Ponton's side-stepping
# take: its bouts are clips of their own) and two walks to train on
ICUB_CLIPS = (
    "bandai_namco/dataset-2/dataset-2_walk_normal_001",
    "bandai_namco/dataset-2/dataset-2_walk-turn-left_normal_001",
    "cmu_subject131/131_02",
    "bandai_namco/dataset-1-takes/dataset-1_walk-back_happy_001",
    "bandai_namco/dataset-1-takes/dataset-1_walk-left_not-confident_001",
    "ponton_xsens_vr/locomotion_squat_vr_mid",
    "bandai_namco/dataset-2/dataset-2_walk_active_001",
    "bandai_namco/dataset-2/dataset-2_walk-turn-right_normal_001",
)


@pytest.fixture(scope="session")
def real_store(tmp_path_factory) -> HubStore:
    """dog-mocap, human-vr-tracks and icub-retargets built once, from ``DOG_CLIPS``, ``HUMAN_CLIPS`` and ``ICUB_CLIPS``,
    for every test that reads them.
    Tests read it and never write into it: one that adds to a store copies it first (``copy_store``)."""
    from hub.datasets import dataset_spec
    from hub.datasets.build import build_dataset

    store = HubStore(tmp_path_factory.mktemp("real"))
    build_dataset(
        dataset_spec("dog-mocap", shared_path("quadruped/ai4animation_mann_dog_bvh"), clips=list(DOG_CLIPS)), store
    )
    build_dataset(dataset_spec("human-vr-tracks", shared_path("human"), clips=list(HUMAN_CLIPS)), store)
    build_dataset(dataset_spec("icub-retargets", shared_path("human"), clips=list(ICUB_CLIPS)), store)
    return store


def copy_store(store: HubStore, to: Path) -> HubStore:
    """A copy of ``store``'s repositories at ``to``, to write into."""
    import shutil

    shutil.copytree(store.root, to, ignore=shutil.ignore_patterns("tmp"))
    return HubStore(to)
