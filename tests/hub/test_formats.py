"""Readers other than BVH, on the real sources and on bad input."""

import json

import numpy as np
import pytest

from hub.errors import SourceFormatError, UnsupportedConversionError
from hub.formats import (
    detect_format,
    read_amp_json,
    read_asf_amc,
    read_deepmimic,
    read_dlc,
    read_h36m_expmap,
    read_motion,
    read_vr_csv,
    write_amp_json,
)
from hub.formats.amp_json import RobotMotion
from tests.conftest import shared_path

DLC_FILES = {
    "video2d/autogaita_mouse_beam/PCCD3_Mouse15_25mm_run3-6DLC_resnet50_SIMINewOct24shuffle1_200000.csv": (
        831,
        15,
        True,
    ),
    "video2d/autogaita_mouse_beam/PCCD3_Mouse15_25mm_run3-6DLC_resnet50_BeamTraining1Dec27shuffle1_20000.csv": (
        831,
        3,
        True,
    ),
    "video2d/autogaita_mouse_beam/PCCD3_Mouse14_25mm_run3-6DLC_resnet50_SIMINewOct24shuffle1_200000.csv": (
        430,
        15,
        True,
    ),
    "video2d/autogaita_mouse_beam/PCCD3_Mouse14_25mm_run3-6DLC_resnet50_BeamTraining1Dec27shuffle1_20000.csv": (
        430,
        3,
        True,
    ),
    "video2d/deeplabcut_examples/openfield-Pranav__m4s1__CollectedData_Pranav.csv": (116, 4, False),
    "video2d/deeplabcut_examples/openfield-Pranav__m4s1__CollectedData_Pranav.h5": (116, 4, False),
    "video2d/deeplabcut_examples/Reaching-Mackenzie__reachingvideo1__CollectedData_Mackenzie.csv": (55, 5, False),
    "video2d/deeplabcut_examples/golden_mouse__CollectedData_shaokai.csv": (20, 27, False),
    "video2d/deeplabcut_examples/golden_mouse__videos__golden_mouseDLC_dlcrnetms5_golden_mouseOct19shuffle1_2000.h5": (
        4860,
        27,
        True,
    ),
}


@pytest.mark.parametrize("relative", sorted(DLC_FILES), ids=lambda r: r.rsplit("/", 1)[-1][:40])
def test_every_deeplabcut_file_parses(relative):
    frames, parts, tracked = DLC_FILES[relative]
    k = read_dlc(shared_path(relative))
    assert (k.num_frames, len(k.bodyparts), k.likelihood is not None) == (frames, parts, tracked)
    assert k.xy.shape == (frames, parts, 2)
    if tracked:
        assert np.all((k.likelihood >= 0) & (k.likelihood <= 1))


def test_every_deeplabcut_example_is_covered():
    """Every file of the DeepLabCut example folders has its expected shape in DLC_FILES (the horse tracks: below)."""
    video2d = shared_path("video2d")
    found = {
        str(p.relative_to(video2d.parent))
        for folder in ("deeplabcut_examples", "autogaita_mouse_beam")
        for p in (video2d / folder).rglob("*")
        if p.suffix in (".csv", ".h5")
    }
    assert found - {"video2d/deeplabcut_examples/conversion_table_quadruped.csv"} == set(DLC_FILES)


def test_every_deeplabcut_horse_track_parses():
    """The Auburn horse gait tracks (SOURCES.md): real DeepLabCut video analysis, 16 body parts with likelihoods."""
    tracks = sorted(shared_path("video2d/horse_dlc_gait_auburn").glob("*.h5"))
    assert len(tracks) >= 60
    for path in tracks:
        k = read_dlc(path)
        assert len(k.bodyparts) == 16 and k.num_frames >= 60 and k.xy.shape == (k.num_frames, 16, 2), path.name
        assert np.all((k.likelihood >= 0) & (k.likelihood <= 1)), path.name


