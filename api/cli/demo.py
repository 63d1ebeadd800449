"""``motionhub demo``: the main job for a newcomer.

1. Builds each dataset that is missing from the hub store ($MOTIONHUB_HOME): from ../shared/data
   where present, otherwise from the procedural demo motions (and says so); validates it and
   prints its summary and how to load it with lerobot.
2. Fits the GMM-Mahalanobis scores if the store has none (a lighter fit than
   ``motionhub eval run datasets``, which makes the reported ones).
3. Trains the main checkpoint of each registered method the demo uses that the store lacks (Dog Code:
   ``motionhub/dogcode``, the CPU budget preset, a few minutes).
4. Shows the motion core: reads a clip (real or procedural), converts it to BVH and positions
   CSV under --out and reads the BVH back to check the round trip.
5. Starts the service, downloads a dataset from it with the unchanged ``snapshot_download``
   (HF_ENDPOINT pointing at it), scores a dog motion and maps a human's trackers to the dog over
   HTTP, prints the URLs and keeps serving until interrupted (``--no-serve`` stops after the checks).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from api.cli.motion import summarize
from hub.constants import DATASET_REPO_IDS
from hub.datasets import DATASETS, dataset_spec
from hub.datasets.build import build_dataset
from hub.datasets.frames import read_frames
from hub.datasets.validate import validate_dataset
from hub.demo import DEMO_DOG_CLIPS, DEMO_HUMAN_CLIPS, demo_dog, demo_human
from hub.errors import MotionhubError
from hub.formats import read_bvh, write_bvh, write_positions_csv
from hub.paths import shared_data_dir
from hub.store import HubStore

log = logging.getLogger("motionhub.demo")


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


def _datasets(store: HubStore) -> None:
    for name in DATASETS:
        repo_id = DATASET_REPO_IDS[name]
        root = store.dataset_dir(repo_id)
        if (root / "meta" / "info.json").exists():
            log.info("%s: already in %s (rebuild with: motionhub datasets build %s)", repo_id, store.root, name)
        else:
            log.info("%s: building (about a minute from the real data)", repo_id)
            root = build_dataset(dataset_spec(name), store)
        report = validate_dataset(root)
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


def _models(store: HubStore, steps: int | None) -> None:
    """Train the main checkpoint of every registered method the demo uses that the store lacks, with its budget preset."""
    from api.cli.progress import TrainingProgress
    from model_zoo.registry import methods, train_into_store

    for m in (m for m in methods() if m.demo):
        repo = m.repo_id(m.variants[0])
        if (store.model_dir(repo) / "config.json").exists():
            log.info("%s: already in %s (retrain with: %s)", repo, store.root, m.train_command())
            continue
        cfg = m.config(m.presets[0], m.variants[0], {} if steps is None else {"steps": steps})
        log.info("%s: training the %s preset (the paper's: %s --preset paper)", repo, m.presets[0], m.train_command())
        preset = m.presets[0] if steps is None else f"{m.presets[0]}, {steps} steps"
        with TrainingProgress(f"training {repo}") as progress:
            trained = train_into_store(m, store, m.variants[0], cfg, preset, progress)
        log.info("%s: trained in %.0f s -> %s", repo, trained.seconds, trained.path)


def _serve(store: HubStore, host: str, port: int, keep: bool) -> None:
    import json
    import os
    import subprocess
    import sys
    import threading

    import httpx
    import uvicorn

    from api.main import create_app
    from api.readiness import wait_until_ready
    from api.server import uvicorn_options
    from api.settings import Settings
    from model_zoo.registry import methods

    settings = Settings(home=store.root)
    server = uvicorn.Server(uvicorn.Config(create_app(settings), host=host, port=port, **uvicorn_options(settings)))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    url = f"http://{host}:{port}"
    if not wait_until_ready(url, timeout_s=30):
        raise MotionhubError(f"the service did not start on {url}; is the port taken? try --port")
    script = "from huggingface_hub import snapshot_download; print(snapshot_download('motionhub/dog-mocap', repo_type='dataset'))"
    env = {**os.environ, "HF_ENDPOINT": url, "HF_HUB_DISABLE_PROGRESS_BARS": "1"}
    env.pop("HF_HUB_OFFLINE", None)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600)
    if done.returncode != 0:
        raise MotionhubError(f"snapshot_download from the service failed: {done.stderr[-500:]}")
    log.info(
        "snapshot_download('motionhub/dog-mocap', repo_type='dataset') with HF_ENDPOINT=%s -> %s",
        url,
        done.stdout.strip().splitlines()[-1],
    )
    frames = read_frames(store.dataset_dir("motionhub/dog-mocap"))
    poses = frames["observation.state"][frames["episode_index"] == 0][:120]
    reply = httpx.post(f"{url}/v1/eval/score", json={"motion": {"fps": 60, "poses": poses.tolist()}}, timeout=60).json()
    log.info(
        "POST %s/v1/eval/score (120 dog poses) -> %s",
        url,
        json.dumps({k: round(v.get("mean", v.get("value", 0.0)), 3) for k, v in reply["scores"].items()}),
    )
    log.info(
        "service: %s/docs (OpenAPI), %s/v1/datasets, %s/v1/reports/%s (Rerun report of that call)",
        url,
        url,
        url,
        reply["report_id"],
    )
    for service in (m.service() for m in methods() if m.service):
        call = service.demo(store) if service.demo else None
        if call is not None:
            reply = httpx.post(f"{url}{call.path}", json=call.body, timeout=120)
            body = reply.json() if reply.headers.get("content-type", "").startswith("application/json") else {}
            log.info("POST %s%s (%s) -> %s", url, call.path, call.about, call.describe(reply.status_code, body))
    log.info(
        "use it: HF_ENDPOINT=%s python -c \"from lerobot.datasets.lerobot_dataset import LeRobotDataset; LeRobotDataset('motionhub/dog-mocap')\"",
        url,
    )
    if keep:
        log.info("serving until interrupted (Ctrl-C)")
        try:
            while thread.is_alive():
                thread.join(timeout=1.0)
        except KeyboardInterrupt:
            pass
    server.should_exit = True
    thread.join(timeout=10)


def run_demo(args: argparse.Namespace) -> int:
    store = HubStore(args.home)
    _datasets(store)
    _gmms(store)
    _models(store, args.train_steps)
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
        bvh, csv = args.out / f"{name}.bvh", args.out / f"{name}.positions.csv"
        write_bvh(motion, bvh)
        write_positions_csv(motion, csv)
        err = np.abs(read_bvh(bvh, units="cm").positions() - motion.positions()).max()
        log.info("  wrote %s and %s; BVH round trip max error %.2e m", bvh, csv, err)
    log.info("datasets in %s: %s", store.root, ", ".join(store.list_datasets()))
    _serve(store, args.host, args.port, keep=not args.no_serve)
    return 0
