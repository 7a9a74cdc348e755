"""The same seed gives the same observations as the Rust env, bit for bit.

The reference is `fixtures/rust_rollout.json`, printed by the Rust program
`python/examples/reference_rollout.rs` straight from `vw_env::RockCrawlEnv` (regenerate:
`cargo run -p vertiwheel-py --example reference_rollout > python/tests/fixtures/rust_rollout.json`).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import vertiwheel

from conftest import FIXTURES, fnv1a

FIXTURE = json.loads((FIXTURES / "rust_rollout.json").read_text())
SCRIPT = np.array(FIXTURE["script"], dtype=np.float32)


def assert_obs_equal(obs: dict, ref: dict) -> None:
    assert obs["heading_error"][0] == np.float32(ref["heading_error"])
    assert obs["speed"][0] == np.float32(ref["speed"])
    crop = obs["crop"]
    assert [crop.flat[i] for i in (0, 63, 2080, 4095)] == [np.float32(v) for v in ref["crop_cells"]]
    assert fnv1a(crop) == ref["crop_fnv1a"]


@pytest.mark.parametrize("case", FIXTURE["cases"], ids=lambda c: f"stage{c['stage']}-{c['terrain']}-seed{c['seed']}")
def test_single_env_matches_the_rust_env(case: dict) -> None:
    env = vertiwheel.RockCrawlEnv(stage=case["stage"], terrain=case["terrain"])
    obs, _ = env.reset(seed=case["seed"])
    assert_obs_equal(obs, case["reset"])
    for i, ref in enumerate(case["steps"]):
        obs, reward, terminated, truncated, info = env.step(SCRIPT[i % len(SCRIPT)])
        assert_obs_equal(obs, ref["obs"])
        assert np.float32(reward) == np.float32(ref["reward"])
        assert (terminated, truncated) == (ref["terminated"], ref["truncated"])
        assert np.float32(info["roll"]) == np.float32(ref["roll"])
        assert np.float32(info["pitch"]) == np.float32(ref["pitch"])


@pytest.mark.parametrize("case", FIXTURE["cases"][:2], ids=lambda c: f"stage{c['stage']}-seed{c['seed']}")
def test_vector_env_matches_the_rust_env(case: dict) -> None:
    """Sub-env 1 of a vector env seeded with seed - 1 replays the Rust rollout."""
    n = 3
    venv = vertiwheel.RockCrawlVectorEnv(num_envs=n, stage=case["stage"], terrain=case["terrain"])
    seed = case["seed"] - 1 if case["seed"] > 0 else 0
    k = case["seed"] - seed  # the sub-env seeded with case["seed"]
    obs, _ = venv.reset(seed=seed)
    pick = lambda o: {key: v[k] for key, v in o.items()}  # noqa: E731
    assert_obs_equal(pick(obs), case["reset"])
    for i, ref in enumerate(case["steps"]):
        actions = np.tile(SCRIPT[i % len(SCRIPT)], (n, 1))
        obs, rewards, terminated, truncated, info = venv.step(actions)
        if terminated[k] or truncated[k]:
            assert_obs_equal(info["final_obs"][k], ref["obs"])
            break
        assert_obs_equal(pick(obs), ref["obs"])
        assert np.float32(rewards[k]) == np.float32(ref["reward"])


def test_same_seed_same_rollout_across_instances() -> None:
    a = vertiwheel.RockCrawlEnv(stage=3)
    b = vertiwheel.RockCrawlEnv(stage=3)
    rng = np.random.default_rng(0)
    oa, _ = a.reset(seed=42)
    ob, _ = b.reset(seed=42)
    for _ in range(30):
        for k in oa:
            np.testing.assert_array_equal(oa[k], ob[k])
        act = rng.uniform(-1, 1, 2).astype(np.float32)
        oa, ra, ta, tra, _ = a.step(act)
        ob, rb, tb, trb, _ = b.step(act)
        assert (ra, ta, tra) == (rb, tb, trb)
        if ta or tra:
            break


def test_different_seeds_differ_and_unseeded_envs_differ() -> None:
    env = vertiwheel.RockCrawlEnv(stage=2)
    o1, i1 = env.reset(seed=1)
    o2, i2 = env.reset(seed=2)
    assert not np.array_equal(i1["start"], i2["start"])
    u1 = vertiwheel.RockCrawlEnv(stage=2).reset()[1]["start"]
    u2 = vertiwheel.RockCrawlEnv(stage=2).reset()[1]["start"]
    assert not np.array_equal(u1, u2)
