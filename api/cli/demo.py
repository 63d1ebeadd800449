"""``motionhub demo``: the main job for a newcomer, the whole hub on the embedded default (the local store, one
process). Each stage prints its time.

1. Builds each dataset that is missing from the hub store ($MOTIONHUB_HOME): from ../shared/data
   where present, otherwise from the procedural demo motions (and says so); validates it and
   prints how to load it with lerobot.
2. Fits the GMM-Mahalanobis scores if the store has none (a lighter fit than
   ``motionhub eval run datasets``, which makes the reported ones).
3. Trains the main checkpoint of each registered method that the store lacks, with the method's demo preset
   (``Method.demo_preset``: Dog Code and MANN their budget, lifting its ``demo`` preset, whose card says what it
   costs); on the procedural motions far fewer steps (``PROCEDURAL_STEPS``), which is all they can teach.
4. Builds the datasets that need a trained model (``video-lifted-animal``: STGNet lifting the real 2D clips).
5. Shows the motion core: reads a clip (real or procedural), converts it to BVH and positions
   CSV under --out and reads the BVH back to check the round trip.
6. Starts the service and, over HTTP: downloads a dataset and a checkpoint with the unchanged ``snapshot_download``
   (HF_ENDPOINT pointing at it, into the demo's own cache ``OUT/huggingface``: the user's ``~/.cache/huggingface`` is
   keyed by repo id, not by endpoint), scores a dog motion (its report), and sends each method's demo request (a
   human's trackers mapped to the dog, BADJA's rs_dog lifted and retargeted onto AlienGo with its AMP file written, a
   joypad script turned into an iCub walk written as BVH); prints what it wrote and the web page's URL and keeps
   serving until interrupted (``--no-serve`` stops after the checks).
"""

from __future__ import annotations

import argparse
import logging
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from api.cli.motion import summarize
from hub.constants import DATASET_REPO_IDS
from hub.datasets import dataset_kind, dataset_spec
from hub.datasets.build import build_dataset
from hub.datasets.frames import read_frames
from hub.datasets.validate import validate_dataset
from hub.demo import DEMO_DOG_CLIPS, DEMO_HUMAN_CLIPS, demo_dog, demo_human
from hub.errors import MotionhubError
from hub.formats import read_bvh, write_bvh, write_positions_csv
from hub.paths import shared_data_dir
from hub.store import HubStore

log = logging.getLogger("motionhub.demo")
PROCEDURAL_STEPS = 200  # training steps on the procedural demo motions (a handful of clips): all they can teach


