"""Evaluation reports: ``results.json``, ``results.md`` and a Rerun recording ``report.rrd``.

The recording holds, static: a text document (the command, motionhub and rerun-sdk versions,
dataset revisions, the results table and checks, a legend of what each colour in the 3D view is and
of each plot) and the Z-up view coordinates; then on the ``frame`` and ``time`` timelines every drawn
skeleton at its own fps (joints, bones, VR trackers, a label), every URDF robot (visual meshes in
their declared units, collision geometry as a hidden layer, ``hub.rerun_robot``) and every series
of the suite's plots, named and coloured like the item it belongs to. Motions shorter than the
longest are cleared (skeletons) or hold their pose (robots) after their end, and their labels say so.
The blueprint (``hub.rerun_views.layout``): the 3D view framed on everything drawn, the text view
below it, one plot per ``Plot`` of the suite that has data.
"""

from __future__ import annotations

import json
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np

from eval.registry import SuiteResult
from hub.rerun_robot import log_urdf_robot
from hub.rerun_views import (
    COLOUR_NAMES,
    PALETTE,
    colour,
    eye_on,
    group_series,
    layout,
    log_label,
    log_overlay,
    log_plots,
    log_skeleton,
    robot_extent,
)

__all__ = ["write_report", "markdown_table"]


def markdown_table(result: SuiteResult) -> str:
    lines = [f"# motionhub eval: {result.name}", "", "| metric | value | unit |", "|---|---|---|"]
    lines += [f"| {m} | {v} | {u} |" for m, v, u in result.rows]
    lines += ["", "| check | passed |", "|---|---|"] + [
        f"| {c} | {'yes' if ok else 'NO'} |" for c, ok in result.checks.items()
    ]
    lines += [
        "",
        "Dataset revisions (content sha256): " + ", ".join(f"{k} {v[:12]}" for k, v in result.revisions.items()),
    ]
    return "\n".join(lines) + "\n"


def _duration(item: dict) -> float:
    return len(item["positions"] if "positions" in item else item["angles"]) / item["fps"]


def _extent_points(item: dict) -> np.ndarray:
    """Points that bound what ``item`` draws: a skeleton's joints, a robot's base with a 0.6 m box around it."""
    if "positions" in item:
        return np.asarray(item["positions"]).reshape(-1, 3)
    return robot_extent(item["base_positions"])


def _log_item(rec, item: dict, rgb: tuple[int, int, int], ends: bool) -> None:
    label = item.get("label", item["path"].rpartition("/")[2])
    if "urdf" in item:
        log_urdf_robot(
            rec,
            item["path"],
            item["urdf"],
            item["joints"],
            item["angles"],
            item["base_positions"],
            item["base_rotations"],
            item["fps"],
            package_path=item.get("package_path"),
        )
        anchors = np.asarray(item["base_positions"]) + [0.0, 0.0, 0.7]
        log_label(rec, f"{item['path']}_label", anchors, item["fps"], label, rgb, _duration(item) if ends else None)
    else:
        sk = item["skeleton"]
        log_skeleton(
            rec,
            item["path"],
            list(sk.parents),
            np.asarray(item["positions"], dtype=np.float64),
            item["fps"],
            label=label,
            rgb=rgb,
            trackers=item.get("trackers"),
            ends=ends,
        )


def _legend(result: SuiteResult, colours: list[tuple[int, int, int]], end_s: float) -> str:
    lines = ["## What the 3D view shows", "", "| colour | what | length |", "|---|---|---|"]
    for item, rgb in zip(result.skeletons, colours):
        length = _duration(item)
        note = "" if length >= end_s - 1e-9 else " (then cleared)" if "positions" in item else " (then holds its pose)"
        lines.append(
            f"| {COLOUR_NAMES[PALETTE.index(rgb)] if rgb in PALETTE else rgb} | "
            f"{item.get('label', item['path'])}{': ' + item['about'] if 'about' in item else ''} | {length:.1f} s{note} |"
        )
    if any("urdf" in item for item in result.skeletons):
        lines += ["", "Robots show their visual meshes; their collision geometry is a hidden layer (blueprint panel)."]
    lines += ["", "## Plots", ""] + [
        f"- **{p.title}** [{p.unit}]: {p.reading or 'see the table'}" for p in result.plots
    ]
    return "\n".join(lines) + "\n"


def write_report(result: SuiteResult, out: Path, *, command: str | None = None) -> dict[str, Path]:
    """Write the three report files into ``out``; returns their paths."""
    import rerun as rr

    grouped = group_series(result.plots, result.series)
    out.mkdir(parents=True, exist_ok=True)
    command = command or " ".join(["motionhub", *sys.argv[1:]])
    table = markdown_table(result)
    payload = {
        "suite": result.name,
        "command": command,
        "motionhub": version("motionhub"),
        "rerun_sdk": rr.__version__,
        "dataset_revisions": result.revisions,
        "checks": result.checks,
        "results": result.results,
    }
    paths = {"json": out / "results.json", "markdown": out / "results.md", "rrd": out / "report.rrd"}
    paths["json"].write_text(json.dumps(payload, indent=1, default=float) + "\n")
    paths["markdown"].write_text(table)

    colours = [tuple(item.get("color") or colour(k)) for k, item in enumerate(result.skeletons)]
    by_name = {item["path"].rpartition("/")[2]: rgb for item, rgb in zip(result.skeletons, colours)}
    end_s = max((_duration(item) for item in result.skeletons), default=0.0)
    points = [_extent_points(item) for item in result.skeletons]
    blueprint = layout(
        text="report",
        text_name="results",
        space="world",
        eye=eye_on(np.concatenate(points) if points else np.zeros((0, 3))),
        hidden=[f"{item['path']}/collision_geometries" for item in result.skeletons if "urdf" in item],
        plots=grouped,
    )
    rec = rr.RecordingStream(f"motionhub_eval_{result.name}")
    rec.save(paths["rrd"], default_blueprint=blueprint)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "report",
        rr.TextDocument(
            f"{table}\n{_legend(result, colours, end_s)}\n## How it was made\n\n- command: `{command}`\n"
            f"- motionhub {payload['motionhub']}, rerun-sdk {rr.__version__}\n",
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )
    for item, rgb in zip(result.skeletons, colours):
        _log_item(rec, item, rgb, _duration(item) < end_s - 1e-9)
    for overlay in result.overlays:
        log_overlay(rec, overlay)
    log_plots(rec, grouped, result.series, result.series_fps, by_name)
    rec.flush()
    rec.disconnect()
    return paths
