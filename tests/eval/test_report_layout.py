"""Robots in their declared units, framing, named series, motions that end: the pieces of every recording."""

from __future__ import annotations

import re

import numpy as np
import pytest

from eval.registry import SuiteResult
from eval.reports import write_report
from hub.rerun_robot import log_urdf_robot, mesh_poses, mesh_unit
from hub.rerun_views import Plot, eye_on, layout_problems, read_back
from hub.skeleton import Skeleton
from tests.conftest import shared_path

ALIENGO = "quadruped/unitree_ros/robots/aliengo_description"
JOINTS = [f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf")]
STANDING = np.tile([0.0, 0.7, -1.4], 4)


@pytest.fixture
def aliengo():
    return shared_path(f"{ALIENGO}/urdf/aliengo.urdf"), shared_path("quadruped/unitree_ros/robots")


def _vertices(dae) -> np.ndarray:
    text = dae.read_text()
    values = re.search(r'<float_array id="[^"]*POSITION-array" count="\d+">([^<]*)<', text).group(1)
    return np.array(values.split(), float).reshape(-1, 3)


def test_declared_units_are_read(aliengo):
    urdf, package = aliengo
    assert mesh_unit(urdf.parent.parent / "meshes/calf.dae") == (0.0254, "Z_UP")
    assert mesh_unit(urdf.parent.parent / "meshes/trunk.dae") == (1.0, "Z_UP")
    scales = {(p.link, p.kind): p.scale for p in mesh_poses(urdf, package)}
    assert scales[("FR_calf", "visual")] == pytest.approx((0.0254,) * 3)
    assert scales[("trunk", "visual")] == (1.0, 1.0, 1.0)


def test_calf_mesh_in_its_unit_matches_the_collision_box(aliengo):
    """The calf box is 0.25 m long, from the knee (z = 0) down to the foot (z = -0.25)."""
    urdf, package = aliengo
    pose = next(p for p in mesh_poses(urdf, package) if p.link == "FR_calf" and p.kind == "visual")
    z = _vertices(pose.file)[:, 2] * pose.scale[2]
    assert -0.30 < z.min() < -0.25 and 0.0 < z.max() < 0.05
    assert (z.max() - z.min()) / pose.unit_m > 10  # at scale 1 the calf would be 12 m long


def _robot_recording(path, fixed: bool, aliengo) -> None:
    import rerun as rr
    import rerun.urdf as rru

    urdf, package = aliengo
    rec = rr.RecordingStream("units")
    rec.save(path)
    if fixed:
        log_urdf_robot(rec, "world/aliengo", urdf, JOINTS, STANDING[None], [[0, 0, 0.4]], [[0, 0, 0, 1.0]], 50, package)
    else:  # rerun's loader alone
        import os

        os.environ["ROS_PACKAGE_PATH"] = str(package)
        rru.UrdfTree.from_file_path(str(urdf), entity_path_prefix="world").log_urdf_to_recording(rec)
    rec.disconnect()


def test_robot_meshes_are_logged_in_their_units(aliengo, tmp_path):
    _robot_recording(tmp_path / "loader.rrd", False, aliengo)
    _robot_recording(tmp_path / "fixed.rrd", True, aliengo)
    robots = {"world/aliengo": aliengo}
    wrong = [p for p in layout_problems(tmp_path / "loader.rrd", robots) if "calf.dae" in p]
    assert len(wrong) == 4  # the loader alone logs the four calves at scale 1
    assert not [p for p in layout_problems(tmp_path / "fixed.rrd", robots) if "mesh" in p]


def test_two_robots_of_one_urdf_do_not_share_entities(aliengo, tmp_path):
    import rerun as rr

    urdf, package = aliengo
    rec = rr.RecordingStream("two")
    rec.save(tmp_path / "two.rrd")
    for k, path in enumerate(("world/left", "world/right")):
        log_urdf_robot(rec, path, urdf, JOINTS, STANDING[None], [[0, k, 0.4]], [[0, 0, 0, 1.0]], 50, package)
    rec.disconnect()
    data = read_back(tmp_path / "two.rrd")[1]
    for path in ("left", "right"):
        assert data[f"/world/{path}"]["CoordinateFrame:frame"] == [f"{path}/base"]  # the URDF's root link
        assert sum(p.startswith(f"/world/{path}/visual_geometries/") for p in data) > 10
    with pytest.raises(ValueError, match="two parts"):
        log_urdf_robot(rec, "world/robots/left", urdf, JOINTS, STANDING[None], [[0, 0, 0]], [[0, 0, 0, 1.0]], 50)


def test_eye_frames_the_points():
    points = np.array([[0.0, -2.0, 0.0], [1.0, 2.0, 1.5]])
    eye = eye_on(points)
    position = np.asarray(eye.position.as_arrow_array().to_pylist()[0])
    target = np.asarray(eye.look_target.as_arrow_array().to_pylist()[0])
    assert target == pytest.approx([0.5, 0.0, 0.75], abs=0.02)  # the box of the 0.5-99.5 percentiles
    direction = (position - target) / np.linalg.norm(position - target)
    assert direction[0] > 0.8 and direction[2] > 0.2  # from the front (+X), above
    half_fov = np.radians(25)
    corners = np.array([[x, y, z] for x in (0, 1) for y in (-2, 2) for z in (0, 1.5)])
    angles = np.arccos((corners - position) @ -direction / np.linalg.norm(corners - position, axis=1))
    assert angles.max() < half_fov * 1.6  # every corner within the (wider than tall) view


def _two_skeletons() -> SuiteResult:
    skeleton = Skeleton(["root", "tip"], [-1, 0], np.array([[0, 0, 0], [0, 0, 0.5]], float))
    long = np.tile([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]], (60, 1, 1))
    return SuiteResult(
        "two",
        {},
        [("a figure", 1.0, "m")],
        [
            {"path": "world/long", "label": "the long one", "skeleton": skeleton, "positions": long, "fps": 30},
            {"path": "world/short", "label": "the short one", "skeleton": skeleton, "positions": long[:15], "fps": 30},
        ],
        {"metrics/error/long": np.linspace(0, 1, 60), "metrics/error/other": np.zeros(60)},
        30,
        plots=[Plot("metrics/error", "error", "mm", "lower is better")],
    )


