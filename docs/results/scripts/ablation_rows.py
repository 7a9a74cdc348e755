"""Table rows for ablation runs, from each run's committed reports.

Usage: ablation_rows.py RUN_DIR... where each RUN_DIR is a `docs/results/ablations/<run>/`
holding `report.json` (25 tasks, one run), `repeats10.json` and `heldout100.json` written
with `--approach rl,optimistic,naive`. Prints, per run, the rl policy's successes,
expected successes, held-out successes, held-out stage 3; 4 roll/pitch and stage-1 time,
then its stage 3; 4 roll/pitch on common ground (with the planners' in brackets), or
"(not in this report)" for reports older than the common-ground table.
"""
import json, os, sys


def load(run, name):
    return {s["stage"]: s for s in json.load(open(os.path.join(run, name)))["stages"]}


def tilt(r):
    return f"{r['mean_roll_deg']:.2f}/{r['mean_pitch_deg']:.2f}"


for run in sys.argv[1:]:
    one, rep, held = load(run, "report.json"), load(run, "repeats10.json"), load(run, "heldout100.json")
    rl = lambda d, st: d[st]["results"]["rl"]
    succ = "/".join(str(rl(one, s)["successes"]) for s in (1, 2, 3, 4))
    exp = "/".join(f"{rl(rep, s)['expected_successes']['mean']:.1f}" for s in (1, 2, 3, 4))
    ho = "/".join(str(rl(held, s)["successes"]) for s in (1, 2, 3, 4))
    ht = "; ".join(tilt(rl(held, s)) for s in (3, 4))
    t1 = f"{rl(one, 1)['mean_time_s']:.2f} s"
    print(f"| {os.path.basename(run.rstrip('/'))} | {succ} | {exp} | {ho} | {ht} | {t1} |")

print()
for run in sys.argv[1:]:
    cells = []
    for d in (load(run, "repeats10.json"), load(run, "heldout100.json")):
        if any("common_successes" not in d[s] for s in (3, 4)):
            # Reports written before the common-ground table existed.
            cells.append("(not in this report)")
            continue
        c = [d[s]["common_successes"]["tilt"] for s in (3, 4)]
        mine = "; ".join(tilt(x["rl"]) for x in c)
        others = "; ".join(", ".join(tilt(x[a]) for a in ("optimistic", "naive")) for x in c)
        runs = "; ".join(str(d[s]["common_successes"]["runs"]) for s in (3, 4))
        cells.append(f"{mine} ({others}) [{runs} runs]")
    print(f"| {os.path.basename(run.rstrip('/'))} | " + " | ".join(cells) + " |")
