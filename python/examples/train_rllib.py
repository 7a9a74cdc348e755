"""Train RLlib's PPO on vertiwheel/RockCrawl-v0 with N env runners, each stepping the
native vector env on the paper's latent observation, the curriculum driven from the
driver. Needs ``pip install "ray[rllib]" torch`` besides the package; see
docs/SCALE_OUT.md.

    # a local cluster on 127.0.0.1 (2 CPUs: driver 1, two runners of 0.5 CPU, 1 thread)
    python python/examples/train_rllib.py --out runs/rllib --iterations 20 \\
        --num-cpus 2 --num-env-runners 2 --runner-cpus 0.5
    # continue from the last checkpoint for 10 more iterations
    python python/examples/train_rllib.py --out runs/rllib --iterations 30 --resume
    # on a running cluster (ray start --head ... on the head node; see SCALE_OUT.md)
    python python/examples/train_rllib.py --address auto --num-env-runners 16 ...

Writes ``<out>/checkpoint`` (the algorithm, after every ``--checkpoint-every``
iterations and at the end), ``<out>/curriculum.json`` beside it (the curriculum's state)
and ``<out>/summary.json`` (per iteration: env steps, steps/s, return, stage, success
rate; per runner: the transitions its vector env stepped since it started, and its
OpenMP, torch and Rust thread counts).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Dict, List


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="run directory (checkpoint, summary)")
    p.add_argument("--iterations", type=int, default=20, help="train until this iteration")
    p.add_argument("--resume", action="store_true", help="restore <out>/checkpoint first")
    p.add_argument("--checkpoint-every", type=int, default=5)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--address", default=None, help="join this Ray cluster (e.g. auto) instead of starting one")
    p.add_argument("--num-cpus", type=int, default=2, help="CPUs of the local cluster")
    p.add_argument("--driver-cpus", type=float, default=1.0, help="CPUs reserved for the driver (learner)")
    p.add_argument("--num-env-runners", type=int, default=2)
    p.add_argument("--runner-cpus", type=float, default=None, help="CPUs reserved per runner (default: --runner-threads)")
    p.add_argument("--runner-threads", type=int, default=1, help="Rust threads per runner's vector env")
    p.add_argument("--envs-per-runner", type=int, default=8)
    p.add_argument("--rollout-length", type=int, default=128, help="steps per env per iteration")
    p.add_argument("--stage", type=int, default=1, help="first curriculum stage")
    p.add_argument("--terrain", default="generated")
    p.add_argument("--no-curriculum", action="store_true", help="stay on --stage")
    p.add_argument("--window", type=int, default=None, help="curriculum window (default vw train's 50)")
    return p.parse_args()


def build(args: argparse.Namespace) -> Any:
    """The algorithm: fresh, or restored from ``<out>/checkpoint`` with ``--resume``."""
    from ray.rllib.algorithms.algorithm import Algorithm

    from vertiwheel.curriculum import DEFAULT_WINDOW, Curriculum
    from vertiwheel.rllib import check_cpu_plan, curriculum_callback, ppo_config, register, set_stage

    out = Path(args.out)
    runner_cpus = float(args.runner_threads if args.runner_cpus is None else args.runner_cpus)
    if args.address is None:
        check_cpu_plan(args.num_cpus, args.driver_cpus, args.num_env_runners, runner_cpus)
    if args.resume:
        register()
        algo = Algorithm.from_checkpoint(str((out / "checkpoint").resolve()))
        state = json.loads((out / "curriculum.json").read_text(encoding="utf-8"))
        curriculum = None if state is None else Curriculum.from_state(state)
    else:
        config = ppo_config(
            num_env_runners=args.num_env_runners,
            envs_per_runner=args.envs_per_runner,
            runner_threads=args.runner_threads,
            runner_cpus=runner_cpus,
            driver_cpus=args.driver_cpus,
            rollout_length=args.rollout_length,
            seed=args.seed,
            env_config={"stage": args.stage, "terrain": args.terrain},
        )
        algo = config.build_algo()
        curriculum = None
        if not args.no_curriculum:
            curriculum = Curriculum(
                window=args.window or DEFAULT_WINDOW,
                total_iterations=args.iterations,
                stage=args.stage,
            )
    curriculum_callback(algo).curriculum = curriculum
    if curriculum is not None and args.resume:
        set_stage(algo, curriculum.stage)
    return algo


def save(algo: Any, out: Path) -> None:
    """The algorithm's checkpoint and, beside it, the curriculum's state."""
    from vertiwheel.rllib import curriculum_callback

    algo.save_to_path(str((out / "checkpoint").resolve()))
    c = curriculum_callback(algo).curriculum
    state = None if c is None else c.state_dict()
    (out / "curriculum.json").write_text(json.dumps(state, indent=1), encoding="utf-8")


def row(result: Dict[str, Any], seconds: float, steps_before: int) -> Dict[str, Any]:
    """One iteration of the summary."""
    runners = result.get("env_runners", {})
    steps = int(runners.get("num_env_steps_sampled_lifetime", 0))
    ret = runners.get("episode_return_mean", float("nan"))
    vw = result.get("vertiwheel", {})
    return {
        "iteration": int(result["training_iteration"]),
        "env_steps": steps - steps_before,
        "env_steps_lifetime": steps,
        "seconds": round(seconds, 2),
        "env_steps_per_s": round((steps - steps_before) / seconds, 1) if seconds > 0 else None,
        "episodes": int(runners.get("num_episodes", 0)),
        "episode_return_mean": None if ret is None or math.isnan(ret) else round(float(ret), 2),
        "stage": vw.get("stage"),
        "stage_episodes": vw.get("stage_episodes"),
        "success_rate": vw.get("success_rate"),
    }


def main() -> None:
    args = parse_args()
    # Before ray is imported (it reads them then): no usage statistics, and for a local
    # cluster Ray's local-only mode, every server on 127.0.0.1 (docs/SCALE_OUT.md).
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    if args.address is None:
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    import ray
    import torch

    from vertiwheel.rllib import init_local_ray, runner_steps, runner_threads

    torch.set_num_threads(max(1, int(args.driver_cpus)))
    init_local_ray(args.num_cpus, address=args.address)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    algo = build(args)
    summary_path = out / "summary.json"
    summary: Dict[str, Any] = {"iterations": []}
    if args.resume and summary_path.is_file():
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    rows: List[Dict[str, Any]] = summary["iterations"]
    steps = rows[-1]["env_steps_lifetime"] if rows else 0
    print(f"starting at iteration {algo.iteration}, {steps} env steps so far")
    while algo.iteration < args.iterations:
        t0 = time.perf_counter()
        result = algo.train()
        r = row(result, time.perf_counter() - t0, steps)
        steps = r["env_steps_lifetime"]
        rows.append(r)
        print(json.dumps(r))
        if algo.iteration % args.checkpoint_every == 0 or algo.iteration == args.iterations:
            save(algo, out)
    summary["runners"] = [{"worker_index": i, "env_steps": s} for i, s in runner_steps(algo)]
    summary["runner_threads"] = runner_threads(algo)
    summary["ray_nodes"] = sorted({n["NodeManagerAddress"] for n in ray.nodes()})
    summary["final_iteration"] = int(algo.iteration)
    summary_path.write_text(json.dumps(summary, indent=1), encoding="utf-8")
    print(f"runners: {summary['runners']}")
    print(f"RLlib PPO OK: iteration {algo.iteration}, checkpoint {out / 'checkpoint'}")
    algo.stop()


if __name__ == "__main__":
    main()