def test_deeplabcut_index_styles_and_h5_agree():
    csv = read_dlc(shared_path("video2d/deeplabcut_examples/openfield-Pranav__m4s1__CollectedData_Pranav.csv"))
    h5 = read_dlc(shared_path("video2d/deeplabcut_examples/openfield-Pranav__m4s1__CollectedData_Pranav.h5"))
    assert csv.bodyparts == h5.bodyparts == ("snout", "leftear", "rightear", "tailbase")
    assert np.array_equal(csv.xy, h5.xy) and csv.frame_ids == h5.frame_ids
    golden = read_dlc(
        shared_path("video2d/deeplabcut_examples/golden_mouse__CollectedData_shaokai.csv")
    )  # three index columns
    assert golden.frame_ids[0] == "labeled-data/golden_mouse/img0067.png" and golden.frame_numbers[0] == 67
    assert np.isnan(golden.xy[0, 0]).all()  # nose unlabelled in img0067


@pytest.mark.parametrize(
    "text, message, line",
    [
        (
            "bodyparts,a,a\ncoords,x,y\n0,1,2\n",
            r"header rows must be scorer, \[individuals,\] bodyparts, coords; row 1 starts with 'bodyparts'",
            1,
        ),
        ("scorer,s,s\nbodyparts,a,a\n0,1,2\n", r"row 3 starts with '0'", 3),
        ("scorer,s,s\nbodyparts,a,a\ncoords,x,z\n0,1,2\n", r"body part 'a' has no 'y' column", 3),
        ("scorer,s,s\nbodyparts,a,a\ncoords,x,y\n0,1,two\n", r"cell 'two' is not a number", 4),
        ("scorer,s,s\nbodyparts,a,a\ncoords,x,y\n0,1\n", r"row has 2 columns; the header has 3", 4),
        ("scorer,s,s\nbodyparts,a,a,b\ncoords,x,y\n0,1,2\n", r"header row 'bodyparts' has 4 columns", 2),
    ],
)
def test_deeplabcut_wrong_header_names_the_line(tmp_path, text, message, line):
    path = tmp_path / "labels.csv"
    path.write_text(text)
    with pytest.raises(SourceFormatError, match=message) as info:
        read_dlc(path)
    assert str(info.value).startswith(f"labels.csv:{line}:")


def test_vr_csv_all_samples_with_missing_hands_masked():
    folder = shared_path("human/xr_motion_samples")
    rows = {
        "who_is_alyx": 340,
        "liebers_labstudy21": 517,
        "rmiller_ball22": 225,
        "moore_cross": 1350,
        "boxrr": 1445,
        "vr_net": 797,
        "liebers_beatsaber": 470,
    }
    for path in sorted(folder.glob("*.csv")):
        tracks = read_vr_csv(path)
        assert tracks.num_samples == next(n for k, n in rows.items() if path.name.startswith(k))
        assert np.all(np.diff(tracks.times) >= 0)
        for device in ("head", "left_hand", "right_hand"):
            ok = tracks.valid[device]
            assert np.allclose(np.linalg.norm(tracks.rotations[device][ok], axis=-1), 1, atol=0.05)
            assert np.isnan(tracks.positions[device][~ok]).all()
    beat = read_vr_csv(folder / "liebers_beatsaber23__fixed.csv")
    assert beat.valid["head"].all() and not beat.valid["left_hand"][:34].any() and not beat.valid["right_hand"][0]
    assert (beat.valid["left_hand"].sum(), beat.valid["right_hand"].sum()) == (341, 261)  # empty cells kept missing


def test_vr_csv_axes_are_z_up_and_quaternion_order_comes_from_names():
    tracks = read_vr_csv(shared_path("human/xr_motion_samples/who_is_alyx__fixed_cutout.csv"))
    assert 1.45 < np.median(tracks.positions["head"][:, 2]) < 1.7  # head y 150-164 cm in Unity -> z
    bowling = read_vr_csv(
        shared_path("human/xr_motion_samples/liebers_labstudy21_bowling__fixed.csv")
    )  # w,x,y,z columns
    assert 1.6 < np.median(bowling.positions["head"][:, 2]) < 1.9
    # The headset looks along its own forward axis; that axis lies near the horizontal plane.
    for t in (tracks, bowling):
        from hub.rotations import quat_to_matrix

        forward = quat_to_matrix(t.rotations["head"])[:, :, 0]
        assert np.median(np.abs(forward[:, 2])) < 0.7


