"""``motionhub serve``: run the service with uvicorn.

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
    p.set_defaults(handler=run_serve)


def run_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from api.main import create_app
    from api.settings import Settings

    settings = Settings(home=args.home, max_body_bytes=int(args.max_body_mb * 1024 * 1024))
    # No permessage-deflate on WS /v1/map/stream: compressing each ~1 KB pose reply cost the worker 70 us of the ~0.5 ms a
    # frame takes it (benchmarks/README.md), for a live stream whose client is on the local network.
    options = {"host": args.host, "port": args.port, "log_level": "warning", "ws_per_message_deflate": False}
    if args.workers > 1:  # workers import the app themselves: hand them the settings through the environment
        import os

        if args.home:
            os.environ["MOTIONHUB_HOME"] = str(args.home)
        os.environ["MOTIONHUB_MAX_BODY_BYTES"] = str(settings.max_body_bytes)
        uvicorn.run("api.main:create_app_from_env", factory=True, workers=args.workers, **options)
    else:
        uvicorn.run(create_app(settings), **options)
    return 0
