"""The model card of a Dog Code checkpoint (Hugging Face README with YAML front matter)."""

from __future__ import annotations

import json

__all__ = ["model_card"]

VARIANT_TEXT = {
    "ours": "Dog Code: R + shared FSQ codebook",
    "nocb": "ablation NoCB: no FSQ codebook",
    "nor": "ablation NoR: no rule-based retargeter (the human's limb rotations into E^I)",
    "nornocb": "ablation NoRNoCB: neither",
}


def model_card(config: dict, training: dict, evaluation: dict | None = None) -> str:
    """The card from the checkpoint's config.json, its ``training.json`` and, once ``motionhub eval run dogcode-table1``
    has scored it, its ``evaluation.json``."""
    config = {k: v for k, v in config.items() if k not in ("skeleton", "input_dim")}  # the model's own keys
    variant = config["variant"]
    return f"""---
license: cc-by-nc-4.0
library_name: motionhub
tags:
- dogcode
- motion-retargeting
- quadruped
- virtual-reality
datasets:
- motionhub/dog-mocap
- motionhub/human-vr-tracks
{_model_index(variant, evaluation)}---

# motionhub/dogcode{"" if variant == "ours" else "-" + variant}

{VARIANT_TEXT[variant]}. Maps a VR user's six tracker poses (headset, two controllers, pelvis, two
feet) to motion of the MANN dog, after Egan et al., *Dog Code: Human to Quadruped Embodiment using
Shared Codebooks* (motionhub `model_zoo/dogcode/`). Use it with `motionhub map FILE --out OUT.bvh`,
`POST /v1/map/human-to-quadruped` or `WS /v1/map/stream`.

## Data and licence

Trained on `motionhub/dog-mocap` (D^Q: the MANN dog motion capture of Zhang, Starke, Komura and
Saito, SIGGRAPH 2018, CC BY-NC 4.0) and `motionhub/human-vr-tracks` (D^H: Bandai Namco, CC BY-NC
4.0; CMU mocap; Human3.6M, research only; ReActIdle, MIT; DeepMimic, MIT / CC BY-NC 4.0), so the
checkpoint is **CC BY-NC 4.0, for non-commercial use**, and, because D^H holds Human3.6M clips,
it must stay inside the project (not published) unless retrained without them. Dataset revisions:
{", ".join(f"{k} {v[:12]}" for k, v in training["dataset_revisions"].items())}.

## Training

Preset `{training["preset"]}` on {training["machine"]}: {training["seconds"]:.0f} s;
{training["dog_windows"]} dog windows, {training["intermediate_windows"]} intermediate windows
(60 frames, 10 overlap, 20 fps; mirrored copies included).

Losses (first -> last generator step): {", ".join(f"{k} {training['first_losses'].get(k, float('nan')):.4f} -> {training['last_losses'].get(k, float('nan')):.4f}" for k in ("rec", "fk", "ee", "lc", "adv", "ground") if k in training["last_losses"])}.

{_evaluation(evaluation)}## Configuration

```json
{json.dumps(config, indent=1)}
```
"""


def _model_index(variant: str, evaluation: dict | None) -> str:
    """The Hugging Face ``model-index`` metadata of the card: Table 1's rows (GMM-Mahalanobis, lower is more dog-like)."""
    if not evaluation:
        return ""
    name = "motionhub/dogcode" + ("" if variant == "ours" else f"-{variant}")
    metrics = "".join(
        f"      - type: gmm-mahalanobis-{row.replace('_', '-')}\n        name: {row.replace('_', ' ')} GMM-Mahalanobis (lower is better)\n"
        f"        value: {v['method']:.3f}\n"
        for row, v in evaluation["table"].items()
    )
    return (
        f"model-index:\n- name: {name}\n  results:\n  - task:\n      type: motion-retargeting\n      name: human to quadruped\n"
        f"    dataset:\n      type: motionhub/human-vr-tracks\n      name: held-out clips ({', '.join(evaluation['test_clips'])})\n"
        f"    metrics:\n{metrics}"
    )


def _evaluation(evaluation: dict | None) -> str:
    if not evaluation:
        return "## Evaluation\n\nNot scored yet: `motionhub eval run dogcode-table1` writes Table 1 here.\n\n"
    rows = _table_rows(evaluation["table"])
    text = (
        f"## Evaluation\n\nDog Code's Table 1 (GMM-Mahalanobis of the dog mocap fits, lower is more dog-like) on held-out human "
        f"clips ({', '.join(evaluation['test_clips'])}; {evaluation['test_seconds']:.1f} s), `motionhub eval run dogcode-table1`, "
        f"{evaluation['date']}:\n\n| row | this model | IK | ratio |\n|---|---|---|---|\n{rows}\n"
    )
    if evaluation.get("synchrony"):
        sync, alone = (
            ", ".join(f"{side} {s['precision']:.2f} / {s['recall']:.2f}" for side, s in evaluation[k].items())
            for k in ("synchrony", "synchrony_networks_only")
        )
        text += (
            f"\nSynchrony of the human feet and the front paws (precision / recall within 100 ms): {sync}; without the planting "
            f"stage (`Mapper(..., plant=False)`): {alone}.\n"
        )
    styles = evaluation.get("held_out_styles")
    if styles:
        rows = _table_rows(styles["table"])
        text += (
            f"\nOn the walking styles held out of training ({', '.join(styles['styles'])}: {styles['clips']} clips, "
            f"{styles['seconds']:.1f} s):\n\n| row | this model | IK | ratio |\n|---|---|---|---|\n{rows}\n"
        )
    return text + "\n"


def _table_rows(table: dict) -> str:
    return "\n".join(
        f"| {row.replace('_', ' ')} | {v['method']:.2f} | {v['IK']:.2f} | {v['method'] / v['IK']:.2f} |"
        for row, v in table.items()
    )