def test_report_layout_names_and_ends(tmp_path):
    result = _two_skeletons()
    rrd = write_report(result, tmp_path, command="test")["rrd"]
    assert layout_problems(rrd) == []
    views, first = read_back(rrd)
    last = read_back(rrd, which="last")[1]
    assert {v["class"] for v in views} == {"3D", "TextDocument", "TimeSeries"}
    assert next(v["name"] for v in views if v["class"] == "TimeSeries") == "error [mm] (lower is better)"
    assert first["/metrics/error/long"]["SeriesLines:names"] == ["long"]
    # a series named like a drawn item takes its colour; another gets one no item has
    assert first["/metrics/error/long"]["SeriesLines:colors"] == first["/world/long/joints"]["Points3D:colors"]
    assert first["/metrics/error/other"]["SeriesLines:colors"] not in (
        first["/world/long/joints"]["Points3D:colors"],
        first["/world/short/joints"]["Points3D:colors"],
    )
    assert first["/world/long/bones"]["LineStrips3D:strips"] == [[[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]]]  # parent -> child
    assert first["/world/long/joints"]["Points3D:positions"] == [[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]]
    assert last["/world/short_label"]["Points3D:labels"] == ["the short one (ended at 0.5 s)"]
    assert "Clear:is_recursive" in first["/world/short"] and "/world/long" not in first
    text = first["/report"]["TextDocument:text"][0]
    assert "| a figure | 1.0 | m |" in text and "the short one | 0.5 s (then cleared)" in text


def test_a_series_outside_every_plot_is_refused(tmp_path):
    result = _two_skeletons()
    result.series["metrics/elsewhere/x"] = np.zeros(60)
    with pytest.raises(ValueError, match="under no plot"):
        write_report(result, tmp_path / "report", command="test")
    assert not (tmp_path / "report").exists()  # refused before anything was written


def test_unnamed_series_are_reported(tmp_path):
    import rerun as rr
    import rerun.blueprint as rrb

    rec = rr.RecordingStream("bare")
    rec.save(tmp_path / "bare.rrd", default_blueprint=rrb.Blueprint(rrb.TimeSeriesView(origin="plots", name="p")))
    rec.send_columns(
        "plots/0", indexes=[rr.TimeColumn("frame", sequence=[0, 1])], columns=rr.Scalars.columns(scalars=[1.0, 2.0])
    )
    rec.disconnect()
    problems = layout_problems(tmp_path / "bare.rrd")
    assert "no text view shows a document" in problems and any("plots/0 is not named" in p for p in problems)
