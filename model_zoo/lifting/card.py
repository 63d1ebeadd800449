"""The model card of a lifting checkpoint (Hugging Face README with YAML front matter)."""

from __future__ import annotations

import json

__all__ = ["model_card"]


def _model_index(name: str, evaluation: dict | None) -> str:
    if not evaluation:
        return ""
    metrics = "".join(
        f"      - type: {key.replace('_', '-')}\n        name: {label}\n        value: {evaluation[key]:.3f}\n"
        for key, label in (
            ("mpjpe_mm", "MPJPE, root-relative (mm)"),
            ("p_mpjpe_mm", "P-MPJPE (mm)"),
            ("mpjve", "MPJVE (mm per frame at 60 fps)"),
        )
    )
    return (
        f"model-index:\n- name: {name}\n  results:\n  - task:\n      type: pose-lifting\n      name: 2D to 3D dog keypoints\n"
        f"    dataset:\n      type: motionhub/dog-mocap\n      name: held-out clips under held-out cameras ({', '.join(evaluation['test_clips'])})\n"
        f"    metrics:\n{metrics}"
    )


DEMO_NOTE = (
    "\n\nThis is the **demo** preset: the budget preset's network and schedule stopped after 600 of its 3,000 steps, so"
    " that `motionhub demo` stays within minutes. The held-out MPJPE above is what that costs; compare the budget's in"
    " the README (Table I) and train it with `motionhub models train lifting`."
)


def model_card(config: dict, training: dict, evaluation: dict | None = None) -> str:
    """The card from the checkpoint's config.json, its ``training.json`` and, once scored, its ``evaluation.json``."""
    from model_zoo.lifting.cameras import DEFAULT_FOV_DEG
    from model_zoo.lifting.configuration import LiftingConfig

    config = config.get("config", config)  # config.json holds the model's config under "config"
    cfg = LiftingConfig.from_dict(config)
    name = f"motionhub/lifting-{cfg.variant}"
    what = (
        f"STGNet (Imitation from Videos, section II.B): {cfg.modules} STG modules of {cfg.joint_features} features per joint"
        if cfg.model == "stgnet"
        else f"the VideoPose3D baseline (Pavllo et al., CVPR 2019): {cfg.modules} blocks of {cfg.channels} channels"
    )
    scored = (
        "Not scored yet: `motionhub eval run lifting --write-cards` writes the figures here.\n"
        if not evaluation
        else f"On the held-out clips under held-out cameras ({evaluation.get('setting', 'ours_focal_unknown').replace('_', ' ')}): "
        f"MPJPE {evaluation['mpjpe_mm']:.1f} mm, P-MPJPE "
        f"{evaluation['p_mpjpe_mm']:.1f} mm, MPJVE {evaluation['mpjve']:.2f} mm/frame at 60 fps (`motionhub eval run "
        f"lifting`, {evaluation['date']}; the paper: STGNet 23.9 mm and 3.25, VideoPose3D 22.3 mm and 4.40).\n"
    )
    count = f"{training['parameters']:,} parameters, " if training.get("parameters") else ""
    flip = " Inference averages each prediction with the mirrored input's (`test_flip`)." if cfg.test_flip else ""
    camera = (
        " It reads the camera: give its focal length (`--focal-px F` or `--fov-deg A`, `focal_px` / `fov_deg` over"
        f" HTTP); without one it assumes a {DEFAULT_FOV_DEG:.0f} degree field of view (trained over"
        f" {cfg.fov_range_deg[0]:.0f}-{cfg.fov_range_deg[1]:.0f} degree lenses, {100 * cfg.focal_unknown_rate:.0f} % of the"
        " windows without the focal length)."
        if cfg.camera_input == "rays"
        else " It reads screen coordinates and no focal length (a checkpoint from before the camera-aware input)."
    )
    unknown = training.get("test_mpjpe_focal_unknown_mm")
    unknown = f" ({unknown} mm with the focal length left out)" if unknown is not None else ""
    return f"""---
license: cc-by-nc-4.0
library_name: motionhub
tags:
- pose-lifting
- stgnet
- videopose3d
- dog
- quadruped
datasets:
- motionhub/dog-mocap
{_model_index(name, evaluation)}---

# {name}

2D dog keypoints from a video (the 16-point `video-dog` set of `model_zoo/lifting/keypoints/`) to 3D joints in the
camera frame (metres; x right, y down, z forward as OpenCV): root-relative joints and the root trajectory. {what};
{count}receptive field {cfg.receptive_field} frames at {cfg.fps} fps.{flip}{camera} Use: `motionhub lift FILE --image-size W H`.

## Data and licence

Trained on `motionhub/dog-mocap` (the AI4Animation MANN dog motion capture, Zhang et al., SIGGRAPH 2018,
**CC BY-NC 4.0**) projected through random virtual cameras, so the checkpoint is **CC BY-NC 4.0, for non-commercial
use**. Dataset revisions: {", ".join(f"{k} {v[:12]}" for k, v in training["dataset_revisions"].items())}.
Held out with their mirrors: {", ".join(training["test_clips"])}; and the camera azimuths 30-60 degrees either side of
the dog's facing. {training["train_frames"]} training frames at 60 fps.

## Training

Preset `{training["preset"]}` on {training["machine"]}: {training["seconds"]:.0f} s, {training["samples_per_second"]} supervised frames/s;
loss {training["loss"][0][1]:.5f} -> {training["loss"][-1][1]:.5f}; held-out MPJPE at the end {training.get("test_mpjpe_mm", "n/a")} mm{unknown}.{DEMO_NOTE if training["preset"] == "demo" else ""}

## Evaluation

{scored}
## Configuration

```json
{json.dumps(config, indent=1)}
```
"""
