#!/usr/bin/env python3
"""The convergence table: the planners' expected successes per stage (100 tasks, 5 runs
each under start jitter, 95 % intervals) for each profile evaluated by
scripts/convergence_queue.sh, beside the time of its evaluation.

Usage: scripts/convergence_table.py [NAME ...]   (default: every profile that has a report)
A profile whose stages ran as separate evaluations (`NAME:STAGES`) is read from
docs/results/convergence/NAME/stages_*/report.json."""
import json
import pathlib
import sys

D = pathlib.Path("docs/results/convergence")
PLANNERS = ("optimistic", "naive")


def reports(name):
    """(stage -> planner -> expected_successes, wall s, user s) of one profile."""
    top = D / name / "report.json"
    paths = [top] if top.exists() else sorted((D / name).glob("stages_*/report.json"))
    paths = [p for p in paths if (p.parent / "time.txt").stat().st_size > 0]
    cells, wall, user = {}, 0.0, 0.0
    for p in paths:
        for s in json.loads(p.read_text())["stages"]:
            cells[s["stage"]] = {a: s["results"][a]["expected_successes"] for a in PLANNERS}
        t = (p.parent / "time.txt").read_text().split()
        wall, user = wall + float(t[0]), user + float(t[3])
    return cells, wall, user


def cell(c, g):
    """`mean (low-high)`, bold where the mean lies outside gold's interval `g`."""
    text = f"{c['mean']:.1f} ({c['low']:.1f}-{c['high']:.1f})"
    return f"**{text}**" if g and not g["low"] <= c["mean"] <= g["high"] else text


def main(names):
    names = names or sorted(p.name for p in D.iterdir() if p.is_dir() and (
        (p / "report.json").exists() or any(p.glob("stages_*/report.json"))))
    gold = reports("gold")[0] if (D / "gold").is_dir() else {}
    print("| profile | stage 1 | stage 2 | stage 3 | stage 4 | eval wall s | eval CPU s |")
    print("|---|---|---|---|---|---|---|")
    for n in names:
        cells, wall, user = reports(n)
        if not cells:
            continue
        row = []
        for k in (1, 2, 3, 4):
            c, g = cells.get(k), gold.get(k)
            row.append(" / ".join(cell(c[a], g and g[a]) for a in PLANNERS) if c else "-")
        print(f"| {n} | " + " | ".join(row) + f" | {wall:.0f} | {user:.0f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
