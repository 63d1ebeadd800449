"""``motionhub serve``: run the service with uvicorn.

The limits of a request and what each error looks like: README, "Limits"; the settings: ``api.settings.Settings``.

Examples:
    motionhub serve
    motionhub serve --host 127.0.0.1 --port 8000 --home ~/.cache/motionhub
    HF_ENDPOINT=http://127.0.0.1:8000 python -c "from huggingface_hub import snapshot_download; snapshot_download('motionhub/dog-mocap', repo_type='dataset')"
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "serve",
        help="run the HTTP service (HF-compatible downloads, catalogue, scoring)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.add_argument("--home", type=Path, help="hub store folder (default: $MOTIONHUB_HOME or ~/.cache/motionhub)")
    p.add_argument("--max-body-mb", type=float, default=32.0, help="request body limit in MiB (413 above; default 32)")
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="worker processes (default 1; 2 on a 2-core machine doubles scoring throughput)",
    )
    p.add_argument(
        "--work-threads",
        type=int,
        default=1,
        help="CPU-heavy steps at once per worker (default 1: for more CPU, more --workers; 503 when busy)",
    )
    p.add_argument(
        "--work-queue", type=int, default=64, help="requests that may wait for a work thread (default 64; 503 above)"
    )
    p.add_argument(
        "--max-connections", type=int, default=512, help="open connections per worker (default 512; 503 above)"
    )
    p.add_argument(
        "--request-timeout",
        type=float,
        default=30.0,
        help="seconds a request's headers and body may take to arrive (default 30; the connection is closed after)",
    )
    p.add_argument(
        "--live-idle", type=float, default=60.0, help="seconds a silent live session stays open (default 60)"
    )
    p.set_defaults(handler=run_serve)


def run_serve(args: argparse.Namespace) -> int:
    from api.server import serve
    from api.settings import Settings

    settings = Settings(
        home=args.home,
        max_body_bytes=int(args.max_body_mb * 1024 * 1024),
        work_threads=args.work_threads,
        work_queue=args.work_queue,
        live_idle_s=args.live_idle,
        max_connections=args.max_connections,
        request_timeout_s=args.request_timeout,
    )
    serve(settings, args.host, args.port, args.workers)
    return 0
