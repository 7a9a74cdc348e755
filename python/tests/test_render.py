"""render_mode="rgb_array": a top-down image of the terrain with the vehicle and goal."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import vertiwheel


def test_render_shows_terrain_vehicle_and_goal() -> None:
    env = gym.make(vertiwheel.ENV_ID, stage=3, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    h, w, _ = frame.shape
    heights, (ex, ey) = env.unwrapped.terrain()
    assert abs(w / h - ex / ey) < 0.02  # the map's aspect ratio
    red = (frame[..., 0] > 200) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
    green = (frame[..., 1] > 140) & (frame[..., 0] < 120) & (frame[..., 2] < 100)
    assert red.sum() > 100, "vehicle not drawn"
    assert green.sum() > 100, "goal not drawn"
    # The vehicle is drawn where the env says it is.
    (x, y, _yaw), _goal = env.unwrapped.task()
    rows, cols = np.nonzero(red)
    assert abs(cols.mean() / w * ex - ex / 2 - x) < 0.1
    assert abs(ey / 2 - rows.mean() / h * ey - y) < 0.1
    for _ in range(10):
        env.step(np.array([0.8, 0.0], dtype=np.float32))
    assert not np.array_equal(frame, env.render())


def test_no_render_mode_returns_none() -> None:
    env = vertiwheel.RockCrawlEnv(stage=1)
    env.reset(seed=0)
    assert env.render() is None
