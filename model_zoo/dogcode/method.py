"""Dog Code's registration in the hub (``model_zoo.registry``): variants, presets, training into the store, loading,
its card and what it serves (``model_zoo.dogcode.service``)."""

from __future__ import annotations

from pathlib import Path

from hub.constants import DATASET_REPO_IDS
from hub.store import HubStore, content_revision
from model_zoo.dogcode.configuration import PRESETS, VARIANTS, DogCodeConfig, preset
from model_zoo.registry import Mapped, Method, Trained

__all__ = ["METHOD"]

DATASETS = ("dog-mocap", "human-vr-tracks")


def repo_id(variant: str) -> str:
    """``motionhub/dogcode`` for Ours, ``motionhub/dogcode-<variant>`` for the Table 1 ablations."""
    return "motionhub/dogcode" if variant == "ours" else f"motionhub/dogcode-{variant}"


def _config(preset_name: str, variant: str, overrides: dict) -> DogCodeConfig:
    """The preset with ``overrides``; ``steps`` alone scales D^Qrear's steps with it (the preset's ratio, at least 2)."""
    if "steps" in overrides and "rear_steps" not in overrides:
        base = PRESETS.get(preset_name, PRESETS["budget"])
        overrides = {**overrides, "rear_steps": max(2, round(overrides["steps"] * base.rear_steps / base.steps))}
    return preset(preset_name, variant=variant, **overrides)


def _train(store: HubStore, cfg: DogCodeConfig, preset_name: str, progress=None) -> Trained:
    """Train ``cfg`` on the store's dog-mocap and human-vr-tracks and write the checkpoint in one rename."""
    from model_zoo.dogcode.training import save_model, train

    dog, human = (store.existing_dataset_dir(DATASET_REPO_IDS[n]) for n in DATASETS)
    total = cfg.steps + cfg.rear_steps
    model, record, info = train(
        cfg, dog, human, progress=None if progress is None else lambda step, _, losses: progress(1, total)
    )
    final = store.model_dir(repo_id(cfg.variant))
    revisions = {DATASET_REPO_IDS[n]: content_revision(root) for n, root in zip(DATASETS, (dog, human))}
    with store.staging(final) as tmp:
        save_model(model, tmp, record, info, preset_name=preset_name, dataset_revisions=revisions)
    return Trained(repo_id(cfg.variant), final, record.seconds)


def _load(path: Path):
    from model_zoo.dogcode.inference import load_model

    return load_model(path)


def _write_card(path: Path, evaluation: dict) -> None:
    from model_zoo.dogcode.card import refresh_card

    refresh_card(path, evaluation)


def _map_file(model, path: Path) -> Mapped:
    """A full-body human motion or a tracker JSON -> the dog at 20 fps (``motionhub map``)."""
    from hub.skeleton import Skeleton
    from model_zoo.dogcode.inference import Mapper, dog_motion_to_motion
    from model_zoo.dogcode.inputs import read_tracker_file

    mapper = Mapper(model, Skeleton.from_dict(model.skeleton))
    positions, rotations, fps = read_tracker_file(path)
    dog = mapper.map(positions, rotations, fps)
    document = {
        "fps": dog.fps,
        "names": dog.names,
        "poses": dog.poses.round(6).tolist(),
        "root": [[float(x), float(y), float(h)] for (x, y), h in zip(dog.root_xy, dog.heading)],
        "sitting": dog.sitting.round(4).tolist(),
        "planted": dog.planted.tolist(),
    }
    summary = f"{len(positions)} frames at {fps:g} fps -> {len(dog.poses)} dog frames at {dog.fps} fps"
    return Mapped(dog_motion_to_motion(dog, mapper.retargeter.skeleton), document, summary)


def _service():
    from model_zoo.dogcode.service import SERVICE

    return SERVICE


METHOD = Method(
    name="dogcode",
    title="Dog Code: human VR trackers -> dog motion through a shared FSQ codebook (Egan et al.)",
    config_class=DogCodeConfig,
    variants=VARIANTS,
    presets=("budget", "paper"),
    repo_id=repo_id,
    config=_config,
    train=_train,
    load=_load,
    write_card=_write_card,
    map_file=_map_file,
    service=_service,
    datasets=DATASETS,
    demo=True,
)
