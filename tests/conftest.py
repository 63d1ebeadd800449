"""Shared fixtures: the real data beside the checkout, skipped with a reason when absent."""

from __future__ import annotations

from pathlib import Path

import pytest

from hub.paths import shared_data_dir

SHARED = shared_data_dir()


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
