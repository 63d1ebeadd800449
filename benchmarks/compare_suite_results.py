"""Compare the ``results.json`` of suite runs before and after a change: equal but for the wall-clock fields.

    for s in datasets dogcode-table1 mann generate lifting robot-retarget; do
        motionhub eval run $s --out before/$s; done            # at the old commit
    ...                                                        # the same at the new one, into after/
    python benchmarks/compare_suite_results.py before after

Prints, per suite found in both folders, EQUAL or the paths of the figures that differ (NaN equals NaN); exits 1 when
any figure differs. Ignored: ``command`` (it names the output folder) and the fields that time the run
(``evaluated_at``, ``frames_per_s``, ``date``).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

IGNORED = {"command", "evaluated_at", "frames_per_s", "date"}


def differences(a, b, path: str = "") -> list[str]:
    """Where ``a`` and ``b`` (parsed JSON) differ, as ``/key[index]`` paths with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for key in sorted((set(a) | set(b)) - IGNORED):
            if key not in a or key not in b:
                out.append(f"{path}/{key}: only {'after' if key not in a else 'before'}")
            else:
                out += differences(a[key], b[key], f"{path}/{key}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items vs {len(b)}"]
        return [d for k, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{k}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    return [] if a == b else [f"{path}: {a!r} vs {b!r}"]


def main(before: Path, after: Path) -> int:
    failed = False
    for suite in sorted(p.parent.name for p in before.glob("*/results.json")):
        if not (after / suite / "results.json").exists():
            print(f"{suite}: not in {after}")
            continue
        found = differences(*(json.loads((d / suite / "results.json").read_text()) for d in (before, after)))
        print(f"{suite}: {'EQUAL' if not found else f'{len(found)} differences'}")
        for line in found[:20]:
            print("   ", line)
        failed |= bool(found)
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(Path(sys.argv[1]), Path(sys.argv[2])))
