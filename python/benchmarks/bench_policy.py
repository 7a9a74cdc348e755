"""Latency of one decision of the trained policy from Python (`vertiwheel.Policy.act`).

    python python/benchmarks/bench_policy.py [--json] [--stage 4] [--calls 1000] [--repeats 5]

Collects 100 observations by driving the bundled policy on a stage-``--stage`` env
(seed 0, reset when an episode ends), then times ``--repeats`` runs of ``--calls``
``act`` calls cycling through them, one thread, and prints the median per call. The
work is the encoder + MLP part of the decision that `vw bench ppo` times, plus the
binding (dict lookups, the crop copy, the returned array); docs/BENCHMARKS.md compares
the two.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import vertiwheel


def observations(policy: vertiwheel.Policy, stage: int, n: int) -> list:
    env = vertiwheel.RockCrawlEnv(stage=stage)
    obs, _ = env.reset(seed=0)
    policy.reset()
    out = []
    while len(out) < n:
        out.append(obs)
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        if terminated or truncated:
            obs, _ = env.reset()
            policy.reset()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stage", type=int, default=4)
    ap.add_argument("--calls", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    policy = vertiwheel.Policy()
    obs = observations(policy, args.stage, 100)
    policy.reset()
    for o in obs:  # warm-up
        policy.act(o)
    per_call_us = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        for i in range(args.calls):
            policy.act(obs[i % len(obs)])
        per_call_us.append((time.perf_counter() - t) / args.calls * 1e6)
    result = {
        "stage": args.stage,
        "calls": args.calls,
        "repeats": args.repeats,
        "median_us": statistics.median(per_call_us),
        "min_us": min(per_call_us),
        "max_us": max(per_call_us),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"Policy.act, stage {args.stage}: median {result['median_us']:.0f} us per decision "
            f"(min {result['min_us']:.0f}, max {result['max_us']:.0f}; {args.repeats} x {args.calls} calls)"
        )


if __name__ == "__main__":
    main()
