"""The mutation probe: break one line of the science at a time, run the tests that should notice, say whether they did.

    python benchmarks/mutation_probe.py          # every mutation (about 5 minutes on 2 cores)
    python benchmarks/mutation_probe.py 1 5 15   # some of them, by number

Each mutation is (what, file, the exact text, what it becomes, the tests); the file is restored after its run,
whatever happens: run it alone, not beside another test run on the same tree. A mutation NOT CAUGHT is a gap in the tests; a mutation whose text is no longer in its file fails
the probe (update it with the code). Exit status 1 when any is not caught.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parent.parent
MUTATIONS = [
    (
        "AlienGo FL/FR chains swapped",
        "hub/robots/quadruped_retarget.py",
        """            ("LeftArm", "LeftForeArm", "LeftHand", "LeftHand_end"),
            ("RightArm", "RightForeArm", "RightHand", "RightHand_end"),""",
        """            ("RightArm", "RightForeArm", "RightHand", "RightHand_end"),
            ("LeftArm", "LeftForeArm", "LeftHand", "LeftHand_end"),""",
        "tests/hub/test_quadruped.py::test_each_robot_leg_follows_the_same_paw_of_the_skeleton",
    ),
    (
        "MANN one-hot gating (torch)",
        "model_zoo/mann/modeling.py",
        "omega = torch.softmax(self.gating(x), dim=-1)",
        'omega = torch.nn.functional.one_hot(self.gating(x).argmax(-1), self.config["experts"]).float()',
        "tests/model_zoo/test_mann.py::test_the_gating_softmax_blends_every_expert_in_torch_and_numpy",
    ),
    (
        "MANN one-hot gating (numpy)",
        "model_zoo/mann/inference.py",
        "        omega = np.exp(g - g.max())\n        omega /= omega.sum()",
        "        omega = (g == g.max()).astype(np.float32)",
        "tests/model_zoo/test_mann.py::test_the_gating_softmax_blends_every_expert_in_torch_and_numpy",
    ),
    (
        "MANN local y axis pointing right",
        "model_zoo/mann/features.py",
        "left = np.stack([-facing[:, 1], facing[:, 0]], axis=-1)",
        "left = np.stack([facing[:, 1], -facing[:, 0]], axis=-1)",
        "tests/model_zoo/test_mann.py::test_a_sideways_walk_to_the_left_is_positive_local_y",
    ),
    (
        "ZMP distance always 0",
        "model_zoo/mann/postural.py",
        "    if (np.cross(edges, rel) >= 0).all():\n        return 0.0",
        "    return 0.0",
        "tests/model_zoo/test_generate.py::test_the_support_polygon_and_the_zmp_distance_outside_it tests/model_zoo/test_generate.py::test_zmp_check_of_a_still_and_an_accelerating_com",
    ),
    (
        "tracking: eq. 10 direction cost removed",
        "model_zoo/lifting/tracking.py",
        "        cost += cfg.direction_weight * np.where(has_direction, 1.0 - cos, 0.0)",
        "        pass",
        "tests/model_zoo/test_lifting.py::test_eq10_direction_cost_prefers_the_observation_along_the_tracks_motion",
    ),
    (
        "tracking: cycle-consistency check removed",
        "model_zoo/lifting/tracking.py",
        "            perm = _consistent_cycles(perm, fits)",
        "            pass",
        "tests/model_zoo/test_lifting.py::test_a_swap_whose_tracks_do_not_fit_their_new_detections_is_undone",
    ),
    (
        "tracking: reacquire removed",
        "model_zoo/lifting/tracking.py",
        "        lost = refused >= cfg.reacquire",
        "        lost = np.zeros_like(refused, dtype=bool)",
        "tests/model_zoo/test_lifting.py::test_a_track_restarts_where_the_detector_insists",
    ),
    (
        "tracking: position_only keeps the direction term",
        "model_zoo/lifting/tracking.py",
        "    return replace(config, direction_weight=0.0)",
        "    return config",
        "tests/model_zoo/test_lifting.py::test_position_only_is_the_same_tracker_without_the_direction_term",
    ),
    (
        "fill_missing: no interpolation in time",
        "model_zoo/lifting/inference.py",
        "            xy[:, j, a] = np.interp(t, t[ok], xy[ok, j, a])",
        "            xy[:, j, a] = np.where(ok, xy[:, j, a], xy[ok, j, a][0])",
        "tests/model_zoo/test_lifting.py::test_fill_missing_interpolates_in_time_then_copies_along_the_skeleton",
    ),
    (
        "fill_missing: unseen joint not copied from the skeleton",
        "model_zoo/lifting/inference.py",
        "            xy[:, j] = xy[:, np.nonzero(adjacency[j] * filled)[0][0]]",
        "            xy[:, j] = np.nanmean(xy[:, filled], axis=1)",
        "tests/model_zoo/test_lifting.py::test_fill_missing_interpolates_in_time_then_copies_along_the_skeleton",
    ),
    (
        "VideoPose3D without its residual",
        "model_zoo/lifting/modeling.py",
        "            h = res + h",
        "            h = h if self.pointwise is not None else res + h",
        "tests/model_zoo/test_lifting.py::test_videopose3d_blocks_are_residual",
    ),
    (
        "ground fit: ground height not taken off",
        "model_zoo/lifting/inference.py",
        "    world[..., 2] -= ground",
        "    pass",
        "tests/model_zoo/test_lifting.py::test_the_ground_fit_puts_a_dog_seen_from_a_pitched_camera_back_on_the_ground",
    ),
    (
        "ground fit: the normal's sign not chosen",
        "model_zoo/lifting/inference.py",
        "        up = n if n @ up > 0 else -n",
        "        up = -n if n @ up > 0 else n",
        "tests/model_zoo/test_lifting.py::test_the_ground_fit_puts_a_dog_seen_from_a_pitched_camera_back_on_the_ground",
    ),
    (
        "/v1/lift keypoints shape check removed",
        "model_zoo/lifting/service.py",
        "        if values.ndim != 3 or values.shape[1:] != (16, 3) or len(values) < MIN_FRAMES:",
        "        if False:",
        "tests/api/test_lift.py::test_bad_lift_requests_are_422_with_the_field",
    ),
    (
        "lifting progress as increments (the old over-count)",
        "model_zoo/lifting/training.py",
        "            progress(step, cfg.steps, value)",
        "            progress(1, cfg.steps, value)",
        "tests/model_zoo/test_registry.py::test_every_method_trains_into_the_store_with_one_progress_count",
    ),
    (
        "MANN progress per batch as increments",
        "model_zoo/mann/training.py",
        "                progress(epoch * batches + b + 1, cfg.epochs * batches, losses[-1])",
        "                progress(1, cfg.epochs * batches, losses[-1])",
        "tests/model_zoo/test_registry.py::test_every_method_trains_into_the_store_with_one_progress_count",
    ),
    (
        "an uploaded BVH's hierarchy unbounded",
        "hub/formats/bvh.py",
        "            return read_bvh(f.name, max_joints=max_joints)",
        "            return read_bvh(f.name)",
        "tests/api/test_hostile.py::test_answers_and_bodies_are_bounded_before_the_work",
    ),
    (
        "batch lift: every input lifted again on a rerun",
        "hub/batch.py",
        "        return self.out.is_file() and self.out.stat().st_mtime_ns >= self.source.stat().st_mtime_ns",
        "        return False",
        "tests/model_zoo/test_lifting.py::test_lift_a_folder_one_output_each_resumable_and_a_bad_file_reported",
    ),
    (
        "batch lift: a changed input not lifted again",
        "hub/batch.py",
        "        return self.out.is_file() and self.out.stat().st_mtime_ns >= self.source.stat().st_mtime_ns",
        "        return self.out.is_file()",
        "tests/model_zoo/test_lifting.py::test_lift_a_folder_one_output_each_resumable_and_a_bad_file_reported",
    ),
    (
        "Ray map: every result filed as the first item's (order lost)",
        "hub/distributed.py",
        "            pending[to.call.remote(items[k])] = (k, to)",
        "            pending[to.call.remote(items[k])] = (0, to)",
        "tests/api/test_ray.py::test_an_icub_build_on_ray_is_the_serial_build_byte_for_byte",
    ),
    (
        "batch lift: torch's thread count left to the worker (Ray and in-process bytes differ)",
        "model_zoo/lifting/batch.py",
        "    torch.set_num_threads(1)",
        "    torch.set_num_threads(before)",
        "tests/model_zoo/test_lifting.py::test_lift_a_folder_on_ray_writes_what_the_serial_run_writes",
    ),
    (
        "shutdown: work still queued at SIGTERM left to uvicorn's 500",
        "api/main.py",
        "    app.add_middleware(AnswerAtShutdown)",
        "    pass",
        "tests/api/test_hostile.py::test_sigterm_with_work_queued_exits_within_its_grace_and_answers_the_rest_503",
    ),
    (
        "lifting --resume without the optimiser's state (Adam restarts)",
        "model_zoo/lifting/training.py",
        '    opt.load_state_dict(state["optimiser"])',
        "    pass",
        "tests/model_zoo/test_lifting.py::test_a_stopped_run_resumes_to_the_weights_of_a_run_never_stopped",
    ),
    (
        "web page: a card's raw HTML passed through",
        "api/pages/html.py",
        '    rendered = MarkdownIt("commonmark", {"html": False}).enable("table").render(text)',
        '    rendered = MarkdownIt("commonmark", {"html": True}).enable("table").render(text)',
        "tests/api/test_pages.py::test_what_a_card_holds_is_shown_as_text",
    ),
    (
        "web viewer copy keeps its Google Fonts links (not offline)",
        "api/pages/viewer.py",
        '    text = EXTERNAL_LINK.sub("", index.decode())',
        "    text = index.decode()",
        "tests/api/test_pages.py::test_no_page_links_outside_the_service",
    ),
    (
        "scoring reports' use order from the kernel's coarse clock (the old flaky order)",
        "eval/scoring.py",
        "        os.utime(folder, ns=(now, now))",
        "        os.utime(folder)",
        "tests/eval/test_scoring.py::test_reports_are_rendered_once_shared_and_evicted",
    ),
    (
        "a method's repo named in api/",
        "api/cli/demo.py",
        'log = logging.getLogger("motionhub.demo")',
        'log = logging.getLogger("motionhub.demo")\nDEFAULT = "motionhub/dogcode"',
        "tests/test_layering.py::test_api_code_names_no_method",
    ),
]


def probe(k: int, what: str, path: str, old: str, new: str, tests: str) -> bool:
    """Whether the tests fail with mutation ``k`` applied."""
    file = REPO / path
    text = file.read_text()
    if text.count(old) != 1:
        raise SystemExit(f"M{k} ({what}): its text is in {path} {text.count(old)} times, not once; update the probe")
    file.write_text(text.replace(old, new))
    try:
        run = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests.split()],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=1200,
        )
    finally:
        file.write_text(text)
    last = next((line for line in reversed(run.stdout.splitlines()) if line.strip()), run.stderr[-200:])
    print(f"M{k} {what}: {'CAUGHT' if run.returncode else 'NOT CAUGHT'} by {tests} ({last})", flush=True)
    return run.returncode != 0


def main(chosen: list[str]) -> int:
    caught = [probe(k, *m) for k, m in enumerate(MUTATIONS, 1) if not chosen or str(k) in chosen]
    print(f"{sum(caught)} of {len(caught)} mutations caught")
    return 0 if all(caught) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
