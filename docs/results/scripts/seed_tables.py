#!/usr/bin/env python3
"""Table I over training seeds: each seed's `rl` row, the median and the spread, from the
reports `vw eval` wrote (`report.json`, and `summary.json` of a `--terrain` run).

Usage: python3 docs/results/scripts/seed_tables.py EVAL_DIR [EVAL_DIR ...]
where each EVAL_DIR holds `table25/`, `heldout100/` and `real/` of one seed
(docs/results/end_to_end.md). Standard library only.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
from pathlib import Path


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The 95 % Wilson score interval of k successes in n trials."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (c - h, c + h)


def successes(report: Path) -> list[int]:
    r = json.loads(report.read_text())
    return [s["results"]["rl"]["successes"] for s in r["stages"]]


def real(summary: Path) -> dict[str, int]:
    rows = json.loads(summary.read_text())
    return {r["terrain"]["name"]: sum(k for _, k in r["successes"]["rl"]) for r in rows}


def table(name: str, per_seed: list[list[int]], trials: int, interval: bool) -> str:
    lines = [f"{name}:", "", "| seed | stage 1 | stage 2 | stage 3 | stage 4 |", "|---|---|---|---|---|"]
    for i, row in enumerate(per_seed):
        lines.append(f"| {i + 1} | " + " | ".join(f"{k}/{trials}" for k in row) + " |")
    cols = list(zip(*per_seed))
    lines.append("| median | " + " | ".join(f"{statistics.median(c):g}" for c in cols) + " |")
    lines.append("| range | " + " | ".join(f"{min(c)}-{max(c)}" for c in cols) + " |")
    if interval:
        for i, row in enumerate(per_seed):
            cells = []
            for k in row:
                lo, hi = wilson(k, trials)
                cells.append(f"{100 * lo:.0f}-{100 * hi:.0f} %")
            lines.append(f"| seed {i + 1}, 95 % Wilson | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(dirs: list[Path]) -> None:
    print(table("25 tasks per stage (seed 2024)", [successes(d / "table25" / "report.json") for d in dirs], 25, False))
    print()
    print(table("100 held-out tasks per stage (seed 9000)", [successes(d / "heldout100" / "report.json") for d in dirs], 100, True))
    print()
    scans = [real(d / "real" / "summary.json") for d in dirs]
    names = list(scans[0])
    print("Real scans, successes summed over the four stages (25 tasks each):\n")
    print("| seed | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for i, s in enumerate(scans):
        print(f"| {i + 1} | " + " | ".join(str(s[n]) for n in names) + " |")
    print("| median | " + " | ".join(f"{statistics.median(s[n] for s in scans):g}" for n in names) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main([Path(a) for a in sys.argv[1:]])
