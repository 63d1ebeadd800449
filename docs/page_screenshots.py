"""The README's pictures of the hub's web page, taken by the headless Chromium the browser tests use.

    python docs/page_screenshots.py [--home STORE] [--out docs/img]

Starts ``motionhub serve`` on the store (default ``$MOTIONHUB_HOME``) on a free loopback port and writes
``page_catalogue.png``, ``page_dataset.png``, ``page_model.png``, ``page_reports.png``, ``page_try.png`` and
``page_viewer.png`` (the first icub-retargets episode in Rerun's web viewer, served by the service). Needs Debian's
``chromium`` and the ``playwright`` package (the test extra).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from api.readiness import serving  # noqa: E402
from hub.store import HubStore  # noqa: E402

FLAGS = ["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
PAGES = {
    "page_catalogue.png": "/",
    "page_dataset.png": "/datasets/motionhub/dog-mocap",
    "page_model.png": "/models/motionhub/lifting-stgnet",
    "page_reports.png": "/reports",
    "page_try.png": "/try",
}


def main() -> None:
    from playwright.sync_api import sync_playwright

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--home", type=Path, help="hub store (default $MOTIONHUB_HOME)")
    parser.add_argument("--out", type=Path, default=Path("docs/img"))
    args = parser.parse_args()
    chromium = shutil.which("chromium")
    if chromium is None:
        sys.exit("no chromium on PATH: apt-get install chromium")
    with serving(HubStore(args.home).root) as url:
        args.out.mkdir(parents=True, exist_ok=True)
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=FLAGS)
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            for name, path in PAGES.items():
                page.goto(f"{url}{path}")
                page.screenshot(path=str(args.out / name))
                print(f"wrote {args.out / name}")
            page.goto(f"{url}/datasets/motionhub/icub-retargets")
            page.click("text=view >> nth=0")
            page.wait_for_selector("canvas", timeout=120_000)
            page.wait_for_timeout(8000)  # the recording decoded and the first frames drawn
            page.screenshot(path=str(args.out / "page_viewer.png"))
            print(f"wrote {args.out / 'page_viewer.png'}")
            browser.close()


if __name__ == "__main__":
    main()
