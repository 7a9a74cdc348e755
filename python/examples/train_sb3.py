"""Train Stable-Baselines3 PPO (MultiInputPolicy) on vertiwheel/RockCrawl-v0, unchanged.

    python python/examples/train_sb3.py --timesteps 20000 --stage 1 --out runs/sb3
    python python/examples/train_sb3.py --timesteps 512 --n-steps 128   # smoke test

Needs `pip install stable-baselines3 torch` besides the package.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import vertiwheel  # noqa: F401  (registers vertiwheel/RockCrawl-v0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--timesteps", type=int, default=20_000)
    p.add_argument("--stage", type=int, default=1)
    p.add_argument("--terrain", default="generated")
    p.add_argument("--n-envs", type=int, default=4)
    p.add_argument("--n-steps", type=int, default=256, help="PPO rollout length per env")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="save the model here (zip)")
    args = p.parse_args()

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    env = make_vec_env(
        "vertiwheel/RockCrawl-v0",
        n_envs=args.n_envs,
        seed=args.seed,
        env_kwargs={"stage": args.stage, "terrain": args.terrain},
    )
    model = PPO(
        "MultiInputPolicy",
        env,
        n_steps=args.n_steps,
        batch_size=min(64, args.n_steps * args.n_envs),
        seed=args.seed,
        verbose=1,
        device="cpu",
    )
    t0 = time.time()
    model.learn(total_timesteps=args.timesteps)
    print(f"trained {model.num_timesteps} steps in {time.time() - t0:.1f} s")

    eval_env = Monitor(gym.make("vertiwheel/RockCrawl-v0", stage=args.stage, terrain=args.terrain))
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=2, deterministic=True)
    print(f"eval: mean episode return {mean:.1f} +/- {std:.1f} over 2 episodes")
    obs, _ = eval_env.reset(seed=123)
    action, _ = model.predict(obs, deterministic=True)
    assert eval_env.action_space.contains(np.asarray(action, dtype=np.float32))
    if args.out:
        model.save(args.out)
        print(f"saved {args.out}")
    print("SB3 PPO OK")


if __name__ == "__main__":
    main()
