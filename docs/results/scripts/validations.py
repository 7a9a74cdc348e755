"""Every validation of a training run against the tilt item, on the validation tasks.

Usage: validations.py SUMMARY_JSON [BASELINES_JSON]

SUMMARY_JSON is a run's `train/summary.json` (it lists the validations: goals, mean
return and mean |roll|/|pitch| per stage on the 50 validation tasks per stage, seed
7000). BASELINES_JSON is a `vw eval --approach rl,optimistic,naive --seed 7000 --trials
50` report on the same tasks (default `docs/results/validation_tasks/report.json`).
Per validation it prints the goals and the tilt margin: the largest, over stages 3 and 4
and over roll and pitch, of the policy's mean minus the lower of the two planners'
(deg; below 0 meets "lower mean roll and pitch than both baselines" on these tasks).
Then the validation each selection rule keeps:
- goals: the most goals, then the highest mean return (what training keeps in `best/`);
- tilt first: among validations whose margin is below 0, the most goals, then return.
"""
import json
import os
import sys

from tilt_margin import RESULTS, lower_planner, validation_margin

summary = json.load(open(sys.argv[1]))
base_path = sys.argv[2] if len(sys.argv) > 2 else os.path.join(RESULTS, "validation_tasks", "report.json")
lower = lower_planner(base_path)


def margin(v):
    return validation_margin(v, lower)


rows = [v for v in summary["validations"] if len(v.get("mean_abs_roll_deg", [])) == 4]
if not rows:
    sys.exit("no validation with tilt in this summary (written before it was recorded)")
print("| iteration | goals per stage | total | stage 3 roll/pitch | stage 4 roll/pitch | margin |")
print("|---|---|---|---|---|---|")
for v in rows:
    r, p = v["mean_abs_roll_deg"], v["mean_abs_pitch_deg"]
    print(
        f"| {v['iteration']} | {'/'.join(map(str, v['successes']))} | {sum(v['successes'])} "
        f"| {r[2]:.2f}/{p[2]:.2f} | {r[3]:.2f}/{p[3]:.2f} | {margin(v):+.2f} |"
    )
print(
    "planners (lower of the two): stage 3 "
    f"{lower[(3, 'roll')]:.2f}/{lower[(3, 'pitch')]:.2f}, stage 4 {lower[(4, 'roll')]:.2f}/{lower[(4, 'pitch')]:.2f}"
)


def key(v):
    return (sum(v["successes"]), v["mean_return"])


best = max(rows, key=key)
print(f"goals: iteration {best['iteration']} ({sum(best['successes'])} goals, margin {margin(best):+.2f})")
met = [v for v in rows if margin(v) < 0]
if met:
    pick = max(met, key=key)
    print(f"tilt first: iteration {pick['iteration']} ({sum(pick['successes'])} goals, margin {margin(pick):+.2f})")
else:
    print("tilt first: no validation meets the tilt item on the validation tasks")
