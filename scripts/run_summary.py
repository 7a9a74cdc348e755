#!/usr/bin/env python3
"""Summarise `vw train` runs: the validation learning curve (goals per stage of the
validation tasks against environment steps) and PPO's diagnostics per segment of the run,
as Markdown tables. Reads `<run>/checkpoint/manifest.json` (validations, the per-iteration
log) only; no dependencies beyond the standard library.

Usage: python3 scripts/run_summary.py RUN_DIR [RUN_DIR ...] [--segments 8]
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

# cleanrl-style PPO diagnostics: (record field, column title, format).
DIAGNOSTICS = [
    ("action_std", "std", "{:.3f}"),
    ("approx_kl", "approx-KL", "{:.4f}"),
    ("clipfrac", "clip frac", "{:.3f}"),
    ("explained_variance", "expl. var", "{:.2f}"),
    ("value_loss", "value loss", "{:.3f}"),
    ("entropy", "entropy", "{:.2f}"),
    ("mean_abs_net_output", "|net|", "{:.3f}"),
    ("mean_abs_prior", "|prior|", "{:.3f}"),
    ("clipped_fraction", "clipped", "{:.3f}"),
    ("recovery_fraction", "recovering", "{:.3f}"),
]


def load_state(run: Path) -> dict:
    manifest = run / "checkpoint" / "manifest.json"
    with manifest.open() as f:
        return json.load(f)["state"]


def learning_curve(run: Path, steps_per_iteration: int) -> str:
    state = load_state(run)
    lines = [f"Validation of `{run}` (goals of the validation tasks per stage; training "
             "success: goals of the last 100 or more training episodes, whole iterations "
             "back from the validation):", "",
             "| iteration | env steps | stage 1 | stage 2 | stage 3 | stage 4 | total "
             "| training success |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for v in state["validations"]:
        s = v["successes"]
        steps = v["iteration"] * steps_per_iteration
        train = training_success(state["log"], v["iteration"])
        lines.append(f"| {v['iteration']} | {steps} | " + " | ".join(map(str, s))
                     + f" | {sum(s)} | {train} |")
    lines.append(f"\nbest iteration: {state.get('best_iteration')}")
    return "\n".join(lines)


def training_success(log: list, iteration: int, episodes: int = 100) -> str:
    """Goals over the last `episodes` or more training episodes up to `iteration`, whole
    iterations back (an iteration's episodes are not ordered within it)."""
    goals = seen = 0
    for r in reversed([r for r in log if r["iteration"] <= iteration]):
        goals += r["goals"]
        seen += r["episodes"]
        if seen >= episodes:
            break
    return f"{goals / seen:.2f} ({seen})" if seen else "-"


def diagnostics(run: Path, segments: int) -> str:
    log = load_state(run)["log"]
    present = [d for d in DIAGNOSTICS if d[0] in log[0]]
    head = "| iterations | stage | goals/episodes | " + " | ".join(t for _, t, _ in present) + " |"
    lines = [f"PPO diagnostics of `{run}` (medians per segment):", "", head,
             "|" + "---|" * (3 + len(present))]
    size = max(1, len(log) // segments)
    for start in range(0, len(log), size):
        part = log[start:start + size]
        goals = sum(r["goals"] for r in part)
        episodes = sum(r["episodes"] for r in part)
        cells = [fmt.format(statistics.median(r[k] for r in part)) for k, _, fmt in present]
        lines.append(f"| {part[0]['iteration']}-{part[-1]['iteration']} | "
                     f"{part[-1]['stage']} | {goals}/{episodes} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--segments", type=int, default=8)
    args = parser.parse_args()
    for run in args.runs:
        log = load_state(run)["log"]
        per_iteration = log[0]["global_step"] // log[0]["iteration"]
        print(learning_curve(run, per_iteration), end="\n\n")
        print(diagnostics(run, args.segments), end="\n\n")


if __name__ == "__main__":
    main()
