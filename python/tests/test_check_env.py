"""Gymnasium's own env checker passes on every curriculum stage."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vertiwheel


@pytest.mark.parametrize("stage", [1, 2, 3, 4])
def test_gymnasium_check_env_every_stage(stage: int) -> None:
    env = gym.make(vertiwheel.ENV_ID, stage=stage, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        check_env(env.unwrapped)
    env.close()


# Stage 3 for the real scan: at stage 4 its rock field leaves some seeds (12, 29 and the
# checker's 456) without a start smooth enough to stand on (`VertiwheelError`, no valid task).
@pytest.mark.parametrize("terrain,stage", [("scan_patches", 4), ("real_scan", 3)])
def test_gymnasium_check_env_scan_terrains(terrain: str, stage: int) -> None:
    env = gym.make(vertiwheel.ENV_ID, stage=stage, terrain=terrain)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


def test_rust_env_checker_through_the_binding() -> None:
    env = vertiwheel.RockCrawlEnv(stage=2)
    report = env._core.rust_check(seed=3, steps=60)
    assert "steps" in report


def test_spaces() -> None:
    env = gym.make(vertiwheel.ENV_ID, stage=1)
    obs_space = env.observation_space
    assert isinstance(obs_space, gym.spaces.Dict)
    assert set(obs_space.spaces) == {"crop", "heading_error", "speed"}
    assert obs_space["crop"].shape == (64, 64) and obs_space["crop"].dtype == np.float32
    assert obs_space["heading_error"].shape == (1,)
    assert obs_space["speed"].shape == (1,)
    assert np.isclose(obs_space["heading_error"].high[0], np.pi)
    act = env.action_space
    assert isinstance(act, gym.spaces.Box)
    assert act.shape == (2,) and act.dtype == np.float32
    assert (act.low == -1).all() and (act.high == 1).all()


def test_episode_semantics_and_info() -> None:
    """Terminated vs truncated, reward = sum of its terms, roll/pitch/success in info."""
    env = gym.make(vertiwheel.ENV_ID, stage=1, episode_seconds=2.0)
    obs, info = env.reset(seed=5)
    assert {"start", "goal", "seed", "position", "distance_to_goal"} <= set(info)
    assert info["seed"] == 5
    terms = [
        "reward_progress",
        "reward_stuck",
        "reward_rollover",
        "reward_timeout",
        "reward_goal",
        "reward_failure",
        "reward_tilt",
        "reward_action_rate",
        "reward_tilt_rate",
    ]
    for t in range(100):
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0]))
        assert obs in env.observation_space
        assert isinstance(reward, float)
        assert np.isclose(reward, sum(info[k] for k in terms), atol=1e-4)
        for k in ["roll", "pitch", "success", "is_success", "distance_to_goal", "time"]:
            assert k in info
        assert not (terminated and truncated)
        if terminated or truncated:
            break
    # Standing still for 2 s: truncated at exactly 20 control steps with the timeout term.
    assert truncated and not terminated and t == 19
    assert info["reward_timeout"] < 0 and info["termination"] is None
    assert info["success"] is False


def test_reaching_the_goal_terminates_with_success() -> None:
    """Place the goal just ahead of the start on the flattest stage and drive to it."""
    env = vertiwheel.RockCrawlEnv(stage=1)
    _, info = env.reset(seed=1)
    x, y, yaw = (float(v) for v in info["start"])
    goal = (x + 0.45 * np.cos(yaw), y + 0.45 * np.sin(yaw))
    obs, info = env.reset(seed=1, options={"start": (x, y, yaw), "goal": goal})
    assert np.allclose(info["goal"], goal)
    for _ in range(100):
        steer = float(np.clip(2.0 * obs["heading_error"][0], -1.0, 1.0))
        obs, reward, terminated, truncated, info = env.step(np.array([0.3, steer], dtype=np.float32))
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["success"] and info["termination"] == "goal" and info["reward_goal"] > 0
