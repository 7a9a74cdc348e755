"""Every kept checkpoint of a run: the tilt margin on the validation tasks and on Table I's.

Usage: checkpoint_margins.py TRAIN_DIR, a run's train directory trained with
`validation.keep_each = true`, after `vw eval --approach rl --policy D --out D/eval25`
for each `D` in `TRAIN_DIR/validated/iter_*`. Per checkpoint it prints the validation
goals (50 tasks per stage, seed 7000) and tilt margin against the planners on those tasks
(`validation_tasks/report.json`), and the goals, stage 3-4 roll/pitch and tilt margin on
the 25 evaluation tasks (seed 2024) against the planners there (`reproduce/report.json`).
The margin is the largest, over stages 3-4 and roll/pitch, of the policy's mean minus the
lower planner's (deg, all runs); below 0 meets the tilt item.
"""
import json, os, sys
vd = os.path.join(sys.argv[1], "validated")
R = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
def st(p): return {s["stage"]: s["results"] for s in json.load(open(p))["stages"]}
evb, valb = st(f"{R}/reproduce/report.json"), st(f"{R}/validation_tasks/report.json")
def low(b, stg, k): return min(b[stg]["optimistic"][f"mean_{k}_deg"], b[stg]["naive"][f"mean_{k}_deg"])
print("| iteration | validation goals | val margin | 25-task goals | 25-task st3; st4 roll/pitch | 25-task margin |")
print("|---|---|---|---|---|---|")
for it in sorted(os.listdir(vd)):
    m = json.load(open(f"{vd}/{it}/manifest.json"))["state"]["validations"][-1]
    vm = max(t[s - 1] - low(valb, s, k) for s in (3, 4) for k, t in (("roll", m["mean_abs_roll_deg"]), ("pitch", m["mean_abs_pitch_deg"])))
    p = f"{vd}/{it}/eval25/report.json"
    if not os.path.exists(p):
        print(f"| {m['iteration']} | {'/'.join(map(str, m['successes']))} | {vm:+.2f} | - | - | - |"); continue
    e = st(p)
    em = max(e[s]["rl"][f"mean_{k}_deg"] - low(evb, s, k) for s in (3, 4) for k in ("roll", "pitch"))
    g = "/".join(str(e[s]["rl"]["successes"]) for s in (1, 2, 3, 4))
    t = "; ".join(f"{e[s]['rl']['mean_roll_deg']:.2f}/{e[s]['rl']['mean_pitch_deg']:.2f}" for s in (3, 4))
    print(f"| {m['iteration']} | {'/'.join(map(str, m['successes']))} | {vm:+.2f} | {g} | {t} | {em:+.2f} |")
