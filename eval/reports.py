"""Evaluation reports: ``results.json``, ``results.md`` and a Rerun recording ``report.rrd``.

The recording holds, static: a text document (the command, motionhub and rerun-sdk versions,
dataset revisions, the results table) and the Z-up view coordinates; then on the ``frame`` and
``time`` timelines every drawn skeleton at its own fps (joints, bones, VR trackers), every URDF
robot (its meshes, joint transforms and base pose, through rerun's URDF loader) and every metric
series as scalar plots; a blueprint lays the 3D view and the plots side by side.
"""

from __future__ import annotations

import json
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np

from eval.registry import SuiteResult
from hub.rerun_robot import log_urdf_robot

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


def _log_skeleton(rec, rr, item: dict) -> None:
    sk, pos, fps = item["skeleton"], item["positions"], item["fps"]
    bones = [(j, p) for j, p in enumerate(sk.parents) if p >= 0]
    trackers = item.get("trackers")
    for i in range(len(pos)):
        rec.set_time("frame", sequence=i)
        rec.set_time("time", duration=i / fps)
        rec.log(f"{item['path']}/joints", rr.Points3D(pos[i], radii=0.012))
        rec.log(f"{item['path']}/bones", rr.LineStrips3D([[pos[i, p], pos[i, j]] for j, p in bones], radii=0.006))
        if trackers is not None:
            rec.log(f"{item['path']}/trackers", rr.Points3D(trackers[i], radii=0.025, colors=[0, 200, 80]))


def _log_robot(rec, rr, item: dict) -> None:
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


def write_report(result: SuiteResult, out: Path, *, command: str | None = None) -> dict[str, Path]:
    """Write the three report files into ``out``; returns their paths."""
    import rerun as rr
    import rerun.blueprint as rrb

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

    rec = rr.RecordingStream(f"motionhub_eval_{result.name}")
    blueprint = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="motions"),
            rrb.TimeSeriesView(origin="metrics", name="metrics"),
            column_shares=[3, 2],
        )
    )
    rec.save(paths["rrd"], default_blueprint=blueprint)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "report",
        rr.TextDocument(
            f"# {result.name}\n\n- command: `{command}`\n- motionhub {payload['motionhub']}, rerun-sdk {rr.__version__}\n\n{table}",
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )
    for item in result.skeletons:
        (_log_robot if "urdf" in item else _log_skeleton)(rec, rr, item)
    for path, values in result.series.items():
        values = np.asarray(values, dtype=np.float64)
        rec.send_columns(
            path,
            indexes=[
                rr.TimeColumn("frame", sequence=np.arange(len(values))),
                rr.TimeColumn("time", duration=np.arange(len(values)) / result.series_fps),
            ],
            columns=rr.Scalars.columns(scalars=values),
        )
    rec.flush()
    return paths