def test_vr_csv_bad_input(tmp_path):
    path = tmp_path / "vr.csv"
    path.write_text("delta_time_ms,head_pos_x\n0,1\n")
    with pytest.raises(SourceFormatError, match=r"vr.csv:1: missing columns \['head_pos_y'"):
        read_vr_csv(path)


@pytest.mark.parametrize(
    "relative, order, frames",
    [
        ("quadruped/amp_for_hardware/alescontrela_original/datasets/mocap_motions/trot0.txt", "FR_FL_RR_RL", 33),
        ("quadruped/amp_for_hardware/zerenluo123_a1/datasets/mocap_motions_a1/pace0.txt", "FL_FR_RL_RR", 39),
        ("quadruped/hku_imitation_from_video/datasets/video_motion_limp_aliengo/walk_turn.txt", "FL_FR_RL_RR", 210),
        ("quadruped/motion_imitation/motion_imitation/data/motions/dog_pace.txt", "FR_FL_RR_RL", 39),
    ],
)
def test_amp_json_reads_and_writes_both_leg_orders(tmp_path, relative, order, frames):
    path = shared_path(relative)
    motion = read_amp_json(path, leg_order=order)
    assert motion.num_frames == frames
    raw = np.array(json.loads(path.read_text())["Frames"])
    layout = "amp" if raw.shape[1] == 61 else "motion_imitation"
    write_amp_json(motion, tmp_path / "same.txt", leg_order=order, layout=layout)
    same = np.array(json.loads((tmp_path / "same.txt").read_text())["Frames"])
    assert np.abs(same[:, :31] - raw[:, :31]).max() < 1e-9  # positions, angles, toes: exact
    if layout == "amp":  # velocities recomputed by forward differences match the source's
        linear_joint_toe = np.r_[31:34, 37:61]
        assert np.abs(same[:-1, linear_joint_toe] - raw[:-1, linear_joint_toe]).max() < 0.02
        angular = np.abs(same[:-1, 34:37] - raw[:-1, 34:37])  # the sources' convention differs slightly
        assert np.percentile(angular, 99) < 0.03 and angular.max() < 0.15  # 5-decimal quaternions over 33 ms
    other = "FL_FR_RL_RR" if order == "FR_FL_RR_RL" else "FR_FL_RR_RL"
    write_amp_json(motion, tmp_path / "other.txt", leg_order=other, layout=layout)
    swapped = read_amp_json(tmp_path / "other.txt", leg_order=other)
    assert np.abs(swapped.joint_angles - motion.joint_angles).max() < 1e-9
    first_leg = np.array(json.loads((tmp_path / "other.txt").read_text())["Frames"])[:, 7:10]
    assert np.abs(first_leg - raw[:, 10:13]).max() < 1e-9  # FR <-> FL swapped in the file


def test_amp_json_leg_order_is_required():
    path = shared_path("quadruped/amp_for_hardware/zerenluo123_a1/datasets/mocap_motions_a1/pace0.txt")
    with pytest.raises(SourceFormatError, match="do not state their leg order"):
        read_motion(path)
    with pytest.raises(UnsupportedConversionError, match="unknown leg order"):
        read_amp_json(path, leg_order="LF_RF_LH_RH")
    with pytest.raises(UnsupportedConversionError, match="needs toe positions"):
        write_amp_json(
            RobotMotion(30, np.zeros((2, 3)), np.tile([0, 0, 0, 1.0], (2, 1)), np.zeros((2, 12))),
            "x.txt",
            leg_order="FL_FR_RL_RR",
        )


def test_deepmimic_walk():
    m = read_deepmimic(shared_path("human/deepmimic/motions/humanoid3d_walk.txt"))
    pos = m.positions()
    assert (m.num_frames, m.fps) == (39, 30)
    assert (
        abs(pos[-1, 0, 0] - pos[0, 0, 0] - 1.24) < 0.02 and abs(pos[:, 0, 2].mean() - 0.85) < 0.02
    )  # +X forward, Z up
    left = pos[:, m.skeleton.index("left_hip")] - pos[:, 0]
    assert (left[:, 1] > 0).all()  # left is +Y


