"""The tilt item against the stage-4 goals, one row per run, from committed reports.

Usage: tradeoff.py DIR... where each DIR holds `report.json` (25 tasks, one run),
`repeats10.json` and `heldout100.json` written with `--approach rl,optimistic,naive`
(`docs/results/ablations/<run>/`). Per task set it prints the tilt margin: the largest,
over stages 3 and 4 and over roll and pitch, of the rl mean minus the lower of the two
baselines' means (deg, all runs). A negative margin meets "lower mean roll and pitch
than both baselines on stages 3 and 4" on that task set. Beside it, the stage-4 goals:
successes of 25 (one run), expected successes of 25 (repeats), successes of 100
(held-out). Rows are sorted by the worst margin of the three task sets. The first row
is the bundled policy (`docs/results/{reproduce,repeats10,heldout100}/report.json`);
those reports also give the baselines' means where a run's report has rl alone (the
planners are deterministic and the tasks the same, so their means do not change).
"""
import json
import os
import sys

SETS = (("one run", "report.json"), ("repeats", "repeats10.json"), ("held-out", "heldout100.json"))
RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
BUNDLED = [os.path.join(RESULTS, d, "report.json") for d in ("reproduce", "repeats10", "heldout100")]


def stages(path):
    return {s["stage"]: s for s in json.load(open(path))["stages"]}


def margin(d, baselines):
    worst = -float("inf")
    for st in (3, 4):
        r = d[st]["results"]
        b = {name: r.get(name, baselines[st]["results"][name]) for name in ("optimistic", "naive")}
        for key in ("mean_roll_deg", "mean_pitch_deg"):
            lower = min(b["optimistic"][key], b["naive"][key])
            worst = max(worst, r["rl"][key] - lower)
    return worst


def stage4_goals(d, name):
    rl = d[4]["results"]["rl"]
    if name == "repeats10.json":
        return f"{rl['expected_successes']['mean']:.1f}"
    return str(rl["successes"])


def row(name, paths, baselines):
    sets = [stages(p) for p in paths]
    margins = [margin(d, b) for d, b in zip(sets, baselines)]
    goals = [stage4_goals(d, f) for d, (_, f) in zip(sets, SETS)]
    return max(margins), name, margins, goals


baselines = [stages(p) for p in BUNDLED]
bundled = row("bundled (paper's reward)", BUNDLED, baselines)
runs = [row(os.path.basename(r.rstrip("/")), [os.path.join(r, f) for _, f in SETS], baselines) for r in sys.argv[1:]]

print("| run | tilt margin: one run / repeats / held-out (deg) | stage-4 goals: of 25 / expected of 25 / of 100 |")
print("|---|---|---|")
for _, name, margins, goals in [bundled] + sorted(runs):
    cells = " / ".join(f"**{m:+.2f}**" if m < 0 else f"{m:+.2f}" for m in margins)
    print(f"| {name} | {cells} | {' / '.join(goals)} |")
