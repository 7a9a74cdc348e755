"""Speed and speed changes over the runs that rl and both baselines all completed.

Usage: speed_changes.py TRIALS_JSON (one `vw eval --approach rl,optimistic,naive ...`
run's trials.json). The speed is the chassis' planar speed between consecutive control
steps (0.1 s) from each run's path, skipping the first 3 steps (the start-up); |dv/dt| is
the mean absolute change of that speed per second.
"""
import json, math, sys

d = {a["name"]: {s["stage"]: s["trial_results"] for s in a["stages"]} for a in json.load(open(sys.argv[1]))}
names = ["rl", "optimistic", "naive"]
for st in (3, 4):
    keys = set.intersection(*[{(t["index"], t["repeat"]) for t in d[n][st] if t["success"]} for n in names])
    for n in names:
        acc, spd, pit = [], [], []
        for t in (t for t in d[n][st] if (t["index"], t["repeat"]) in keys):
            p = t["path"]
            v = [math.hypot(p[i + 1][0] - p[i][0], p[i + 1][1] - p[i][1]) / 0.1 for i in range(len(p) - 1)][3:]
            if len(v) < 3:
                continue
            acc.append(sum(abs(v[i + 1] - v[i]) for i in range(len(v) - 1)) / 0.1 / (len(v) - 1))
            spd.append(sum(v) / len(v))
            pit.append(t["mean_abs_pitch_deg"])
        print(f"stage {st} {n:10s} runs {len(spd)} mean speed {sum(spd)/len(spd):.3f} m/s, "
              f"mean |dv/dt| {sum(acc)/len(acc):.2f} m/s2, pitch {sum(pit)/len(pit):.2f}")
