"""Steps/s of the Python single env and of the native vector env, as `vw bench env`.

    python python/benchmarks/bench_env.py [--json] [--stage 4] [--steps 300] [--repeats 3] [--envs 8]
    python python/benchmarks/bench_env.py --rust-bin target/release/vw --rounds 3   # the table

With ``--rust-bin``, runs ``vw bench env --json`` (same stage, steps, repeats, envs) and
this benchmark alternately, ``--rounds`` times each, back to back, and prints a Markdown
table of the medians over rounds with the ratios (docs/BENCHMARKS.md).

Same protocol as the Rust `vw bench env` (crates/vw_cli/src/bench_env.rs): stage 4, the
optimistic planner (normalised speed 0.3, steering clip(2 * heading_error)) computed in
numpy, 300 control steps per environment per timing run, median of 3 runs; one env
seeded with the run index r and reset (unseeded) when an episode ends; the vector env
seeded 1000 + r with same-step autoreset. With the same seeds the trajectories are the
Rust bench's, step for step.

Measured: `RockCrawlEnv` through `gymnasium.make` (the wrappers users get) and bare;
`RockCrawlVectorEnv` (the Gymnasium VectorEnv, info dicts built every step); and the
bare native `vertiwheel._core.VecEnv` (no Python-side dicts) to show the wrapper's cost.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import time

import gymnasium as gym
import numpy as np

import vertiwheel

CRUISE = np.float32(0.3)
GAIN = np.float32(2.0)


def act(heading: np.ndarray) -> np.ndarray:
    """The optimistic planner, batched: [0.3, clip(2 h, -1, 1)] in float32."""
    h = np.asarray(heading, dtype=np.float32).reshape(-1)
    steer = np.clip(GAIN * h, np.float32(-1.0), np.float32(1.0))
    return np.stack([np.full_like(steer, CRUISE), steer], axis=1)


def bench_single(env: gym.Env, steps: int, repeats: int) -> float:
    times = []
    for r in range(repeats):
        obs, _ = env.reset(seed=r)
        t0 = time.perf_counter()
        for _ in range(steps):
            obs, _, terminated, truncated, _ = env.step(act(obs["heading_error"])[0])
            if terminated or truncated:
                obs, _ = env.reset()
        times.append(time.perf_counter() - t0)
    return steps / statistics.median(times)


def bench_vector(venv: vertiwheel.RockCrawlVectorEnv, steps: int, repeats: int) -> float:
    times = []
    for r in range(repeats):
        obs, _ = venv.reset(seed=1000 + r)
        t0 = time.perf_counter()
        for _ in range(steps):
            obs, _, _, _, _ = venv.step(act(obs["heading_error"]))
        times.append(time.perf_counter() - t0)
    return steps * venv.num_envs / statistics.median(times)


def bench_core(core: "vertiwheel._core.VecEnv", steps: int, repeats: int) -> float:
    times = []
    for r in range(repeats):
        _, heading, _ = core.reset(1000 + r)
        t0 = time.perf_counter()
        for _ in range(steps):
            (_, heading, _), *_ = core.step(act(heading))
        times.append(time.perf_counter() - t0)
    return steps * core.num_envs / statistics.median(times)


def measure(a: argparse.Namespace) -> dict:
    made = gym.make(vertiwheel.ENV_ID, stage=a.stage)
    bare = vertiwheel.RockCrawlEnv(stage=a.stage)
    venv = vertiwheel.RockCrawlVectorEnv(num_envs=a.envs, stage=a.stage)
    core = vertiwheel._core.VecEnv(a.envs, stage=a.stage)
    return {
        "stage": a.stage,
        "num_envs": a.envs,
        "steps": a.steps,
        "repeats": a.repeats,
        "cpus": os.cpu_count(),
        "py_env_steps_per_s_1env_gym_make": bench_single(made, a.steps, a.repeats),
        "py_env_steps_per_s_1env": bench_single(bare, a.steps, a.repeats),
        "py_env_steps_per_s_vector": bench_vector(venv, a.steps, a.repeats),
        "py_env_steps_per_s_vector_core": bench_core(core, a.steps, a.repeats),
    }


def rust(a: argparse.Namespace) -> dict:
    cmd = [
        a.rust_bin, "bench", "env", "--json", "--stage", str(a.stage), "--steps", str(a.steps),
        "--repeats", str(a.repeats), "--envs", str(a.envs),
    ]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def compare(a: argparse.Namespace) -> None:
    rows: dict = {}
    for r in range(a.rounds):
        for name, value in rust(a).items():
            rows.setdefault(name, []).append(value)
        for name, value in measure(a).items():
            rows.setdefault(name, []).append(value)
        print(f"round {r + 1}/{a.rounds} done", flush=True)
    med = {k: statistics.median(v) for k, v in rows.items() if isinstance(v[0], (int, float))}
    span = {k: (min(v), max(v)) for k, v in rows.items() if isinstance(v[0], (int, float))}
    r1, rv = med["env_steps_per_s_1env"], med["env_steps_per_s_vector"]
    table = [
        ("Rust `RockCrawlEnv` (1 env, `vw bench env`)", "env_steps_per_s_1env", r1),
        ("Python `gym.make(\"vertiwheel/RockCrawl-v0\")` (1 env)", "py_env_steps_per_s_1env_gym_make", r1),
        ("Python `vertiwheel.RockCrawlEnv` (1 env, bare)", "py_env_steps_per_s_1env", r1),
        (f"Rust `VecEnv` ({a.envs} envs, `vw bench env`)", "env_steps_per_s_vector", rv),
        (f"Python `RockCrawlVectorEnv` ({a.envs} envs)", "py_env_steps_per_s_vector", rv),
        (f"Python `vertiwheel._core.VecEnv` ({a.envs} envs, no info dicts)", "py_env_steps_per_s_vector_core", rv),
    ]
    print()
    print(f"Stage {a.stage}, {a.steps} steps x {a.repeats} repeats per run, {a.rounds} alternating rounds:")
    print()
    print("| | env steps/s (median of rounds) | min-max over rounds | vs Rust, same kind |")
    print("|---|---|---|---|")
    for label, key, ref in table:
        lo, hi = span[key]
        print(f"| {label} | {med[key]:.0f} | {lo:.0f}-{hi:.0f} | {100 * med[key] / ref:.0f}% |")
    if a.json:
        print(json.dumps({"rounds": rows, "median": med}))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--stage", type=int, default=4)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--rust-bin", default=None, help="the vw binary: compare with `vw bench env`")
    p.add_argument("--rounds", type=int, default=3, help="alternating rounds with --rust-bin")
    a = p.parse_args()
    if a.rust_bin:
        compare(a)
        return
    result = measure(a)
    if a.json:
        print(json.dumps(result))
    else:
        print(f"vertiwheel (Python) stage {a.stage}, {a.steps} steps per run, median of {a.repeats}:")
        print(f"  1 env via gym.make:   {result['py_env_steps_per_s_1env_gym_make']:8.0f} env steps/s")
        print(f"  1 env bare:           {result['py_env_steps_per_s_1env']:8.0f} env steps/s")
        print(f"  {a.envs} envs VectorEnv:     {result['py_env_steps_per_s_vector']:8.0f} env steps/s")
        print(f"  {a.envs} envs _core.VecEnv:  {result['py_env_steps_per_s_vector_core']:8.0f} env steps/s")


if __name__ == "__main__":
    main()
