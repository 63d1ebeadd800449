"""iCub retargeting (WBGR + feasible base) on real walking clips, and the icub-retargets dataset."""

from __future__ import annotations

import json
import logging
from dataclasses import replace
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from hub.datasets import dataset_spec
from hub.datasets.build import build_dataset
from hub.datasets.frames import read_frames
from hub.datasets.icub_retargets import URDF_FILE, canonical_walk, support_motion, walking_bouts, world_vertices
from hub.datasets.validate import validate_dataset
from hub.datasets.view import record_episode
from hub.errors import MotionValueError, SourceFormatError
from hub.formats import read_bvh
from hub.robots.icub import ADHERENT_JOINTS, ICub, mesh_model, with_data_frames
from hub.robots.icub_retarget import TARGET_SEGMENTS, WBGR, RetargetConfig
from hub.rotations import quat_to_matrix
from hub.store import HubStore
from hub.transforms import mirror
from tests.conftest import ICUB_CLIPS, shared_path

WALK = "bandai_namco/dataset-2/dataset-2_walk_normal_001"
PONTON = "ponton_xsens_vr/locomotion_squat_vr_mid"
TURN = "bandai_namco/dataset-2/dataset-2_walk-turn-left_normal_001"


@pytest.fixture(scope="module")
def robot() -> ICub:
    return ICub(shared_path("icub/adherent/iCubGazeboSimpleCollisionsV2_5_xsens.urdf"))


@pytest.fixture(scope="module")
def wbgr(robot) -> WBGR:
    return WBGR(robot)


def _human(clip: str):
    return canonical_walk(read_bvh(shared_path(f"human/{clip}.bvh")), "bandai")


@pytest.fixture(scope="module")
def walk(wbgr):
    human = _human(WALK)
    return human, wbgr.retarget(human)


@pytest.fixture(scope="module")
def turn(wbgr):
    human = _human(TURN)
    return human, wbgr.retarget(human)


def _heading(quaternions: np.ndarray) -> np.ndarray:
    forward = -quat_to_matrix(quaternions)[:, :, 0]  # root_link +x points backwards
    return np.unwrap(np.arctan2(forward[:, 1], forward[:, 0]))


# -- the robot model -------------------------------------------------------------------------------
def test_model_has_adherent_joints_and_limits(robot):
    assert robot.model.nq == 32 and len(robot.q_index) == 32
    knee = ADHERENT_JOINTS.index("l_knee")
    assert np.degrees([robot.lower[knee], robot.upper[knee]]) == pytest.approx([-124.0, 4.0], abs=0.05)
    roll = ADHERENT_JOINTS.index("r_shoulder_roll")
    assert np.degrees([robot.lower[roll], robot.upper[roll]]) == pytest.approx([0.0, 160.8], abs=0.05)


def test_icub_models_with_data_frames_matches_the_adherent_urdf(robot, tmp_path):
    """The fallback without ../shared/data: icub-models' iCubGazeboV2_5 plus the data_* frames."""
    other = ICub(with_data_frames(mesh_model()[0], tmp_path / "icub.urdf"))
    rng = np.random.default_rng(0)
    frames = ["Pelvis", *TARGET_SEGMENTS]
    for _ in range(5):
        joints = rng.uniform(robot.lower, robot.upper)
        a = robot.placements(joints, [robot.frame_ids[f] for f in frames])
        a = [a[0].actInv(m) for m in a]
        b = other.placements(joints, [other.frame_ids[f] for f in frames])
        b = [b[0].actInv(m) for m in b]
        assert max(np.abs(x.homogeneous - y.homogeneous).max() for x, y in zip(a, b)) < 1e-4


def test_t_pose_reference_puts_the_arms_sideways(wbgr, robot):
    joints, errors = wbgr.t_pose()
    assert np.median(errors) < 1.0  # legs, torso, head meet the T-pose exactly; the arms up to the shoulder-pitch limit
    pelvis = robot.placements(joints, [robot.frame_ids["Pelvis"]])[0]
    for side, sign in (("l", 1), ("r", -1)):
        shoulder, wrist = (
            robot.data.oMi[robot.model.getJointId(f"{side}_{j}")].translation for j in ("shoulder_yaw", "wrist_pitch")
        )
        direction = pelvis.rotation.T @ (wrist - shoulder)
        assert sign * direction[1] / np.linalg.norm(direction) > np.cos(np.radians(25))


