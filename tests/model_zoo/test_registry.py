"""The method contract of ``model_zoo.registry``: typed overrides, one progress report for every method's training,
checkpoints written and cards refreshed once for all methods, dataset kinds declared by the methods."""

from __future__ import annotations

import io
import json

import pytest

from api.cli.progress import TrainingProgress
from hub.datasets import DATASETS, dataset_kind, dataset_names
from hub.errors import ConfigError, UnknownNameError
from model_zoo.registry import dataset_kinds, method, methods, parse_overrides, refresh_card, train_into_store
from tests.conftest import copy_store

# a few steps of each method on the test store's small real subsets (the plumbing, not the quality)
TINY = {
    "dogcode": ("ours", {"encoder_hidden": 16, "decoder_hidden": 24, "batch_size": 8, "steps": 6, "rear_steps": 4}),
    "lifting": ("stgnet", {"steps": 7, "batch_size": 8, "joint_features": 4, "test_clips": (), "outputs": 16}),
    "mann": ("episodes", {"hidden": 32, "gating_hidden": 8, "epochs": 2, "batch_size": 256, "candidates": 2}),
}


def test_overrides_are_typed_from_the_config_fields():
    cfg = method("mann").config_class
    assert parse_overrides(cfg, ["epochs=3", "learning_rate=2e-4", "split=tail", "input_dropout=0.2"]) == {
        "epochs": 3,
        "learning_rate": 2e-4,
        "split": "tail",
        "input_dropout": 0.2,
    }
    assert parse_overrides(cfg, ["input_dropout=none"]) == {"input_dropout": None}  # an optional field
    assert parse_overrides(method("lifting").config_class, ["test_flip=False"]) == {"test_flip": False}
    with pytest.raises(ConfigError, match="expected FIELD=VALUE with FIELD one of .*epochs"):
        parse_overrides(cfg, ["steps=3"])  # MANN counts epochs, not steps
    with pytest.raises(ConfigError, match="'three' is not a int"):
        parse_overrides(cfg, ["epochs=three"])
    with pytest.raises(ConfigError, match="'yes' is not a bool"):
        parse_overrides(method("lifting").config_class, ["test_flip=yes"])
    with pytest.raises(ConfigError, match="test_clips: a tuple.* cannot be set from the command line"):
        parse_overrides(cfg, ["test_clips=a"])


@pytest.mark.parametrize("name", ["dogcode", "lifting", "mann"])
def test_every_preset_a_config_defines_can_be_trained(name):
    import importlib

    m = method(name)
    defined = importlib.import_module(m.config_class.__module__).PRESETS
    assert set(m.presets) == set(defined)  # lifting's cpu-long was defined but refused by `models train`
    assert m.presets[0] == "budget"


def test_progress_without_a_terminal_prints_a_line_every_few_per_cent():
    out = io.StringIO()  # not a tty: a log, CI, nohup
    with TrainingProgress("training x", stream=out, every_percent=10) as progress:
        for step in range(1, 201):
            progress(step, 200, 1.0 / step)
    lines = out.getvalue().splitlines()
    assert len(lines) == 11 and lines[0].startswith("training x: step 1/200 (0 %), loss 1,")  # it has started
    assert lines[1].startswith("training x: step 20/200 (10 %), loss 0.05")
    assert lines[-1].startswith("training x: step 200/200 (100 %), loss 0.005") and lines[-1].endswith(" 0 s left")
    assert all("elapsed" in line for line in lines) and progress.done == progress.total == 200


@pytest.mark.parametrize("name", list(TINY))
def test_every_method_trains_into_the_store_with_one_progress_count(name, real_store, tmp_path):
    """The count each method reports is the steps done of the total (lifting used to report a running count that
    the bar added up; MANN's candidates share one total), and the registry writes the checkpoint, training.json and
    the card, and rewrites the card with an evaluation."""
    m, (variant, tiny) = method(name), TINY[name]
    store = copy_store(real_store, tmp_path / "hub")
    seen: list[tuple[int, int]] = []
    out = io.StringIO()
    with TrainingProgress(f"training {m.repo_id(variant)}", stream=out) as bar:

        def progress(done, total, loss=None):
            seen.append((done, total))
            bar(done, total, loss)

        trained = train_into_store(m, store, variant, m.config("budget", variant, tiny), "test", progress)
    dones, totals = zip(*seen)
    assert len(set(totals)) == 1 and list(dones) == list(range(1, totals[0] + 1)), "one count, one step at a time"
    assert bar.done == bar.total == totals[0] and f"step {totals[0]}/{totals[0]} (100 %)" in out.getvalue()
    training = json.loads((trained.path / "training.json").read_text())
    assert training["preset"] == "test" and set(training["dataset_revisions"]) == {
        f"motionhub/{d}" for d in m.trains_on
    }
    assert {"config.json", "model.safetensors", "README.md"} <= {p.name for p in trained.path.iterdir()}
    m.load(trained.path)
    before = (trained.path / "README.md").read_text()
    licence = "cc-by-nc-sa-4.0" if name == "mann" else "cc-by-nc-4.0"  # icub-retargets holds Ponton's share-alike takes
    assert f"license: {licence}" in before and "Not scored yet" in before


def test_dataset_kinds_are_declared_by_the_methods_not_registered_by_imports():
    kinds = dataset_kinds()
    assert list(kinds)[: len(DATASETS)] == list(DATASETS)
    assert kinds["video-lifted-animal"] == method("lifting").dataset_kinds["video-lifted-animal"]
    assert "video-lifted-animal" not in dataset_names()  # the hub alone knows its own kinds
    assert dataset_kind("video-lifted-animal", kinds).name == "video-lifted-animal"
    with pytest.raises(UnknownNameError, match="unknown dataset 'video-lifted-animal'"):
        dataset_kind("video-lifted-animal")
    assert all(set(m.trains_on) <= set(DATASETS) for m in methods())


def test_refresh_card_writes_the_evaluation_and_keeps_the_weights(real_store, tmp_path):
    m, (variant, tiny) = method("mann"), TINY["mann"]
    store = copy_store(real_store, tmp_path / "hub")
    trained = train_into_store(m, store, variant, m.config("budget", variant, {**tiny, "candidates": 1}), "test")
    weights = (trained.path / "model.safetensors").read_bytes()
    evaluation = {"rmse_deg": {"all": 2.5}, "date": "2026-12-24", "test_clips": ["x"]}
    refresh_card(m, trained.path, evaluation)
    assert json.loads((trained.path / "evaluation.json").read_text()) == evaluation
    assert "all 2.50" in (trained.path / "README.md").read_text()
    assert (trained.path / "model.safetensors").read_bytes() == weights
