"""The native vector env: shapes, same-step autoreset, and the GIL released while stepping."""

from __future__ import annotations

import sys
import threading
import time

import gymnasium as gym
import numpy as np

import vertiwheel
from gymnasium.vector import AutoresetMode


def test_make_vec_and_spaces() -> None:
    venv = gym.make_vec(vertiwheel.ENV_ID, num_envs=4, vectorization_mode="vector_entry_point", stage=2)
    assert isinstance(venv.unwrapped, vertiwheel.RockCrawlVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, info = venv.reset(seed=3)
    assert obs["crop"].shape == (4, 64, 64) and obs["crop"].dtype == np.float32
    assert obs["heading_error"].shape == (4, 1) and obs["speed"].shape == (4, 1)
    assert obs in venv.observation_space
    obs, rewards, terminated, truncated, info = venv.step(venv.action_space.sample())
    assert obs in venv.observation_space
    assert rewards.shape == (4,) and terminated.dtype == np.bool_ and truncated.shape == (4,)
    for key in ["reward_progress", "reward_stuck", "roll", "pitch", "success"]:
        assert info[key].shape == (4,) and info[f"_{key}"].all()
    assert info["position"].shape == (4, 3)
    terms = sum(info[k] for k in info if k.startswith("reward_"))
    np.testing.assert_allclose(rewards, terms, atol=1e-4)


def test_same_step_autoreset_matches_single_envs() -> None:
    """1 s episodes: all truncate on step 10; obs is the next episode's first observation,
    final_obs the last one, exactly as single envs seeded seed + i that reset() again."""
    n, seed, steps = 3, 20, 10
    venv = vertiwheel.RockCrawlVectorEnv(num_envs=n, stage=2, episode_seconds=1.0)
    singles = [vertiwheel.RockCrawlEnv(stage=2, episode_seconds=1.0) for _ in range(n)]
    obs, _ = venv.reset(seed=seed)
    expect = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    rng = np.random.default_rng(1)
    for t in range(steps):
        actions = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs, rewards, terminated, truncated, info = venv.step(actions)
        for i, e in enumerate(singles):
            o, r, te, tr, inf = e.step(actions[i])
            assert np.float32(r) == np.float32(rewards[i])
            assert (te, tr) == (terminated[i], truncated[i])
            if te or tr:
                np.testing.assert_array_equal(info["final_obs"][i]["crop"], o["crop"])
                assert info["_final_obs"][i] and info["_final_info"][i]
                assert info["final_info"]["_roll"][i]
                o, _ = e.reset()
            else:
                assert info.get("final_obs") is None or info["final_obs"][i] is None
            np.testing.assert_array_equal(obs["crop"][i], o["crop"])
            np.testing.assert_array_equal(obs["heading_error"][i], o["heading_error"])
    assert truncated.all() and not terminated.any()
    assert info["_final_obs"].all()


def test_gil_is_released_while_stepping() -> None:
    """A Python thread runs *inside* a native step call. With the GIL held it could run
    only in the hand-over gaps just before and after the call, never in the middle third
    of it (checked against a GIL-holding ctypes.PyDLL call, which counts 0 here)."""
    n = 32
    core = vertiwheel._core.VecEnv(n, stage=4)
    core.reset(0)
    actions = np.tile(np.array([0.3, 0.0], dtype=np.float32), (n, 1))
    stamps: list = []
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            stamps.append(time.perf_counter())

    old = sys.getswitchinterval()
    sys.setswitchinterval(0.001)
    worker = threading.Thread(target=spin)
    worker.start()
    inside = 0
    try:
        for _ in range(3):
            t0 = time.perf_counter()
            core.step(actions)
            t1 = time.perf_counter()
            a, b = t0 + (t1 - t0) / 3, t1 - (t1 - t0) / 3
            inside += sum(1 for t in stamps[-400000:] if a < t < b)
    finally:
        stop.set()
        worker.join()
        sys.setswitchinterval(old)
    assert inside > 0


def test_render_vector() -> None:
    venv = vertiwheel.RockCrawlVectorEnv(num_envs=2, stage=1, render_mode="rgb_array")
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and frames[0].dtype == np.uint8 and frames[0].shape[2] == 3