# -- retargeting quality on real clips -------------------------------------------------------------
@pytest.mark.parametrize("clip", ["walk", "turn"])
def test_retarget_quality_on_real_clips(clip, request, robot):
    human, result = request.getfixturevalue(clip)
    n = human.num_frames
    assert len(result.joints) == n and np.isfinite(result.joints).all() and np.isfinite(result.base_position).all()
    assert ((result.joints >= robot.lower) & (result.joints <= robot.upper)).all()
    assert result.converged.mean() > 0.99
    assert np.median(result.orientation_error_deg) < 10.0
    assert result.vertices[..., 2].min() > -0.01
    # the stored poses reproduce the vertices, and the support foot's contact point stays put
    vertices = world_vertices(robot, result.joints, result.base_position, result.base_quaternion)
    assert np.abs(vertices - result.vertices).max() < 1e-9
    held, switched = support_motion(vertices, np.zeros(n, int), result.contacts)
    assert len(held) > n / 4 and held.max() < 0.005
    assert (
        len(switched) == 0 or switched.max() < 0.005
    )  # re-anchoring on another vertex of the foot lifts the robot a little
    assert 0.55 < np.median(result.base_position[:, 2]) < 0.70  # root_link 0.62 m above the soles at q = 0
    # both feet take turns: steps happen
    assert (
        result.contacts[:, 0].mean() > 0.3
        and result.contacts[:, 1].mean() > 0.3
        and (result.contacts.sum(axis=1) >= 1).all()
    )


def test_turn_turns_and_its_mirror_turns_the_other_way(turn, wbgr):
    human, result = turn
    turned = np.degrees(_heading(result.base_quaternion)[-1] - _heading(result.base_quaternion)[0])
    assert turned > 60  # walk-turn-left: +67 to +100 deg in the source (SOURCES.md)
    mirrored = wbgr.retarget(mirror(human))
    assert np.degrees(_heading(mirrored.base_quaternion)[-1] - _heading(mirrored.base_quaternion)[0]) == pytest.approx(
        -turned, abs=3
    )
    left, right = ADHERENT_JOINTS.index("l_knee"), ADHERENT_JOINTS.index("r_knee")
    assert np.abs(mirrored.joints[:, left] - result.joints[:, right]).mean() < np.radians(3)


def test_walking_moves_forward_at_a_walking_speed(walk):
    _, result = walk
    seconds = (len(result.joints) - 1) / result.fps
    heading = _heading(result.base_quaternion)
    displacement = result.base_position[-1, :2] - result.base_position[0, :2]
    speed = np.linalg.norm(displacement) / seconds
    assert 0.2 < speed < 1.2
    assert np.cos(np.arctan2(displacement[1], displacement[0]) - np.median(heading)) > 0.9  # forward, not sideways


# -- bad input -------------------------------------------------------------------------------------
def test_the_retarget_does_not_depend_on_where_the_clip_starts(wbgr):
    """10 random start offsets of a turn agree with the whole clip on their overlapping frames within 1 deg."""
    human = _human(TURN).slice(0, 160)
    whole = wbgr.retarget(human)
    for offset in np.random.default_rng(0).integers(1, 100, 10):
        late = wbgr.retarget(human.slice(int(offset), 160))
        assert np.degrees(np.abs(late.joints - whole.joints[offset:])).max() < 1.0


def test_the_imitation_learning_csv_of_a_retarget(walk):
    from hub.robots.icub import ADHERENT_JOINTS
    from hub.robots.icub_retarget import icub_csv_text

    _, result = walk
    lines = icub_csv_text(result).splitlines()
    header = lines[0].split(",")
    assert header[:9] == ["frame", "time_s", "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"]
    assert header[9:] == list(ADHERENT_JOINTS) and len(lines) == len(result.joints) + 1
    row = np.array(lines[11].split(","), dtype=float)
    assert row[0] == 10 and np.isclose(row[1], 0.2) and np.allclose(row[2:5], result.base_position[10], atol=1e-6)
    assert np.allclose(row[5:9], result.base_quaternion[10], atol=1e-6) and np.allclose(
        row[9:], result.joints[10], atol=1e-6
    )


def test_bad_input_errors(robot, wbgr, walk, tmp_path):
    human, _ = walk
    bvh = read_bvh(shared_path(f"human/{WALK}.bvh"))
    with pytest.raises(MotionValueError, match="lacks the segments"):
        wbgr.retarget(bvh.slice(0, 10))  # a source skeleton, not the canonical human
    with pytest.raises(MotionValueError, match="resample it to 50"):
        wbgr.retarget(replace(human, fps=30.0))
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'/>")
    with pytest.raises(SourceFormatError, match="broken.urdf"):
        ICub(broken)
    bare = tmp_path / "bare.urdf"
    bare.write_text(mesh_model()[0].read_text())
    with pytest.raises(SourceFormatError, match="data_Pelvis"):
        ICub(bare)


