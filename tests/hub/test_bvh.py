"""BVH reading and writing on the real sources (../shared/data) and on bad input."""

import gzip

import numpy as np
import pytest

from hub.errors import SourceFormatError
from hub.formats import read_asf_amc, read_bvh, read_deepmimic, read_h36m_expmap, write_bvh
from hub.io import Y_UP_TO_Z_UP
from tests.conftest import shared_path

JOINT_POS = "quadruped/motion_imitation/retarget_motion/data"


def _joint_pos(name: str) -> np.ndarray:
    rows = [
        [float(v) for v in line.replace("\t", "").split(",") if v.strip()]
        for line in open(shared_path(f"{JOINT_POS}/{name}_joint_pos.txt"))
    ]
    return np.array(rows).reshape(len(rows), 27, 3)


def _motion_imitation_frame(motion, start: int, stop: int) -> np.ndarray:
    """FK back in the BVH's Y-up axes and metres, re-centred like retarget_motion.py (frame 0 root x, z = 0)."""
    p = motion.positions()[start:stop] @ Y_UP_TO_Z_UP  # row form of C^T p
    p[..., [0, 2]] -= p[0, 0, [0, 2]]
    return p


def _best_yaw_about_y(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotate a (T, J, 3) about +Y by the angle that best fits b (2D Procrustes on x, z)."""
    ax, az, bx, bz = a[..., 0].ravel(), a[..., 2].ravel(), b[..., 0].ravel(), b[..., 2].ravel()
    theta = np.arctan2(np.sum(az * bx - ax * bz), np.sum(ax * bx + az * bz))
    c, s = np.cos(theta), np.sin(theta)
    out = a.copy()
    out[..., 0], out[..., 2] = c * a[..., 0] + s * a[..., 2], -s * a[..., 0] + c * a[..., 2]
    return out


@pytest.mark.parametrize(
    "name, clip, start, stop, yawed",
    [
        ("dog_walk00", "D1_007_KAN01_001", 0, None, False),
        ("dog_run01", "D1_010_KAN01_002", 0, None, False),
        ("dog_run02", "D1_010_KAN01_003", 0, None, False),
        ("dog_pace", "D1_007_KAN01_001", 226, 265, True),  # dog_walk00 frames 226-264, yawed +99.4 deg
        ("dog_trot", "D1_009_KAN01_001", 416, 449, True),  # dog_walk03 frames 416-448, yawed +89.5 deg
    ],
)
def test_dog_fk_reproduces_motion_imitation_joint_pos(dog_bvh_dir, name, clip, start, stop, yawed):
    reference = _joint_pos(name)
    ours = _motion_imitation_frame(read_bvh(dog_bvh_dir / f"{clip}.bvh.gz"), start, stop or len(reference))
    if yawed:
        ours = _best_yaw_about_y(ours, reference)
    assert ours.shape == reference.shape
    assert np.abs(ours - reference).max() < 1e-4


def test_dog_bvh_format_facts(dog_bvh_dir):
    m = read_bvh(dog_bvh_dir / "D1_007_KAN01_001.bvh.gz")
    assert (m.fps, m.skeleton.num_joints, sum(m.skeleton.end_sites), m.meta["units"]) == (60, 27, 6, "cm")
    toes = [m.skeleton.index(f"{s}{p}_end") for s in ("Left", "Right") for p in ("Hand", "Foot")]
    assert (
        -0.01 < np.percentile(m.positions()[:, toes, 2], 1) < 0.015
    )  # ground is z = 0 when the ROOT OFFSET is ignored
    pos = m.positions()
    neck_minus_hips = pos[:, m.skeleton.index("Neck")] - pos[:, 0]
    left_minus_right = pos[:, m.skeleton.index("LeftShoulder")] - pos[:, m.skeleton.index("RightShoulder")]
    assert (np.cross(neck_minus_hips, left_minus_right)[:, 2] > 0).mean() > 0.99  # Left* is anatomical left, Z up


def _sources():
    return [
        ("dog", "quadruped/ai4animation_mann_dog_bvh/D1_010_KAN01_002.bvh.gz", {}),
        ("bandai-1", "human/bandai_namco/dataset-1/dataset-1_walk_normal_001.bvh", {}),
        ("bandai-2", "human/bandai_namco/dataset-2/dataset-2_walk-turn-left_normal_001.bvh", {}),
        ("bandai-takes", "human/bandai_namco/dataset-2-takes/dataset-2_walk_active_002.bvh.gz", {}),
        ("cmu131", "human/cmu_subject131/131_01.bvh", {}),
        ("reactidle", "human/reactidle/003_genuine.bvh", {"root_offset": "add"}),
        ("sparseposer", "human/sparseposer_skeletons/female_161_81.txt", {}),
    ]


@pytest.mark.parametrize("label, relative, options", _sources(), ids=[s[0] for s in _sources()])
def test_bvh_write_then_read_reproduces_positions(tmp_path, label, relative, options):
    motion = read_bvh(shared_path(relative), **options)
    out = tmp_path / "clip.bvh"
    write_bvh(motion, out)
    again = read_bvh(out, units="cm")
    assert again.skeleton.names == motion.skeleton.names
    assert again.fps == motion.fps
    assert np.abs(again.positions() - motion.positions()).max() < 1e-6


def test_other_human_sources_write_then_read_as_bvh(tmp_path):
    clips = {
        "cmu14": lambda: read_asf_amc(
            shared_path("human/cmu_subject14/14.asf"), shared_path("human/cmu_subject14/14_30.amc")
        ).slice(0, 600),
        "h36m": lambda: read_h36m_expmap(shared_path("human/h36m_expmap/S7/sitting_2.txt")).slice(0, 600),
        "deepmimic": lambda: read_deepmimic(shared_path("human/deepmimic/motions/humanoid3d_walk.txt")),
    }
    for label, load in clips.items():
        motion = load()
        write_bvh(motion, tmp_path / f"{label}.bvh")
        again = read_bvh(tmp_path / f"{label}.bvh", units="cm")
        assert again.skeleton.names == motion.skeleton.names, label
        assert np.abs(again.positions() - motion.positions()).max() < 1e-6, label


def test_bandai_position_channels_are_kept_per_joint(human_dir):
    m = read_bvh(human_dir / "bandai_namco/dataset-2/dataset-2_walk_normal_001.bvh")
    assert m.local_translations is not None
    hips = m.positions()[:, m.skeleton.index("Hips")]
    assert abs(hips[0, 2] - 0.931) < 0.005  # SOURCES: frame 0 Hips y = 93.1 cm


def test_gzip_and_plain_read_the_same(tmp_path, human_dir):
    src = human_dir / "cmu_subject131/131_01.bvh"
    gz = tmp_path / "131_01.bvh.gz"
    gz.write_bytes(gzip.compress(src.read_bytes()))
    assert np.array_equal(read_bvh(gz).rotations, read_bvh(src).rotations)


# -- bad input ------------------------------------------------------------------------------------
GOOD = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0 0 0 0 10 0 0
1 90 0 0 0 0 20 0 0
"""


def _write(tmp_path, text: str, name: str = "bad.bvh"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_small_bvh_reads(tmp_path):
    m = read_bvh(_write(tmp_path, GOOD), units="cm")
    assert (m.num_frames, m.fps, m.skeleton.names) == (2, 30, ("Hips", "Spine", "Spine_end"))


@pytest.mark.parametrize(
    "edit, message, line",
    [
        (
            lambda t: t.rsplit("\n", 2)[0] + "\n",
            r"header says 2 frames but only 1 data lines follow; is the file truncated\?",
            19,
        ),
        (lambda t: t.split("MOTION")[0][:-60], r"no MOTION section", None),
        (
            lambda t: t.replace("1 90 0 0 0 0 20 0 0", "1 90 0 0 0 0 20 0"),
            r"frame 1 has 8 channel values but HIERARCHY declares 9",
            20,
        ),
        (lambda t: t.replace("1 90 0 0 0 0 20 0 0", "1 90 0 0 nan 0 20 0 0"), r"frame 1 channel 4 is nan", 20),
        (lambda t: t.replace("0 90 0 0 0 0 10 0 0", "0 90 0 inf 0 0 10 0 0"), r"frame 0 channel 3 is inf", 19),
        (
            lambda t: t.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Zrotation Yrotation"),
            r"rotation channels 'ZZY'",
            9,
        ),
        (lambda t: t.replace("CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation"), r"unknown channel 'Wrotation'", 9),
        (
            lambda t: t.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 4 Zrotation Xrotation Yrotation"),
            r"declares 4 channels",
            9,
        ),
        (
            lambda t: t.replace("OFFSET 0 10 0\n    CHANNELS", "OFFSET 0 nan 0\n    CHANNELS"),
            r"OFFSET of Spine has NaN",
            8,
        ),
    ],
    ids=[
        "truncated-frames",
        "truncated-hierarchy",
        "channel-count",
        "nan",
        "inf",
        "rotation-order",
        "channel-name",
        "channel-number",
        "nan-offset",
    ],
)
def test_malformed_bvh_names_file_and_line(tmp_path, edit, message, line):
    path = _write(tmp_path, edit(GOOD))
    with pytest.raises(SourceFormatError, match=message) as info:
        read_bvh(path, units="cm")
    assert str(info.value).startswith(f"bad.bvh:{line}:" if line else "bad.bvh")
    assert info.value.path == str(path)


def test_truncated_gzip_is_reported(tmp_path, human_dir):
    data = gzip.compress((human_dir / "cmu_subject131/131_01.bvh").read_bytes())
    path = tmp_path / "cut.bvh.gz"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(SourceFormatError, match="cut.bvh.gz: truncated or corrupt gzip"):
        read_bvh(path)


def test_failed_write_leaves_no_file(tmp_path):
    m = read_bvh(_write(tmp_path, GOOD), units="cm")
    out = tmp_path / "out.bvh"
    with pytest.raises(ValueError, match="unknown rotation order"):
        write_bvh(m, out, default_order="ABC")
    m.meta["rotation_orders"] = {"Hips": "QQQ"}
    with pytest.raises(ValueError, match="unknown rotation order"):
        write_bvh(m, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.bvh"]
