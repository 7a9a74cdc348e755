"""The referee: stock Stable-Baselines3 PPO on `rl`'s observation, scored as `vw train` scores.

Trains SB3's PPO (MlpPolicy) on ``vertiwheel/RockCrawl-v0`` with ``obs_mode="latent"``
(the 66-value row of docs/OBSERVATION.md) on one curriculum stage, then reports the
figures ``vw train`` reports for the same budget: deterministic goals on the validation
tasks (the tasks of ``vw train``'s ``[validation]``, seed 7000, same reset seeds) and the
training success over the last 100 episodes. Stochastic goals on the same tasks come
beside them.

    python python/benchmarks/sb3_referee.py --steps 102400 --seed 1 --out runs/referee/s1
    python python/benchmarks/sb3_referee.py --steps 102400 --speed-output forward --speed-scale 0.6
    python python/benchmarks/sb3_referee.py --steps 4096 --trials 4 --eval-at 2048   # smoke test

``--speed-output forward`` wraps the env so that the speed output ``a`` in [-1, 1] commands
``(a + 1) / 2 * speed_scale`` (``ppo.speed_output = "forward"`` of ``vw train``); the
default ``symmetric`` commands ``a * speed_scale``. SB3's own hyper-parameters are
stock but where a flag sets them; the defaults below are what the referee ran with.
Writes ``referee.json`` (every figure, the arguments, the versions) to ``--out``.
Needs ``pip install stable-baselines3 torch`` besides the package.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any, Dict, List

import gymnasium as gym
import numpy as np

import vertiwheel

# vw_eval::EvalConfig::trial_seed: the reset seed of trial `index` at `stage` for base
# seed `seed` (vw train's validation uses base seed 7000).
SEED_MUL = 1_000_003
MASK64 = (1 << 64) - 1


def trial_seed(seed: int, stage: int, index: int) -> int:
    """The reset seed vw_eval (and so vw train's validation) gives trial ``index``."""
    return (seed * SEED_MUL + stage * 10_000 + index) & MASK64


class SpeedMap(gym.ActionWrapper):
    """The policy's ``[speed, steering]`` in [-1, 1] onto the env's normalised command."""

    def __init__(self, env: gym.Env, output: str, scale: float, steer_scale: float) -> None:
        super().__init__(env)
        if output not in ("symmetric", "forward"):
            raise ValueError(f"speed output must be symmetric or forward, got {output!r}")
        if not (0.0 < scale <= 1.0 and 0.0 < steer_scale <= 1.0):
            raise ValueError("speed and steering scales must be in (0, 1]")
        self.output, self.scale, self.steer_scale = output, scale, steer_scale

    def action(self, action: Any) -> np.ndarray:
        a = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        speed = (a[0] + 1.0) / 2.0 if self.output == "forward" else a[0]
        return np.array([speed * self.scale, a[1] * self.steer_scale], dtype=np.float32)


def make_env(args: argparse.Namespace) -> gym.Env:
    env = gym.make(vertiwheel.ENV_ID, stage=args.stage, obs_mode="latent")
    return SpeedMap(env, args.speed_output, args.speed_scale, args.steer_scale)


def evaluate(model: Any, vec_norm: Any, args: argparse.Namespace, deterministic: bool) -> Dict[str, Any]:
    """Goals on the validation tasks, the observation normalised as in training."""
    env = make_env(args)
    goals, stalled, ends = 0, 0, {}
    for i in range(args.trials):
        obs, info = env.reset(seed=trial_seed(args.validation_seed, args.stage, i))
        speeds: deque = deque(maxlen=50)
        while True:
            x = vec_norm.normalize_obs(obs[None, :]) if vec_norm is not None else obs[None, :]
            action, _ = model.predict(x, deterministic=deterministic)
            obs, _, terminated, truncated, info = env.step(action[0])
            speeds.append(abs(float(obs[65])))
            if terminated or truncated:
                break
        end = info.get("termination") or "timeout"
        ends[end] = ends.get(end, 0) + 1
        goals += int(bool(info.get("success")))
        # A timeout whose last 5 s moved at under 0.04 m/s: the standstill of issue 36.
        if end == "timeout" and len(speeds) == speeds.maxlen and max(speeds) < 0.04:
            stalled += 1
    env.close()
    return {"goals": goals, "trials": args.trials, "ends": ends, "stalled_timeouts": stalled}


def train(args: argparse.Namespace) -> Dict[str, Any]:
    import stable_baselines3
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(args.torch_threads)
    venv = make_vec_env(lambda: make_env(args), n_envs=args.n_envs, seed=args.seed)
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=args.gamma)
    model = PPO(
        "MlpPolicy",
        venv,
        learning_rate=args.lr,
        n_steps=args.n_steps,
        batch_size=args.batch_size,
        n_epochs=args.n_epochs,
        gamma=args.gamma,
        policy_kwargs={"net_arch": [64, 64], "log_std_init": args.log_std_init},
        seed=args.seed,
        device="cpu",
        verbose=0,
    )

    class Tally(BaseCallback):
        """Training episodes' outcomes, and evaluations at the requested step counts."""

        def __init__(self) -> None:
            super().__init__()
            self.outcomes: List[bool] = []
            self.points: List[Dict[str, Any]] = []
            self.pending = sorted(args.eval_at)

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done:
                    self.outcomes.append(bool(info.get("success")))
            while self.pending and self.num_timesteps >= self.pending[0]:
                self.points.append(point(self.num_timesteps, self.outcomes))
                self.pending.pop(0)
            return True

    def point(steps: int, outcomes: List[bool]) -> Dict[str, Any]:
        last = outcomes[-100:]
        p = {
            "steps": steps,
            "episodes": len(outcomes),
            "train_success_last100": sum(last) / len(last) if last else math.nan,
            "deterministic": evaluate(model, venv, args, True),
            "stochastic": evaluate(model, venv, args, False),
        }
        print(json.dumps(p), flush=True)
        return p

    tally = Tally()
    t0 = time.time()
    model.learn(total_timesteps=args.steps, callback=tally)
    train_s = time.time() - t0
    if not tally.points or tally.points[-1]["steps"] != model.num_timesteps:
        tally.points.append(point(model.num_timesteps, tally.outcomes))
    return {
        "args": vars(args),
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "vertiwheel": getattr(vertiwheel, "__version__", "unknown"),
        },
        "wall_s_training_and_evals": train_s,
        "points": tally.points,
    }