def test_ik_that_does_not_converge_is_flagged_and_counted_never_dropped(robot, walk):
    human, _ = walk
    result = WBGR(robot, RetargetConfig(max_iterations=1)).retarget(human.slice(0, 40))
    assert len(result.joints) == 40 and (~result.converged).sum() > 0 and np.isfinite(result.joints).all()


# -- the dataset -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def icub_root(real_store) -> Path:
    return real_store.dataset_dir("motionhub/icub-retargets")


def test_dataset_builds_loads_and_validates(icub_root):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    report = validate_dataset(icub_root)
    assert report.ok, report.text()
    dataset = LeRobotDataset("motionhub/icub-retargets", root=icub_root)
    bouts = len(walking_bouts(canonical_walk(read_bvh(shared_path(f"human/{PONTON}.bvh.gz")), "xsens")))
    assert dataset.meta.total_episodes == 2 * (len(ICUB_CLIPS) - 1 + bouts) and dataset.fps == 50
    assert dataset.meta.features["observation.state"]["names"] == list(ADHERENT_JOINTS)
    episodes = {
        (e["clip"], e["mirrored"]): e for e in json.loads((icub_root / "meta/motionhub.json").read_text())["episodes"]
    }
    # tasks measured on the retargeted base: the straight walk forward, the turn a turn (its heading changes by more
    # than 45 deg, to the left, and to the right in the mirror), the CMU start-walk-stop a start-stop
    assert episodes[(WALK, False)]["task"] == "forward" and episodes[(WALK, False)]["source_task"] == "forward"
    assert episodes[(TURN, False)]["task"] == episodes[(TURN, True)]["task"] == "turn"
    assert episodes[(TURN, False)]["heading_change_deg"] > 45 > -45 > episodes[(TURN, True)]["heading_change_deg"]
    assert episodes[("cmu_subject131/131_02", False)]["task"] == "start-stop"
    bout = episodes[(f"{PONTON}/065.5-071.0s", False)]  # a bout of Ponton's take is a clip of its own, with its licence
    assert (
        bout["source"] == "ponton"
        and bout["licence"].startswith("CC BY-NC-SA 4.0")
        and bout["travel_s"]["sideways"] > 1
    )
    assert "CC BY-NC-SA 4.0" in (icub_root / "README.md").read_text()
    assert set(dataset.meta.tasks.index) <= {
        "forward",
        "diagonal",
        "sideways",
        "backward",
        "turn",
        "start-stop",
        "standing",
    }
    assert ICub(icub_root / URDF_FILE).model.nq == 32
    frame = dataset[0]
    assert frame["observation.state"].shape == (32,) and frame["observation.base_orientation"].shape == (4,)


def test_validate_catches_a_joint_beyond_its_limit(icub_root, tmp_path):
    import shutil

    copy = tmp_path / "icub"
    shutil.copytree(icub_root, copy)
    path = next((copy / "data").glob("*/*.parquet"))
    table = pq.read_table(path)
    frames = read_frames(copy)
    state = frames["observation.state"].copy()
    state[5, ADHERENT_JOINTS.index("l_knee")] = np.radians(30)  # the knee bends backwards
    import pyarrow as pa

    column = pa.FixedSizeListArray.from_arrays(pa.array(state.reshape(-1).astype(np.float32)), 32)
    pq.write_table(table.set_column(table.column_names.index("observation.state"), "observation.state", column), path)
    report = validate_dataset(copy)
    assert not report.ok and "outside, first joint l_knee" in report.text()


def test_view_shows_the_robot_beside_the_human(icub_root, tmp_path):
    from hub.rerun_views import layout_problems, read_back
    from hub.robots.icub import mesh_model

    out = record_episode(icub_root, 1, tmp_path / "icub.rrd")
    views, data = read_back(out)
    assert "/world/skeleton/joints" in data and "/world/icub/base" in data
    assert sum(p.startswith("/world/icub/visual_geometries/") for p in data) > 30  # the meshes, in the world's space
    # the root link's frame, which the meshes hang from, is attached to the world by the stored base pose
    base = data["/world/icub/base"]
    assert data["/world/icub"]["CoordinateFrame:frame"] == base["Transform3D:child_frame"] == ["icub/root_link"]
    assert base["Transform3D:parent_frame"] == ["tf#/world"]
    assert layout_problems(out, {"world/icub": mesh_model()}) == []
    plots = {v["origin"]: v["name"] for v in views if v["class"] == "TimeSeries"}
    assert set(plots) == {"plots/contacts", "plots/orientation_error/legs", "plots/orientation_error/upper"}
    assert "[deg]" in plots["plots/orientation_error/legs"]
    assert data["/plots/contacts/left"]["SeriesLines:names"] == ["left"]