@contextmanager
def stage(name: str, timings: dict[str, float]):
    """Time a stage of the demo and say so."""
    start = time.perf_counter()
    log.info("== %s", name)
    try:
        yield
    finally:
        timings[name] = time.perf_counter() - start
        log.info("== %s: %.0f s", name, timings[name])


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo", help="run the newcomer demo", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--out", type=Path, default=Path("out/demo"), help="folder for the converted files (default out/demo)"
    )
    p.add_argument("--home", type=Path, help="hub store folder (default: $MOTIONHUB_HOME or ~/.cache/motionhub)")
    p.add_argument("--host", default="127.0.0.1", help="service address (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="service port (default 8000)")
    p.add_argument("--no-serve", action="store_true", help="stop after the checks instead of serving until interrupted")
    p.add_argument(
        "--train-steps",
        type=int,
        help="training steps of each model that must be trained (default: its budget preset's)",
    )
    p.set_defaults(handler=run_demo)


def _clips() -> list[tuple[str, object]]:
    data = shared_data_dir()
    dog = None if data is None else data / "quadruped/ai4animation_mann_dog_bvh/D1_007_KAN01_001.bvh.gz"
    if dog is not None and dog.exists():
        log.info("motion core: using real data from %s", data)
        return [
            ("dog_walk_D1_007", read_bvh(dog)),
            ("human_walk_bandai", read_bvh(data / "human/bandai_namco/dataset-1/dataset-1_walk_normal_001.bvh")),
        ]
    log.info("motion core: ../shared/data not found: using the procedural demo motions (not captured motion)")
    return [(f"demo_dog_{c}", demo_dog(c)) for c in DEMO_DOG_CLIPS] + [
        (f"demo_human_{c}", demo_human(c)) for c in DEMO_HUMAN_CLIPS
    ]


def _datasets(store: HubStore, with_models: bool) -> None:
    """Build what is missing: the datasets that need no model, or (``with_models``) those that need a trained one."""
    from model_zoo.registry import dataset_kinds

    kinds = dataset_kinds()
    for name in kinds:
        needs_model = "store" in dataset_kind(name, kinds).options
        if needs_model != with_models:
            continue
        repo_id = DATASET_REPO_IDS[name]
        root = store.dataset_dir(repo_id)
        if (root / "meta" / "info.json").exists():
            log.info("%s: already in %s (rebuild with: motionhub datasets build %s)", repo_id, store.root, name)
        else:
            log.info("%s: building", repo_id)
            try:
                spec = dataset_spec(name, kinds=kinds, **({"store": store} if needs_model else {}))
            except MotionhubError as exc:  # video-lifted-animal lifts real 2D clips: there is no procedural one
                log.info("%s: not built: %s", repo_id, exc)
                continue
            root = build_dataset(spec, store, kinds=kinds)
        report = validate_dataset(root, kinds)
        log.info("%s: %s, validate %s", repo_id, root, "OK" if report.ok else "FAILED\n" + report.text())
        log.info('  load it: LeRobotDataset("%s", root="%s")', repo_id, root)


def _gmms(store: HubStore) -> None:
    from eval.scoring import GMM_METRICS
    from eval.suites.datasets import DatasetsSuiteConfig, datasets_suite

    if all((store.model_dir(f"motionhub/{repo}") / "config.json").exists() for repo in GMM_METRICS.values()):
        log.info("GMM-Mahalanobis fits: already in %s", store.root)
        return
    log.info("fitting the GMM-Mahalanobis scores (light demo fit; the reported ones: motionhub eval run datasets)")
    result = datasets_suite(store, DatasetsSuiteConfig(max_samples=10_000, max_window_samples=2_000, max_iter=40))
    for name, scores in result.results["gmm"].items():
        log.info(
            "  %s: held-out real %.2f < noisy %.2f, stiff %.2f", name, scores["real"], scores["noisy"], scores["stiff"]
        )


def _procedural(store: HubStore) -> bool:
    """Whether the store's dog-mocap was built from the procedural demo motions."""
    import json

    meta = store.dataset_dir(DATASET_REPO_IDS["dog-mocap"]) / "meta" / "motionhub.json"
    return meta.exists() and json.loads(meta.read_text()).get("from_demo", False)


def _models(store: HubStore, steps: int | None) -> None:
    """Train the main checkpoint of every registered method that the store lacks, with its demo preset."""
    from dataclasses import fields

    from api.cli.progress import TrainingProgress
    from model_zoo.registry import methods, train_into_store

    procedural = _procedural(store)
    for m in (m for m in methods() if m.demo_preset):
        repo = m.repo_id(m.variants[0])
        if (store.model_dir(repo) / "config.json").exists():
            log.info("%s: already in %s (retrain with: %s)", repo, store.root, m.train_command())
            continue
        wanted, names = steps or (PROCEDURAL_STEPS if procedural else None), {f.name for f in fields(m.config_class)}
        overrides = {"steps": wanted} if wanted and "steps" in names else {}
        if procedural and "test_clips" in names:  # the held-out clips are real ones: none of them is procedural
            overrides["test_clips"] = ()
        cfg = m.config(m.demo_preset, m.variants[0], overrides)
        preset = m.demo_preset + (f", {wanted} steps" if "steps" in overrides else "")
        log.info("%s: training the %s preset (the paper's: %s --preset paper)", repo, preset, m.train_command())
        with TrainingProgress(f"training {repo}") as progress:
            trained = train_into_store(m, store, m.variants[0], cfg, preset, progress)
        log.info("%s: trained in %.0f s -> %s", repo, trained.seconds, trained.path)


def _download(url: str, cache: Path) -> None:
    """A dataset and a checkpoint (the first method's main one) with the unchanged ``snapshot_download``, into the
    demo's own cache."""
    import os
    import subprocess
    import sys

    from model_zoo.registry import methods

    first = next(m for m in methods() if m.demo_preset)
    repos = [("motionhub/dog-mocap", "dataset"), (first.repo_id(first.variants[0]), "model")]
    script = "from huggingface_hub import snapshot_download\n" + "".join(
        f"print(snapshot_download({repo!r}, repo_type={kind!r}))\n" for repo, kind in repos
    )
    env = {**os.environ, "HF_ENDPOINT": url, "HF_HUB_DISABLE_PROGRESS_BARS": "1", "HF_HOME": str(cache.resolve())}
    env.pop("HF_HUB_OFFLINE", None)
    env.pop("HF_HUB_CACHE", None)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600)
    if done.returncode != 0:
        raise MotionhubError(f"snapshot_download from the service failed: {done.stderr[-500:]}")
    for (repo, kind), path in zip(repos, done.stdout.strip().splitlines()[-2:]):
        log.info("snapshot_download(%r, repo_type=%r) with HF_ENDPOINT=%s -> %s", repo, kind, url, path)


