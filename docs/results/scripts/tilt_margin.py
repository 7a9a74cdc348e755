"""The tilt item as a number, shared by validations.py and checkpoint_margins.py.

The margin is the largest, over stages 3 and 4 and over roll and pitch, of the policy's
mean |roll| / |pitch| minus the lower of the two planners' (deg, all runs); below 0 meets
"lower mean roll and pitch than both baselines on stages 3 and 4".
"""
import json
import os

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
KEYS = ("roll", "pitch")


def stages(path):
    """A `vw eval` report.json as {stage: {approach: cell}}."""
    return {s["stage"]: s["results"] for s in json.load(open(path))["stages"]}


def lower_planner(path):
    """{(stage, "roll" | "pitch"): the lower planner's mean} for stages 3-4 of a report."""
    b = stages(path)
    return {
        (st, k): min(b[st]["optimistic"][f"mean_{k}_deg"], b[st]["naive"][f"mean_{k}_deg"])
        for st in (3, 4)
        for k in KEYS
    }


def margin(tilt, lower):
    """`tilt(stage, key)` gives the policy's mean; `lower` is from `lower_planner`."""
    return max(tilt(st, k) - lower[(st, k)] for st in (3, 4) for k in KEYS)


def validation_margin(v, lower):
    """The margin of one validation record (per-stage lists, stage 1 first)."""
    return margin(lambda st, k: v[f"mean_abs_{k}_deg"][st - 1], lower)
