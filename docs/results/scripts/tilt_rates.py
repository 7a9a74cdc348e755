"""How fast the chassis rocks, over the runs that rl and both baselines all completed.

Usage: tilt_rates.py TRIALS_JSON (one `vw eval --approach rl,optimistic,naive ...` run's
trials.json, written by a build whose trials carry `mean_tilt_rate_deg_s`: the mean of
sqrt(roll_rate^2 + pitch_rate^2) over each run's control steps). Prints, per stage 3 and
4 and approach, the runs, the mean tilt rate (deg/s), the mean planar speed (m/s, from the
path, skipping the first 3 steps as speed_changes.py does) and the mean |roll| / |pitch|;
with a build whose trials carry `path_mean_abs_roll_deg` (session 12 on), also the mean
|roll| / |pitch| weighted by distance ("over the path": the ground crossed, whatever the
pace).
"""
import json, math, sys

d = {a["name"]: {s["stage"]: s["trial_results"] for s in a["stages"]} for a in json.load(open(sys.argv[1]))}
names = ["rl", "optimistic", "naive"]
for st in (3, 4):
    keys = set.intersection(*[{(t["index"], t["repeat"]) for t in d[n][st] if t["success"]} for n in names])
    for n in names:
        runs = [t for t in d[n][st] if (t["index"], t["repeat"]) in keys]
        rate = sum(t["mean_tilt_rate_deg_s"] for t in runs) / len(runs)
        spd = []
        for t in runs:
            p = t["path"]
            v = [math.hypot(p[i + 1][0] - p[i][0], p[i + 1][1] - p[i][1]) / 0.1 for i in range(len(p) - 1)][3:]
            if v:
                spd.append(sum(v) / len(v))
        roll = sum(t["mean_abs_roll_deg"] for t in runs) / len(runs)
        pitch = sum(t["mean_abs_pitch_deg"] for t in runs) / len(runs)
        line = (f"stage {st} {n:10s} runs {len(runs)} tilt rate {rate:.1f} deg/s, speed {sum(spd)/len(spd):.3f} m/s, "
                f"roll/pitch {roll:.2f}/{pitch:.2f}")
        if all("path_mean_abs_roll_deg" in t for t in runs):
            proll = sum(t["path_mean_abs_roll_deg"] for t in runs) / len(runs)
            ppitch = sum(t["path_mean_abs_pitch_deg"] for t in runs) / len(runs)
            line += f", over the path {proll:.2f}/{ppitch:.2f}"
        print(line)