def test_asf_amc_sitting_figures():
    m = read_asf_amc(shared_path("human/cmu_subject14/14.asf"), shared_path("human/cmu_subject14/14_30.amc"))
    pos = m.positions()
    floor = np.percentile(pos[:, [m.skeleton.index("ltoes_end"), m.skeleton.index("rtoes_end")], 2], 1)
    assert m.num_frames == 2573 and m.fps == 120
    assert abs(pos[:120, 0, 2].mean() - floor - 1.02) < 0.04  # SOURCES: root 1.02 m upright
    assert abs(np.median(pos[:, 0, 2]) - floor - 0.58) < 0.05  # seated 63 % of frames at 0.58 m


def test_asf_amc_bad_input(tmp_path):
    asf = shared_path("human/cmu_subject14/14.asf")
    lines = shared_path("human/cmu_subject14/14_30.amc").read_text().splitlines()[:80]
    bad = tmp_path / "bad.amc"
    bad.write_text("\n".join(lines).replace("lfemur ", "lfemurX ", 1) + "\n")
    with pytest.raises(SourceFormatError, match=r"bad.amc:\d+: unknown bone 'lfemurX'"):
        read_asf_amc(asf, bad)
    bad.write_text("\n".join(lines).replace("ltibia ", "ltibia 1 ", 1) + "\n")
    with pytest.raises(SourceFormatError, match="bone ltibia has 2 values but its dof declares 1"):
        read_asf_amc(asf, bad)


def test_h36m_integration_and_figures():
    m = read_h36m_expmap(shared_path("human/h36m_expmap/S1/sitting_2.txt"))
    pos = m.positions()
    sk = m.skeleton
    feet = [sk.index(n) for n in ("LeftToeBase", "RightToeBase", "LeftFoot", "RightFoot")]
    floor = np.percentile(pos[:, feet, 2].min(axis=1), 2)
    assert (m.num_frames, m.fps) == (2612, 50)
    assert 0.88 <= pos[:25, 0, 2].mean() - floor <= 0.96  # standing pelvis at the start
    assert abs(np.median(pos[:, 0, 2]) - floor - 0.51) < 0.05  # seated pelvis
    assert (pos[0, sk.index("LeftUpLeg"), 1] - pos[0, 0, 1]) > 0.1  # left is +Y


def test_h36m_bad_input(tmp_path):
    path = tmp_path / "s.txt"
    path.write_text(",".join(["0"] * 99) + "\n" + ",".join(["0"] * 98) + "\n")
    with pytest.raises(SourceFormatError, match="s.txt:2: expected 99 comma-separated values, found 98"):
        read_h36m_expmap(path)
    path.write_text(",".join(["0"] * 98 + ["nan"]) + "\n")
    with pytest.raises(SourceFormatError, match="s.txt:1: column 98 is not finite"):
        read_h36m_expmap(path)


def test_detect_format_of_every_source_kind():
    cases = {
        "quadruped/ai4animation_mann_dog_bvh/D1_003_KAN01_001.bvh.gz": "bvh",
        "human/sparseposer_skeletons/male_170_85.txt": "bvh",
        "human/cmu_subject14/14_30.amc": "asf/amc",
        "human/deepmimic/motions/humanoid3d_run.txt": "deepmimic",
        "quadruped/motion_imitation/motion_imitation/data/motions/dog_spin.txt": "amp-json",
        "human/h36m_expmap/S7/sitting_2.txt": "h36m-expmap",
        "video2d/deeplabcut_examples/Reaching-Mackenzie__reachingvideo1__CollectedData_Mackenzie.csv": "dlc-csv",
        "human/xr_motion_samples/vr_net__fixed_6m40s_to_7m0s.csv": "vr-csv",
    }
    for relative, fmt in cases.items():
        assert detect_format(shared_path(relative)) == fmt, relative


def test_unrecognised_file(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("hello\n")
    with pytest.raises(SourceFormatError, match="notes.txt:1: unrecognised motion format"):
        read_motion(path)
