"""Dog Code's registration in the hub (``model_zoo.registry``): variants, presets, training into the store, loading,
its card and what it serves (``model_zoo.dogcode.service``)."""

from __future__ import annotations

from pathlib import Path

from model_zoo.dogcode.configuration import PRESETS, VARIANTS, DogCodeConfig, preset
from model_zoo.registry import Mapped, Method, lazy, lazy_value

__all__ = ["METHOD"]


def repo_id(variant: str) -> str:
    """``motionhub/dogcode`` for Ours, ``motionhub/dogcode-<variant>`` for the Table 1 ablations."""
    return "motionhub/dogcode" if variant == "ours" else f"motionhub/dogcode-{variant}"


def _config(preset_name: str, variant: str, overrides: dict) -> DogCodeConfig:
    """The preset with ``overrides``; ``steps`` alone scales D^Qrear's steps with it (the preset's ratio, at least 2)."""
    if "steps" in overrides and "rear_steps" not in overrides:
        base = PRESETS.get(preset_name, PRESETS["budget"])
        overrides = {**overrides, "rear_steps": max(2, round(overrides["steps"] * base.rear_steps / base.steps))}
    return preset(preset_name, variant=variant, **overrides)


def _train(cfg: DogCodeConfig, roots: dict[str, Path], progress=None):
    """Train ``cfg`` on the built dog-mocap (D^Q) and human-vr-tracks (D^H)."""
    from model_zoo.dogcode.training import train

    return train(cfg, roots["dog-mocap"], roots["human-vr-tracks"], progress)


def _map_file(model, path: Path) -> Mapped:
    """A full-body human motion or a tracker JSON -> the dog at 20 fps (``motionhub map``)."""
    from hub.skeleton import Skeleton
    from model_zoo.dogcode.inference import Mapper, dog_document, dog_motion_to_motion
    from model_zoo.dogcode.inputs import read_tracker_file

    mapper = Mapper(model, Skeleton.from_dict(model.skeleton))
    positions, rotations, fps = read_tracker_file(path)
    dog = mapper.map(positions, rotations, fps)
    summary = f"{len(positions)} frames at {fps:g} fps -> {len(dog.poses)} dog frames at {dog.fps} fps"
    return Mapped(dog_motion_to_motion(dog, mapper.retargeter.skeleton), dog_document(dog), summary)


METHOD = Method(
    name="dogcode",
    config_class=DogCodeConfig,
    variants=VARIANTS,
    presets=("budget", "paper"),
    repo_id=repo_id,
    config=_config,
    trains_on=("dog-mocap", "human-vr-tracks"),
    train=_train,
    load=lazy("model_zoo.dogcode.inference:load_model"),
    card=lazy("model_zoo.dogcode.card:model_card"),
    map_file=_map_file,
    service=lazy_value("model_zoo.dogcode.service:SERVICE"),
    demo_preset="budget",
)
