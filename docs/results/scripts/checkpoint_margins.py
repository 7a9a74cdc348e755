"""Every kept checkpoint of a run: the tilt margin on the validation tasks and on Table I's.

Usage: checkpoint_margins.py TRAIN_DIR, a run's train directory trained with
`experimental.keep_each = true`, after `vw eval --approach rl --policy D --out D/eval25`
for each `D` in `TRAIN_DIR/validated/iter_*`. Per checkpoint it prints the validation
goals (50 tasks per stage, seed 7000) and tilt margin against the planners on those tasks
(`validation_tasks/report.json`), and the goals, stage 3-4 roll/pitch and tilt margin on
the 25 evaluation tasks (seed 2024) against the planners there (`reproduce/report.json`).
The margin is the largest, over stages 3-4 and roll/pitch, of the policy's mean minus the
lower planner's (deg, all runs); below 0 meets the tilt item.
"""
import json
import os
import sys

from tilt_margin import RESULTS, lower_planner, margin, stages, validation_margin

vd = os.path.join(sys.argv[1], "validated")
evb = lower_planner(os.path.join(RESULTS, "reproduce", "report.json"))
valb = lower_planner(os.path.join(RESULTS, "validation_tasks", "report.json"))
print("| iteration | validation goals | val margin | 25-task goals | 25-task st3; st4 roll/pitch | 25-task margin |")
print("|---|---|---|---|---|---|")
for it in sorted(os.listdir(vd)):
    m = json.load(open(f"{vd}/{it}/manifest.json"))["state"]["validations"][-1]
    vm = validation_margin(m, valb)
    p = f"{vd}/{it}/eval25/report.json"
    if not os.path.exists(p):
        print(f"| {m['iteration']} | {'/'.join(map(str, m['successes']))} | {vm:+.2f} | - | - | - |"); continue
    e = stages(p)
    em = margin(lambda s, k: e[s]["rl"][f"mean_{k}_deg"], evb)
    g = "/".join(str(e[s]["rl"]["successes"]) for s in (1, 2, 3, 4))
    t = "; ".join(f"{e[s]['rl']['mean_roll_deg']:.2f}/{e[s]['rl']['mean_pitch_deg']:.2f}" for s in (3, 4))
    print(f"| {m['iteration']} | {'/'.join(map(str, m['successes']))} | {vm:+.2f} | {g} | {t} | {em:+.2f} |")
