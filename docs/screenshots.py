"""Render the reports and dataset views to PNG with the headless Rerun viewer: ``make screenshots``.

Each recording is opened by the Rerun viewer of the installed rerun-sdk (``rerun FILE --new
--screenshot-to PNG``) on a virtual screen (Xvfb) with Mesa's software Vulkan driver (lavapipe;
Debian's ``xvfb`` and ``mesa-vulkan-drivers``), exactly as a user's viewer opens it: the default
blueprint, no click. The PNGs go to ``docs/img/``, 1200 px wide, 256 colours. Which recordings: the dataset views
(``motionhub datasets view``, episode 0 of each built dataset) and the reports of the suites whose
``report.rrd`` is found under ``--reports`` (``motionhub eval run SUITE`` writes the store's ``eval/SUITE``).

Not part of ``make test``: it needs the built datasets of ``$MOTIONHUB_HOME`` and the two Debian packages.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from hub.constants import DATASET_REPO_IDS
from hub.datasets.view import record_episode
from hub.rerun_views import layout_problems
from hub.store import HubStore

LAVAPIPE = Path("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")
WINDOW = "1600x1000"
WIDTH = 1200
VIEWS = {"dog-mocap": 0, "human-vr-tracks": 0, "icub-retargets": 0}
SUITES = ("datasets", "dogcode-table1", "mann", "lifting")


def screenshot(rrd: Path, png: Path) -> Path:
    """``rrd`` as the viewer shows it on opening, to ``png`` (``WIDTH`` px wide)."""
    if not shutil.which("xvfb-run") or not LAVAPIPE.exists():
        sys.exit("needs Debian's xvfb and mesa-vulkan-drivers: apt-get install xvfb mesa-vulkan-drivers")
    viewer = Path(sys.executable).parent / "rerun"
    with tempfile.TemporaryDirectory() as tmp:
        raw = Path(tmp) / "raw.png"
        env = {**os.environ, "VK_ICD_FILENAMES": str(LAVAPIPE), "RUST_LOG": "error"}
        # a screen twice the window: the pointer starts at the screen's centre, outside the window (no hover tooltip)
        command = ["xvfb-run", "-a", "-s", "-screen 0 3200x2000x24", str(viewer), str(rrd), "--new"]
        command += ["--screenshot-to", str(raw), "--window-size", WINDOW]
        # the viewer of rerun-sdk 0.33 panics on quitting after the screenshot: the PNG is what counts
        subprocess.run(command, env=env, capture_output=True, timeout=300)
        if not raw.exists():
            sys.exit(f"the viewer wrote no screenshot of {rrd}")
        from PIL import Image

        image = Image.open(raw).convert("RGB")
        image = image.resize((WIDTH, round(image.height * WIDTH / image.width)), Image.LANCZOS)
        image.quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(png, optimize=True)  # small enough for git
    return png


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--reports", type=Path, default=HubStore().root / "eval", help="where `motionhub eval run SUITE` wrote"
    )
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "img")
    parser.add_argument("--only", nargs="*", help="names of the pictures to make (default: all)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    store = HubStore()
    with tempfile.TemporaryDirectory() as tmp:
        recordings = {}
        for name, episode in VIEWS.items():
            root = store.dataset_dir(DATASET_REPO_IDS[name])
            if (root / "meta/info.json").exists() and (not args.only or f"view-{name}" in args.only):
                recordings[f"view-{name}"] = record_episode(root, episode, Path(tmp) / f"{name}.rrd")
        for suite in SUITES:
            rrd = args.reports / suite / "report.rrd"
            if rrd.exists() and (not args.only or f"report-{suite}" in args.only):
                recordings[f"report-{suite}"] = rrd
        for name, rrd in recordings.items():
            for problem in layout_problems(rrd):
                print(f"{name}: {problem}", file=sys.stderr)
            print(screenshot(rrd, args.out / f"{name}.png"))


if __name__ == "__main__":
    main()
