"""The model card of a MANN checkpoint (Hugging Face README with YAML front matter)."""

from __future__ import annotations

import json

from model_zoo.mann.closed_loop import SCORED

__all__ = ["model_card"]


def _model_index(name: str, evaluation: dict | None) -> str:
    if not evaluation:
        return ""
    metrics = "".join(
        f"      - type: joint-rmse-deg-{group}\n        name: one-step joint position RMSE, {group} (deg)\n        value: {value:.3f}\n"
        for group, value in evaluation["rmse_deg"].items()
    )
    return (
        f"model-index:\n- name: {name}\n  results:\n  - task:\n      type: motion-generation\n      name: humanoid walking\n"
        f"    dataset:\n      type: motionhub/icub-retargets\n      name: held-out episodes ({', '.join(evaluation['test_clips'])})\n"
        f"    metrics:\n{metrics}"
    )


def _departures(config: dict) -> str:
    """The departures from the paper's training that a config holds, in words (none: the empty string)."""
    said = []
    if config.get("input_dropout") is not None and config["input_dropout"] != config["dropout"]:
        said.append(f"dropout {config['input_dropout']} on the input and {config['dropout']} on the hidden layers")
    if config.get("candidates", 1) > 1:
        said.append(f"{config['candidates']} seeds trained, the best on the generator's closed-loop check kept")
    return (
        f"Departures from the paper's training: {'; '.join(said)} (`model_zoo/mann/configuration.py`). " if said else ""
    )


def _scenario(figures: dict | None) -> str:
    return "-" if figures is None else f"{figures['speed']:.2f}, {figures['yaw_rate']:+.1f}"  # "-": not run then


SHARE_ALIKE = "CC BY-NC-SA"
# the sources of icub-retargets before its sources were recorded in training.json
EARLIER_SOURCES = (
    "Bandai Namco CC BY-NC 4.0; CMU mocap, free use without resale; DeepMimic MIT; ReActIdle's standing idle MIT"
)


def _licence(training: dict) -> tuple[str, str]:
    """(the card's licence tag, the data sentence): share-alike when a source is (Ponton's VR takes), else CC BY-NC."""
    sources = training.get("sources")
    listed = "; ".join(f"{name} {licence}" for name, licence in sources.items()) if sources else EARLIER_SOURCES
    share_alike = any(licence.startswith(SHARE_ALIKE) for licence in (sources or {}).values())
    return ("cc-by-nc-sa-4.0", "CC BY-NC-SA 4.0") if share_alike else ("cc-by-nc-4.0", "CC BY-NC 4.0"), listed


def _candidates(training: dict) -> str:
    if "candidates" not in training:
        return ""
    rows = "".join(
        f"| {c['seed']} | {c['closed_loop_score']:.3f} | "
        + " | ".join(_scenario(c["closed_loop"].get(k)) for k in SCORED)
        + " |\n"
        for c in training["candidates"]
    )
    return (
        f"Kept seed {training['chosen_seed']} of {len(training['candidates'])} networks by the generator's closed-loop "
        "check (`model_zoo/mann/closed_loop.py`: held joypad sticks from standing, no recorded data; lower is better; "
        "speed m/s, yaw rate deg/s over the last 4 s):\n\n"
        f"| seed | score | {' | '.join(SCORED)} |\n|---|---|{'---|' * len(SCORED)}\n{rows}\n"
    )


def model_card(config: dict, training: dict, evaluation: dict | None = None) -> str:
    """The card from the checkpoint's config.json, its ``training.json`` and, once scored, its ``evaluation.json``."""
    from model_zoo.mann.configuration import MannConfig, repo_id, variant_of

    config = config.get("config", config)  # config.json holds the model's config under "config"
    name = repo_id(variant_of(MannConfig.from_dict(config)))
    split = (
        f"whole episodes held out with their mirrors: {', '.join(training['test_clips'])}"
        if config["split"] == "episodes"
        else f"the paper's: the last {config['tail_fraction']:.0%} of the concatenated samples (leaks neighbouring frames)"
    )
    scored = (
        "Not scored yet: `motionhub eval run mann --write-cards` writes the figures here.\n"
        if not evaluation
        else "One-step joint-position RMSE on the held-out samples (deg): "
        + ", ".join(f"{g} {v:.2f}" for g, v in evaluation["rmse_deg"].items())
        + f" (`motionhub eval run mann`, {evaluation['date']}; the paper: 3.09 deg).\n"
    )
    (tag, licence), sources = _licence(training)
    return f"""---
license: {tag}
library_name: motionhub
tags:
- mann
- adherent
- icub
- humanoid
- walking
datasets:
- motionhub/icub-retargets
{_model_index(name, evaluation)}---

# {name}

ADHERENT's Mode-Adaptive Neural Network (Viceconte et al., *ADHERENT: Learning Human-like Trajectory Generators for
Whole-body Control of Humanoid Robots*, IEEE RA-L 7(2), 2022; the MANN of Zhang, Starke, Komura, Saito, SIGGRAPH
2018): from the base trajectory around a frame (past 1 s, future 1.2 s) and the previous joint state of the 32-DoF
iCub, the next joint positions and velocities, the next future trajectory and the base's motion. motionhub
`model_zoo/mann/`; x 137, y 103 (the released code's layout; the paper's 101 lacks the base velocity terms).
{"" if config.get("residual", "none") == "none" else f"Departure from the paper: the {config['residual']} of y are predicted as the change from the previous frame's that x holds (config `residual`; chosen on a validation split, `model_zoo/mann/README.md`). "}{_departures(config)}The checkpoint also holds the generator's standing start (`start_joints`, `start_joint_velocities`: a training sample about to walk off, chosen among a few by what the generator does from them, `training.choose_start`).

Use: `motionhub generate walk --commands script.json --seconds S --out walk.json`, `POST /v1/generate/humanoid-walk`,
`WS /v1/generate/stream` (joypad-driven walking, footsteps, postural and CoM at 100 Hz, a ZMP check).

## Data and licence

Trained on `motionhub/icub-retargets` (human walking retargeted onto iCub: {sources}; the iCub model
BSD-3-Clause), so the checkpoint is **{licence}, for non-commercial use**{" (share-alike: what is built from it carries the same licence)" if tag.endswith("-sa-4.0") else ""}. Dataset revisions: {", ".join(f"{k} {v[:12]}" for k, v in training["dataset_revisions"].items())}.
Split: {split}; {training["train_samples"]} training and {training["test_samples"]} test samples at 50 Hz.

## Training

Preset `{training["preset"]}` on {training["machine"]}: {training["seconds"]:.0f} s, {training["samples_per_second"]} samples/s;
normalised MSE {training["train_loss"][0]:.3f} -> {training["train_loss"][-1]:.3f} (train), test {training["test_loss"][-1]:.3f}.

{_candidates(training)}## Evaluation

{scored}
## Configuration

```json
{json.dumps(config, indent=1)}
```
"""
