"""Which scores an uploaded motion gets is eval's decision, by its morphology (``eval.scoring``)."""

import numpy as np
import pytest

from eval.scoring import Scorer
from hub.datasets.pose_features import pose_vector
from hub.demo import DEMO_DOG_CLIPS, demo_dog
from hub.errors import MotionValueError
from hub.formats import write_bvh
from hub.input_checks import Limits
from hub.root_frame import to_root_centric
from hub.store import HubStore


def test_the_morphology_of_an_upload_decides_its_scores(tmp_path):
    """A store without datasets or fits: the dog morphology stands on the demo skeleton and gets jitter only; JSON
    poses are recognised by their names (in any order) or their width, a BVH by its skeleton."""
    scorer = Scorer(HubStore(tmp_path), limits=Limits(max_frames=10_000), max_reports=2).load()
    dog = demo_dog(DEMO_DOG_CLIPS[0])
    poses = pose_vector(dog, to_root_centric(dog))
    names = scorer.morphologies["dog"].names
    morphology, reordered = scorer.poses_from_json(poses[:, ::-1].tolist(), names[::-1])
    assert morphology == "dog" and np.allclose(reordered, poses)
    assert scorer.poses_from_json(poses.tolist(), None)[0] == "dog"
    write_bvh(dog, tmp_path / "dog.bvh")
    morphology, from_bvh, fps = scorer.poses_from_bvh((tmp_path / "dog.bvh").read_bytes())
    assert morphology == "dog" and fps == dog.fps and np.allclose(from_bvh, poses, atol=1e-4)
    _, scores = scorer.score("dog", poses, dog.fps, None)
    assert list(scores) == ["jitter"] and scores["jitter"]["value"] > 0  # no GMM fits in this store
    with pytest.raises(MotionValueError, match="2 numbers per pose.*dog 129"):
        scorer.poses_from_json([[1.0, 2.0]], None)
    with pytest.raises(MotionValueError, match="lacks"):
        scorer.poses_from_json(poses[:, :5].tolist(), names[:5])


def test_reports_are_rendered_once_shared_and_evicted(tmp_path):
    """Reports live in the store's reports/ folder: rendered on the first request only, the same file for every
    concurrent request and for a second Scorer on the same store (another worker), the least recently used dropped."""
    from concurrent.futures import ThreadPoolExecutor

    store = HubStore(tmp_path)
    scorer = Scorer(store, limits=Limits(max_frames=10_000), max_reports=2).load()
    dog = demo_dog(DEMO_DOG_CLIPS[0])
    poses = pose_vector(dog, to_root_centric(dog))
    first, _ = scorer.score("dog", poses, dog.fps, None)
    assert (tmp_path / "reports" / first / "motion.npz").exists()
    assert not (tmp_path / "reports" / first / "report.rrd").exists()  # nothing rendered before it is asked for
    with ThreadPoolExecutor(8) as pool:
        paths = list(pool.map(scorer.report, [first] * 8))
    assert scorer.reports.renders == 1 and len(set(paths)) == 1 and paths[0].read_bytes()[:4] == b"RRF2"
    other_worker = Scorer(store, limits=Limits(max_frames=10_000), max_reports=2).load()
    assert other_worker.report(first) == paths[0] and other_worker.reports.renders == 0
    assert not [p for p in (tmp_path / "reports" / first).iterdir() if p.name.startswith(".render")]
    second, _ = scorer.score("dog", poses, dog.fps, None)
    scorer.report(first)  # first is now the more recently used, however close in time (the order is exact)
    used = [(tmp_path / "reports" / r).stat().st_mtime_ns for r in (second, first)]
    assert used[0] < used[1]
    third, _ = scorer.score("dog", poses, dog.fps, None)
    assert scorer.report(second) is None and scorer.report(first) and scorer.report(third)
    assert scorer.report("0" * 32) is None
    tight = Scorer(
        HubStore(tmp_path / "tight"), limits=Limits(max_frames=10_000), max_reports=8, max_report_bytes=1
    ).load()
    kept = [tight.score("dog", poses, dog.fps, None)[0] for _ in range(3)]
    assert [tight.report(k) is not None for k in kept] == [False, False, True]  # the disk quota keeps the newest only


def test_reports_saved_from_many_threads_at_once_evict_each_other_safely(tmp_path):
    """Every save evicts; four threads saving at once (or two workers) remove folders the others are sizing."""
    from concurrent.futures import ThreadPoolExecutor

    scorer = Scorer(HubStore(tmp_path), max_reports=3).load()
    dog = demo_dog(DEMO_DOG_CLIPS[0])
    poses = pose_vector(dog, to_root_centric(dog))[:60]
    with ThreadPoolExecutor(4) as pool:
        ids = list(pool.map(lambda _: scorer.score("dog", poses, dog.fps, ["jitter"])[0], range(80)))
    assert len(set(ids)) == 80 and len(list((tmp_path / "reports").iterdir())) <= 3 + 4


def test_rendering_reports_leaves_no_threads_behind(tmp_path):
    """rerun-sdk keeps a recording's threads alive for good (rerun issue #2116): reports render in a child process."""
    import re
    from pathlib import Path

    def threads() -> int:
        return int(re.search(r"Threads:\s+(\d+)", Path("/proc/self/status").read_text()).group(1))

    scorer = Scorer(HubStore(tmp_path), limits=Limits(max_frames=10_000), max_reports=16).load()
    dog = demo_dog(DEMO_DOG_CLIPS[0])
    poses = pose_vector(dog, to_root_centric(dog))
    ids = [scorer.score("dog", poses, dog.fps, None)[0] for _ in range(12)]
    scorer.report(ids[0])
    before = threads()
    assert all(scorer.report(i) for i in ids[1:]) and scorer.reports.renders == 12
    assert threads() - before < 4  # rendered in this process, it was about 4 threads more per report
