"""obs_mode="latent": the paper's observation row, encoded in Rust (docs/OBSERVATION.md)."""

from __future__ import annotations

from typing import List, Tuple

import gymnasium as gym
import numpy as np
import pytest

import vertiwheel
from vertiwheel import ConfigError

ID = vertiwheel.ENV_ID


def steer(heading: np.ndarray) -> np.ndarray:
    """A deterministic function of the observation: 0.4 forward, steer to the goal."""
    h = np.asarray(heading, dtype=np.float32).reshape(-1)
    return np.stack([np.full_like(h, 0.4), np.clip(2.0 * h, -1.0, 1.0)], axis=1)


def test_the_latent_space_is_the_papers_row() -> None:
    env = gym.make(ID, obs_mode="latent")
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box)
    assert space.shape == (66,) and space.dtype == np.float32
    assert np.all(np.isneginf(space.low[:64])) and np.all(np.isposinf(space.high[:64]))
    assert space.low[64] == pytest.approx(-np.pi) and space.high[64] == pytest.approx(np.pi)
    assert space.low[65] < 0 < space.high[65]
    obs, _ = env.reset(seed=3)
    assert obs.shape == (66,) and obs.dtype == np.float32
    assert space.contains(obs)
    obs, *_ = env.step(np.array([0.3, 0.0], dtype=np.float32))
    assert space.contains(obs)


def states_from_episodes(n: int) -> Tuple[List[dict], np.ndarray]:
    """``n`` observations from real episodes, in both modes: 4 envs, 2 s episodes (so
    some states are first states after an autoreset), the same seed and policy."""
    kw = dict(num_envs=4, stage=3, episode_seconds=2.0)
    raw = vertiwheel.RockCrawlVectorEnv(**kw)
    lat = vertiwheel.RockCrawlVectorEnv(obs_mode="latent", num_threads=2, **kw)
    o, _ = raw.reset(seed=11)
    z, _ = lat.reset(seed=11)
    dicts, rows = [], []
    while len(dicts) < n:
        for i in range(4):
            dicts.append({k: v[i] for k, v in o.items()})
            rows.append(z[i])
        a = steer(o["heading_error"])
        o, _, term, trunc, info = raw.step(a)
        z, _, term2, trunc2, info2 = lat.step(a)
        np.testing.assert_array_equal(term, term2)
        np.testing.assert_array_equal(trunc, trunc2)
        if "final_obs" in info:
            # A finished episode's last observation is a row too.
            for i in np.flatnonzero(info["_final_obs"]):
                assert info2["final_obs"][i].shape == (66,)
    return dicts[:n], np.stack(rows[:n])


def test_latent_rows_equal_the_policys_features_on_100_states() -> None:
    dicts, rows = states_from_episodes(100)
    assert rows.shape == (100, 66)
    policy = vertiwheel.Policy()
    want = np.stack([policy.features(d) for d in dicts])
    assert want.shape == (100, 66)
    np.testing.assert_allclose(rows, want, rtol=0, atol=1e-6)
    # Heading error and speed are the raw values, after the latent.
    np.testing.assert_array_equal(rows[:, 64], [d["heading_error"][0] for d in dicts])
    np.testing.assert_array_equal(rows[:, 65], [d["speed"][0] for d in dicts])
    # The states differ, so agreeing is not trivial.
    assert float(np.ptp(rows[:, :64], axis=0).min()) > 1e-3


def test_the_single_env_latent_equals_the_policys_features() -> None:
    raw, lat = gym.make(ID, stage=2), gym.make(ID, stage=2, obs_mode="latent")
    policy = vertiwheel.Policy()
    o, _ = raw.reset(seed=5)
    z, _ = lat.reset(seed=5)
    for _ in range(10):
        np.testing.assert_allclose(z, policy.features(o), rtol=0, atol=1e-6)
        a = steer(o["heading_error"])[0]
        o, *_ = raw.step(a)
        z, *_ = lat.step(a)


def test_bad_modes_are_errors_that_name_them() -> None:
    with pytest.raises(ConfigError, match="obs_mode"):
        gym.make(ID, obs_mode="pixels")
    with pytest.raises(ConfigError, match="obs_mode"):
        vertiwheel.RockCrawlVectorEnv(2, obs_mode="Latent")
    with pytest.raises(ConfigError, match="latent_policy"):
        vertiwheel.RockCrawlEnv(latent_policy=vertiwheel.Policy().path)
    with pytest.raises(vertiwheel.AssetError, match="latent_policy"):
        vertiwheel.RockCrawlEnv(obs_mode="latent", latent_policy="/nonexistent/policy")
    with pytest.raises(ConfigError, match="autoreset_mode"):
        vertiwheel.RockCrawlVectorEnv(2, autoreset_mode="never")
    with pytest.raises(ConfigError, match="num_threads"):
        vertiwheel.RockCrawlVectorEnv(2, num_threads=0)


def test_make_vec_passes_the_modes_through() -> None:
    venv = gym.make_vec(
        ID,
        num_envs=3,
        vectorization_mode="vector_entry_point",
        obs_mode="latent",
        autoreset_mode="next_step",
        num_threads=1,
    )
    assert venv.single_observation_space.shape == (66,)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.unwrapped.num_threads == 1
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, 66)