def _calls(url: str, store: HubStore, out: Path) -> None:
    """A dog motion scored (its report in the viewer), and each method's demo request; what they wrote."""
    import json

    import httpx

    from api.pages.viewer import viewer_url
    from model_zoo.registry import methods

    frames = read_frames(store.dataset_dir("motionhub/dog-mocap"))
    poses = frames["observation.state"][frames["episode_index"] == 0][:120]
    reply = httpx.post(f"{url}/v1/eval/score", json={"motion": {"fps": 60, "poses": poses.tolist()}}, timeout=60).json()
    log.info(
        "POST %s/v1/eval/score (120 dog poses) -> %s",
        url,
        json.dumps({k: round(v.get("mean", v.get("value", 0.0)), 3) for k, v in reply["scores"].items()}),
    )
    log.info("  its report: %s%s", url, viewer_url(f"{url}/rrd/reports/{reply['report_id']}.rrd"))
    for service in (m.service() for m in methods() if m.service):
        call = service.demo(store) if service.demo else None
        if call is None:
            continue
        reply = httpx.post(f"{url}{call.path}", json=call.body, timeout=300)
        body = reply.json() if reply.headers.get("content-type", "").startswith("application/json") else {}
        log.info("POST %s%s (%s) -> %s", url, call.path, call.about, call.describe(reply.status_code, body))
        if call.write is not None and reply.status_code == 200:
            out.mkdir(parents=True, exist_ok=True)
            log.info("  wrote %s", ", ".join(str(p) for p in call.write(body, out)))


def _serve(store: HubStore, args: argparse.Namespace, timings: dict[str, float]) -> None:
    import threading

    import uvicorn

    from api.main import create_app
    from api.readiness import wait_until_ready
    from api.server import uvicorn_options
    from api.settings import Settings

    settings = Settings(home=store.root)
    server = uvicorn.Server(
        uvicorn.Config(create_app(settings), host=args.host, port=args.port, **uvicorn_options(settings))
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    url = f"http://{args.host}:{args.port}"
    with stage("the service, over HTTP", timings):
        if not wait_until_ready(url, timeout_s=60):
            raise MotionhubError(f"the service did not start on {url}; is the port taken? try --port")
        _download(url, args.out / "huggingface")
        _calls(url, store, args.out)
    log.info("stage times: %s", ", ".join(f"{k} {v:.0f} s" for k, v in timings.items()))
    log.info("total: %.1f min", sum(timings.values()) / 60)
    log.info("the hub's web page: %s/  (catalogue, episodes and reports in the viewer, try it: %s/try)", url, url)
    log.info("the API: %s/docs; use it: HF_ENDPOINT=%s python -c \"from lerobot.datasets.lerobot_dataset import "
             "LeRobotDataset; LeRobotDataset('motionhub/dog-mocap')\"", url, url)  # fmt: skip
    if not args.no_serve:
        log.info("serving until interrupted (Ctrl-C)")
        try:
            while thread.is_alive():
                thread.join(timeout=1.0)
        except KeyboardInterrupt:
            pass
    server.should_exit = True
    thread.join(timeout=10)


def _motion_core(out: Path) -> None:
    for name, motion in _clips():
        s = summarize(motion)
        log.info(
            "%s: %d frames at %s fps, %d joints + %d end sites, %s",
            name,
            s["frames"],
            s["fps"],
            s["joints"],
            s["end_sites"],
            s["units"],
        )
        bvh, csv = out / f"{name}.bvh", out / f"{name}.positions.csv"
        write_bvh(motion, bvh)
        write_positions_csv(motion, csv)
        err = np.abs(read_bvh(bvh, units="cm").positions() - motion.positions()).max()
        log.info("  wrote %s and %s; BVH round trip max error %.2e m", bvh, csv, err)


def run_demo(args: argparse.Namespace) -> int:
    store, timings = HubStore(args.home), {}
    with stage("datasets", timings):
        _datasets(store, with_models=False)
    with stage("GMM scores", timings):
        _gmms(store)
    with stage("training", timings):
        _models(store, args.train_steps)
    with stage("datasets from the trained models", timings):
        _datasets(store, with_models=True)
    with stage("motion core", timings):
        _motion_core(args.out)
    log.info("datasets in %s: %s", store.root, ", ".join(store.list_datasets()))
    _serve(store, args, timings)
    return 0
