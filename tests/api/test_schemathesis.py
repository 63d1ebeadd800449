"""schemathesis over every operation of the live service's OpenAPI schema, with every check (``--checks all``: no
5xx, status codes, content types, headers and bodies as documented, schema-invalid data rejected, schema-valid data
accepted as ``schemathesis.toml`` says, unsupported methods refused, ...), 50 examples per operation.

The schemathesis command line, as a user would run it against ``motionhub serve`` (its pytest plugin does not support
the pinned pytest 9); about 15 s here.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCHEMATHESIS = str(Path(sys.executable).with_name("schemathesis"))


def test_schemathesis_checks_all_find_nothing(server, tmp_path):
    result = subprocess.run(
        [
            SCHEMATHESIS,
            "run",
            f"{server}/openapi.json",
            "--checks",
            "all",
            "--max-examples",
            "50",
            "--seed",
            "1",
            "--no-color",
        ],
        cwd=ROOT,  # reads ROOT/schemathesis.toml
        capture_output=True,
        text=True,
        timeout=600,
        env={"HOME": str(tmp_path), "PATH": str(Path(sys.executable).parent)},
    )
    out = result.stdout + result.stderr
    assert result.returncode == 0, out[-6000:]
    assert "Selected: 22/22" in out or "Tested: 22" in out, out[-2000:]
