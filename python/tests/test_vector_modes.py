"""The vector env's autoreset modes, stage changes and thread pools."""

from __future__ import annotations

from typing import Dict, List

import numpy as np
import pytest

import vertiwheel
from vertiwheel import ConfigError


def steer(obs: np.ndarray) -> np.ndarray:
    """A deterministic function of a latent batch: 0.4 forward, steer to the goal."""
    h = obs[:, 64]
    return np.stack([np.full_like(h, 0.4), np.clip(2.0 * h, -1.0, 1.0)], axis=1)


def episodes(mode: str, steps: int, **kw) -> Dict[int, List[List[float]]]:
    """Each env's finished episodes as lists of rewards, driven by ``steer``."""
    env = vertiwheel.RockCrawlVectorEnv(
        3, stage=2, episode_seconds=1.5, obs_mode="latent", autoreset_mode=mode, **kw
    )
    obs, _ = env.reset(seed=21)
    done = {i: [] for i in range(3)}
    current = {i: [] for i in range(3)}
    resetting = np.zeros(3, dtype=bool)
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(steer(obs))
        for i in range(3):
            if resetting[i]:
                # next_step: the reset step, no reward and no flags.
                assert reward[i] == 0.0 and not term[i] and not trunc[i]
                continue
            current[i].append(float(reward[i]))
            if term[i] or trunc[i]:
                done[i].append(current[i])
                current[i] = []
        resetting = (term | trunc) if mode == "next_step" else resetting
    return done


def test_next_step_plays_the_same_episodes_as_same_step() -> None:
    same = episodes("same_step", 60)
    nxt = episodes("next_step", 64)
    for i in range(3):
        assert len(same[i]) >= 3, same[i]
        k = min(len(same[i]), len(nxt[i]))
        assert k >= 3
        assert same[i][:k] == nxt[i][:k]
        # 1.5 s episodes truncate at 15 steps unless they terminate first.
        assert all(len(e) <= 15 for e in same[i])


def test_next_step_returns_the_last_observation_then_the_reset() -> None:
    env = vertiwheel.RockCrawlVectorEnv(2, episode_seconds=0.5, autoreset_mode="next_step")
    same = vertiwheel.RockCrawlVectorEnv(2, episode_seconds=0.5)
    obs, _ = env.reset(seed=4)
    same.reset(seed=4)
    a = np.zeros((2, 2), dtype=np.float32)
    for _ in range(5):
        obs, _, _, trunc, info = env.step(a)
        s_obs, _, _, s_trunc, s_info = same.step(a)
    assert trunc.all() and s_trunc.all() and "final_obs" not in info
    np.testing.assert_array_equal(obs["crop"][0], s_info["final_obs"][0]["crop"])
    assert env.transitions == same.transitions == 10
    obs, reward, term, trunc, info = env.step(a)
    assert not term.any() and not trunc.any() and (reward == 0).all()
    assert env.transitions == 10, "a reset step is not a transition"
    assert (info["reward_progress"] == 0).all() and (info["time"] == 0).all()
    np.testing.assert_array_equal(obs["crop"], s_obs["crop"])


@pytest.mark.parametrize("mode", ["same_step", "next_step"])
def test_set_stage_ends_every_episode_and_moves_at_the_next_step(mode: str) -> None:
    env = vertiwheel.RockCrawlVectorEnv(3, stage=1, obs_mode="latent", autoreset_mode=mode)
    obs, _ = env.reset(seed=8)
    obs, *_ = env.step(steer(obs))
    env.set_stage(3)
    assert env.stage == 1
    obs, _, term, trunc, info = env.step(steer(obs))
    assert env.stage == 3
    assert (term | trunc).all()
    assert (info["stage"] == 1).all()
    if mode == "same_step":
        assert info["_final_obs"].all()
    else:
        obs, reward, term, trunc, info = env.step(steer(obs))
        assert (reward == 0).all() and not (term | trunc).any()
    obs, _, _, _, info = env.step(steer(obs))
    assert (info["stage"] == 3).all()
    with pytest.raises(ConfigError, match="stage"):
        env.set_stage(5)


def test_set_stage_is_reproducible_from_the_reset_seed() -> None:
    runs = []
    for _ in range(2):
        env = vertiwheel.RockCrawlVectorEnv(2, obs_mode="latent")
        obs, _ = env.reset(seed=30)
        env.set_stage(2)
        obs, *_ = env.step(steer(obs))
        runs.append(obs)
    np.testing.assert_array_equal(runs[0], runs[1])


def test_a_private_thread_pool_gives_the_same_steps() -> None:
    one = episodes("same_step", 30, num_threads=1)
    glob = episodes("same_step", 30)
    assert one == glob
    env = vertiwheel.RockCrawlVectorEnv(2, num_threads=2)
    assert env.num_threads == 2
    assert vertiwheel.RockCrawlVectorEnv(2).num_threads is None
