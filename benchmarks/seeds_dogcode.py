"""Dog Code's Table 1 over training seeds: each variant's rows, mean and range, from one results.json a seed.

Each seed's store holds the four variants trained with ``motionhub models train dogcode --variant all --seed N
--home STORE`` and its suite run ``motionhub eval run dogcode-table1 --home STORE --out DIR``; this script reads the
``DIR/results.json`` files and prints, per Table 1 row, each method's mean over the seeds with its lowest and highest,
how many seeds rank Ours below each ablation, and the synchrony (precision / recall, left | right) and the checks not
met of each seed.

    python benchmarks/seeds_dogcode.py DIR_SEED0 DIR_SEED1 DIR_SEED2
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

ABLATIONS = ("NoCB", "NoR", "NoRNoCB")


def read(dirs: list[Path]) -> list[dict]:
    """Each folder's results, with its checks beside them."""
    payloads = [json.loads((d / "results.json").read_text()) for d in dirs]
    return [{**p["results"], "checks": p["checks"]} for p in payloads]


def table_over_seeds(runs: list[dict]) -> list[str]:
    rows = runs[0]["table"]
    methods = list(rows[next(iter(rows))])
    lines = ["| row | " + " | ".join(methods) + " | Ours below " + ", ".join(ABLATIONS) + " (seeds) |"]
    lines.append("|---" * (len(methods) + 2) + "|")
    for row in rows:
        cells = []
        for m in methods:
            v = np.array([r["table"][row][m] for r in runs])
            cells.append(f"{v.mean():.2f}" + (f" ({v.min():.2f}-{v.max():.2f})" if np.ptp(v) else ""))
        wins = [sum(r["table"][row]["Ours"] < r["table"][row][a] for r in runs) for a in ABLATIONS]
        lines.append(f"| {row} | " + " | ".join(cells) + " | " + " / ".join(f"{w} of {len(runs)}" for w in wins) + " |")
    return lines


def per_seed(runs: list[dict], dirs: list[Path]) -> list[str]:
    lines = []
    for d, r in zip(dirs, runs):
        sync = "; ".join(
            f"{key.removeprefix('synchrony_ours').strip('_') or 'planted'} "
            + " | ".join(f"{s['precision']:.2f} / {s['recall']:.2f}" for s in r[key].values())
            for key in ("synchrony_ours", "synchrony_ours_networks_only")
        )
        failed = [k for k, ok in r["checks"].items() if not ok]
        lines.append(f"{d}: synchrony {sync}; checks failed: {failed or 'none'}")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", type=Path, nargs="+", help="one suite output folder (results.json) a seed")
    args = ap.parse_args()
    runs = read(args.dirs)
    print("\n".join(table_over_seeds(runs) + [""] + per_seed(runs, args.dirs)))


if __name__ == "__main__":
    main()
