"""vertiwheel.Policy: the bundled trained policies (rl, the end-to-end learner, and
rl_residual) drive the Python env, deterministically, each under its own name only, and
bad policies or observations raise clear errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import vertiwheel
from vertiwheel._common import BUNDLED_ASSETS


def run_episode(policy: vertiwheel.Policy, stage: int, seed: int, config=None):
    env = vertiwheel.RockCrawlEnv(stage=stage, config=config)
    obs, _ = env.reset(seed=seed)
    policy.reset()
    actions = []
    while True:
        a = policy.act(obs)
        actions.append(a)
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            return info, np.array(actions)


LEARNERS = ("rl", "rl_residual")
DIRS = {"rl": "policy", "rl_residual": "policy_residual"}


@pytest.fixture(scope="module")
def policy() -> vertiwheel.Policy:
    """The residual: its scores are the ones these driving tests check."""
    return vertiwheel.Policy(learner="rl_residual")


@pytest.mark.parametrize("learner", LEARNERS)
def test_each_bundled_policy_loads_under_its_name_only(learner: str) -> None:
    p = vertiwheel.Policy(learner=learner)
    assert p.learner == learner and Path(p.path).name == DIRS[learner]
    info, actions = run_episode(p, stage=1, seed=0)
    assert actions.dtype == np.float32 and np.all(np.isfinite(actions))
    other = next(name for name in LEARNERS if name != learner)
    with pytest.raises(vertiwheel.ConfigError, match=f"`{learner}` policy, not `{other}`"):
        vertiwheel.Policy(p.path, learner=other)


def test_default_policy_is_the_end_to_end_learner() -> None:
    assert vertiwheel.Policy().learner == "rl"
    with pytest.raises(vertiwheel.ConfigError, match="unknown learner"):
        vertiwheel.Policy(learner="ppo")


def test_bundled_policy_reaches_stage_one_goals(policy: vertiwheel.Policy) -> None:
    """Table I's rl_residual scores 25 of 25 on stage 1; here 5 env-sampled tasks."""
    assert policy.crop_size == 64 and not policy.needs_tilt
    goals = 0
    for seed in range(5):
        info, actions = run_episode(policy, stage=1, seed=seed)
        assert actions.dtype == np.float32 and actions.shape[1] == 2
        assert np.all(np.abs(actions) <= 1.0)
        goals += info["termination"] == "goal"
    assert goals >= 4


def test_policy_beats_standing_still_on_stage_three(policy: vertiwheel.Policy, tmp_path: Path) -> None:
    """Standing still reaches no goal; the residual reaches most (Table I: 21 of 25). On
    the physics it was trained on, the old default (`profile = "reference"`, its
    resolved_config.toml): the converged default climbs less."""
    config = tmp_path / "env.toml"
    config.write_text('[sim]\nprofile = "reference"\n')
    goals = 0
    for seed in range(100, 104):
        env = vertiwheel.RockCrawlEnv(stage=3, config=config)
        _, start = env.reset(seed=seed)
        while True:
            _, _, terminated, truncated, still = env.step(np.zeros(2, dtype=np.float32))
            if terminated or truncated:
                break
        assert still["termination"] != "goal"
        assert abs(still["distance_to_goal"] - start["distance_to_goal"]) < 0.05
        info, _ = run_episode(policy, stage=3, seed=seed, config=config)
        goals += info["termination"] == "goal"
    assert goals >= 3


def test_same_seed_same_actions_after_reset(policy: vertiwheel.Policy) -> None:
    _, a = run_episode(policy, stage=2, seed=7)
    _, b = run_episode(policy, stage=2, seed=7)
    assert a.shape == b.shape and np.array_equal(a, b)


@pytest.mark.parametrize("learner", LEARNERS)
def test_loads_a_policy_directory_by_path(tmp_path: Path, learner: str) -> None:
    copy = tmp_path / "best"
    shutil.copytree(BUNDLED_ASSETS / DIRS[learner], copy)
    p = vertiwheel.Policy(copy, learner=learner)
    assert Path(p.path) == copy
    _, a = run_episode(p, stage=1, seed=3)
    _, b = run_episode(vertiwheel.Policy(learner=learner), stage=1, seed=3)
    assert np.array_equal(a, b)


def test_missing_policy_directory_is_an_asset_error(tmp_path: Path) -> None:
    with pytest.raises(vertiwheel.AssetError, match="does not exist"):
        vertiwheel.Policy(tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError):
        vertiwheel.Policy(assets=tmp_path / "nowhere")


def test_truncated_model_is_a_clear_error(tmp_path: Path) -> None:
    copy = tmp_path / "best"
    shutil.copytree(BUNDLED_ASSETS / "policy", copy)
    model = copy / "model.bpk"
    model.write_bytes(model.read_bytes()[:1000])
    with pytest.raises(vertiwheel.VertiwheelError, match="checkpoint|model"):
        vertiwheel.Policy(copy)


def test_policy_without_its_encoder_is_an_asset_error(tmp_path: Path) -> None:
    (tmp_path / "assets").mkdir()
    shutil.copytree(BUNDLED_ASSETS / "policy", tmp_path / "assets" / "policy")
    with pytest.raises(vertiwheel.AssetError):
        vertiwheel.Policy(assets=tmp_path / "assets")


def test_bad_observations_are_observation_errors(policy: vertiwheel.Policy) -> None:
    env = vertiwheel.RockCrawlEnv(stage=1)
    obs, _ = env.reset(seed=0)
    policy.reset()
    bad = [
        {**obs, "crop": obs["crop"][:32]},
        {**obs, "crop": obs["crop"].reshape(-1)},
        {**obs, "heading_error": np.array([np.nan], dtype=np.float32)},
        {**obs, "speed": np.array([np.inf], dtype=np.float32)},
        {**obs, "crop": np.full((64, 64), np.nan, dtype=np.float32)},
        {"crop": obs["crop"], "speed": obs["speed"]},
    ]
    for o in bad:
        with pytest.raises(vertiwheel.ObservationError):
            policy.act(o)
        with pytest.raises(ValueError):
            policy.act(o)
    # A bad observation leaves the policy usable.
    assert policy.act(obs).shape == (2,)