def test_demo_build_without_shared_data(tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("MOTIONHUB_SHARED_DATA", str(tmp_path / "absent"))
    with caplog.at_level(logging.WARNING):
        spec = dataset_spec("icub-retargets")
        root = build_dataset(spec, HubStore(tmp_path / "hub"))
    assert spec.from_demo and any("icub-models" in r.message for r in caplog.records)
    assert validate_dataset(root).ok


def test_a_clip_with_missing_joints_fails_the_build_naming_the_file(tmp_path):
    import json
    import shutil

    from hub.errors import BuildError

    bandai = shared_path("human/bandai_namco")
    source = tmp_path / "human" / "bandai_namco"
    shutil.copytree(bandai / "cfg", source / "cfg")
    (source / "dataset-2").mkdir()
    clip = Path(WALK).name
    (source / "dataset-2" / f"{clip}.bvh").write_text(
        (bandai / "dataset-2" / f"{clip}.bvh").read_text().replace("LowerLeg_L", "Shin_L")
    )
    (source / "dataset-2" / f"{clip}.json").write_text(
        json.dumps(json.loads((bandai / "dataset-2" / f"{clip}.json").read_text()))
    )
    store = HubStore(tmp_path / "hub")
    with pytest.raises(BuildError, match=rf"{clip}.bvh.*lacks the joints \['LowerLeg_L'\]"):
        build_dataset(dataset_spec("icub-retargets", source.parent), store)
    assert not store.dataset_dir("motionhub/icub-retargets").exists()


def test_the_walking_clips_include_standing_idle_to_stop_into(human_dir):
    from hub.datasets.icub_retargets import walking_clips

    clips = walking_clips(human_dir)
    idle = [c for c in clips if c.source == "reactidle"]
    assert [c.id for c in idle] == ["reactidle/002_genuine", "reactidle/003_genuine"]
    assert {c.task for c in idle} == {"standing"} and "standing" not in {c.task for c in clips if c not in idle}
    assert {c.task for c in clips} >= {"forward", "turn-left", "backward", "start-walk-stop"}


def test_pontons_takes_are_cut_into_walking_bouts_and_step_sideways_both_ways(wbgr):
    from hub.datasets.human_sources import ponton_clips
    from hub.datasets.icub_retargets import RUN_MPS, travel, walking_bouts

    clips = {c.id: c for c in ponton_clips(shared_path("human"))}
    assert set(clips) == {"ponton_xsens_vr/locomotion_squat_vr_mid", "ponton_xsens_vr/JL_mm_run"}
    squat = canonical_walk(clips["ponton_xsens_vr/locomotion_squat_vr_mid"].load(), "xsens")
    bouts = walking_bouts(squat)
    assert bouts[0][0] == 0 and all(a[1] == b[0] for a, b in zip(bouts, bouts[1:]))  # cut at still runs, no gap
    # SOURCES.md section 11: side-steps to the actor's right at 60.9-64.5 s and to the left at 66.6-70.3 s
    left = next((a, b) for a, b in bouts if a <= 66.6 * 50 and b >= 70.3 * 50)
    run = canonical_walk(clips["ponton_xsens_vr/JL_mm_run"].load(), "xsens")
    speeds = [
        np.linalg.norm(np.diff(run.root_positions[a:b, :2], axis=0), axis=1).max() * 50 for a, b in walking_bouts(run)
    ]
    assert 0 < len(speeds) and max(speeds) < 2 * RUN_MPS  # the run's sprints are left out (frame-to-frame, unsmoothed)
    part = squat.slice(*left)
    for mirrored, side in ((False, 1.0), (True, -1.0)):
        result = wbgr.retarget(mirror(part) if mirrored else part)
        moved = travel(result.base_position, result.base_quaternion, result.fps)["seconds"]
        assert moved["sideways"] > 1.0 and moved["forward"] < 0.2 and moved["backward"] < 0.2
        forward = -quat_to_matrix(result.base_quaternion[0])[:2, 0]
        shift = result.base_position[-1, :2] - result.base_position[0, :2]
        assert side * (forward[0] * shift[1] - forward[1] * shift[0]) > 0.3  # to the robot's left, mirrored right
