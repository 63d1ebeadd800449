"""Opening an episode in the web viewer: the first time (the recording made) and after (cached), over HTTP and in
headless Chromium.

    python benchmarks/bench_pages.py [--home STORE] [--dataset motionhub/icub-retargets] [--repeats 5]

Starts ``motionhub serve`` on the store, clears the store's cached recordings of the dataset's episode 0, then:
- HTTP: ``GET /rrd/datasets/.../0.rrd`` the first time (made by ``datasets view``'s recorder) and ``--repeats`` times
  after (from the cache), median;
- Chromium (Debian's, through Playwright, WebGL through SwiftShader: no GPU here): the viewer opened on a second
  episode, from the navigation to the recording's answer (the viewer loaded, started and asked for it) and to the
  recording read whole (the viewer reads it as it decodes it), the first time and ``--repeats`` times after, median.
  The viewer's own files are in the browser's cache after the first load, as for a user.
Goal (issue 40): <= 2 s after the first time.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import time
from pathlib import Path
from urllib.parse import quote

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import httpx  # noqa: E402

from api.readiness import serving  # noqa: E402
from hub.store import HubStore  # noqa: E402

FLAGS = ["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


def _timed_get(url: str) -> float:
    start = time.perf_counter()
    reply = httpx.get(url, timeout=600)
    reply.raise_for_status()
    return time.perf_counter() - start


def _timed_view(page, viewer: str, rrd_path: str) -> tuple[float, float]:
    """(s until the viewer asked for the recording and got its answer's head, s until it had read all of it)."""
    start = time.perf_counter()
    with page.expect_response(lambda r: rrd_path in r.url, timeout=600_000) as response:
        page.goto(viewer)
    asked = time.perf_counter() - start
    response.value.finished()  # the viewer reads the recording as it decodes it
    return asked, time.perf_counter() - start


def main() -> None:
    from playwright.sync_api import sync_playwright

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--home", type=Path)
    parser.add_argument("--dataset", default="motionhub/icub-retargets")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    store = HubStore(args.home)
    shutil.rmtree(store.root / "cache" / "views" / args.dataset, ignore_errors=True)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"command: python {' '.join(sys.argv)}")
    with serving(store.root) as url:
        rrd = f"{url}/rrd/datasets/{args.dataset}/0.rrd"
        first = _timed_get(rrd)
        again = statistics.median(_timed_get(rrd) for _ in range(args.repeats))
        print(f"HTTP GET {args.dataset} episode 0's recording: first {first:.2f} s, then median {again * 1000:.0f} ms")
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=FLAGS)
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            path = f"/rrd/datasets/{args.dataset}/1.rrd"
            viewer = f"{url}/viewer/?url={quote(url + path, safe='')}"
            first = _timed_view(page, viewer, path)
            again = [_timed_view(page, viewer, path) for _ in range(args.repeats)]
            browser.close()
    asked, read = (statistics.median(t[k] for t in again) for k in (0, 1))
    print(
        f"Chromium, the viewer opened on episode 1: the recording asked for and answered after {first[0]:.2f} s the "
        f"first time, median {asked:.2f} s after; read whole (decoded by the viewer) after {first[1]:.2f} s, median "
        f"{read:.2f} s after"
    )
    print(f"goal <= 2 s after the first time (the recording answered): {'met' if asked <= 2 else 'NOT met'}")


if __name__ == "__main__":
    main()
