"""Roll/pitch over the runs that rl (from each file) and both baselines completed.

Usage: common_vs.py BASELINES_TRIALS RL_TRIALS... (the baselines' trials.json holds
optimistic and naive; each RL file's `rl` is compared with them on the same tasks).
"""
import json, sys

def load(path, names):
    out = {}
    for a in json.load(open(path)):
        if a["name"] in names:
            out[a["name"]] = {s["stage"]: {(t["index"], t["repeat"]): t for t in s["trial_results"]} for s in a["stages"]}
    return out

base = load(sys.argv[1], {"optimistic", "naive"})
for path in sys.argv[2:]:
    runs = dict(base, rl=load(path, {"rl"})["rl"])
    cells = []
    for stage in (3, 4):
        keys = set.intersection(*[{k for k, t in runs[n][stage].items() if t["success"]} for n in runs])
        def tilt(n):
            r = sum(runs[n][stage][k]["mean_abs_roll_deg"] for k in keys) / len(keys)
            p = sum(runs[n][stage][k]["mean_abs_pitch_deg"] for k in keys) / len(keys)
            return f"{r:.2f}/{p:.2f}"
        cells.append(f"st{stage} n={len(keys)} rl {tilt('rl')} opt {tilt('optimistic')} naive {tilt('naive')}")
    print(f"{path}: " + "; ".join(cells))