def parse(argv: List[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=102_400, help="environment steps to train")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--stage", type=int, default=1, help="curriculum stage, held throughout")
    p.add_argument("--speed-output", default="symmetric", choices=["symmetric", "forward"])
    p.add_argument("--speed-scale", type=float, default=0.4, help="vw train's ppo.action_scale[0]")
    p.add_argument("--steer-scale", type=float, default=1.0, help="ppo.action_scale[1]")
    p.add_argument("--trials", type=int, default=50, help="validation tasks (vw train: 50)")
    p.add_argument("--validation-seed", type=int, default=7000, help="vw train's validation.seed")
    p.add_argument("--eval-at", type=int, nargs="*", default=[], help="also evaluate at these steps")
    p.add_argument("--n-envs", type=int, default=8)
    p.add_argument("--n-steps", type=int, default=256)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--n-epochs", type=int, default=10)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--log-std-init", type=float, default=0.0)
    p.add_argument("--torch-threads", type=int, default=1)
    p.add_argument("--out", default=None, help="directory for referee.json")
    args = p.parse_args(argv)
    if args.steps <= 0 or args.trials <= 0 or any(s <= 0 for s in args.eval_at):
        p.error("--steps, --trials and --eval-at must be positive")
    return args


def main(argv: List[str]) -> int:
    args = parse(argv)
    result = train(args)
    last = result["points"][-1]
    print(
        f"referee: {last['steps']} steps, training success (last 100) "
        f"{last['train_success_last100']:.2f}, deterministic {last['deterministic']['goals']}/"
        f"{args.trials}, stochastic {last['stochastic']['goals']}/{args.trials} (stage {args.stage})"
    )
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "referee.json").write_text(json.dumps(result, indent=2) + "\n")
        print(f"wrote {out / 'referee.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
