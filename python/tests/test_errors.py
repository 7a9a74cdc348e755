"""Bad input raises a clear Python exception, never crashes the interpreter."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vertiwheel
from vertiwheel import ActionError, AssetError, ConfigError, ResetNeeded, VertiwheelError


@pytest.mark.parametrize("stage", [0, 5, -1, 100])
def test_bad_stage(stage: int) -> None:
    with pytest.raises(ConfigError, match="stage") as e:
        gym.make(vertiwheel.ENV_ID, stage=stage)
    assert isinstance(e.value, ValueError) and isinstance(e.value, VertiwheelError)


def test_stage_of_the_wrong_type() -> None:
    with pytest.raises(ValueError, match="stage must be an integer"):
        vertiwheel.RockCrawlEnv(stage="two")  # type: ignore[arg-type]


def test_unknown_terrain() -> None:
    with pytest.raises(ConfigError, match='unknown terrain "moon".*generated'):
        vertiwheel.RockCrawlEnv(terrain="moon")


def test_missing_scan(tmp_path) -> None:
    """Real-scan terrains with an asset directory that lacks the scan."""
    with pytest.raises(AssetError, match="scan_19.bmp.*assets=") as e:
        vertiwheel.RockCrawlEnv(terrain="scan_patches", assets=tmp_path)
    assert isinstance(e.value, FileNotFoundError)
    with pytest.raises(AssetError, match="is not a directory"):
        vertiwheel.RockCrawlEnv(terrain="real_scan", assets=tmp_path / "nowhere")


def test_missing_preset_file(tmp_path) -> None:
    with pytest.raises(FileNotFoundError):
        vertiwheel.RockCrawlEnv(terrain=str(tmp_path / "nope.toml"))


def test_bad_config_values(tmp_path) -> None:
    with pytest.raises(ConfigError, match="episode_seconds"):
        vertiwheel.RockCrawlEnv(episode_seconds=-1.0)
    bad = tmp_path / "env.toml"
    bad.write_text("stage = 2\nno_such_key = 1\n")
    with pytest.raises(ConfigError, match="no_such_key"):
        vertiwheel.RockCrawlEnv(config=bad)
    with pytest.raises(AssetError, match="does not exist"):
        vertiwheel.RockCrawlEnv(config=tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match="render_mode"):
        vertiwheel.RockCrawlEnv(render_mode="human")


def test_config_file_is_used(tmp_path) -> None:
    cfg = tmp_path / "env.toml"
    cfg.write_text("stage = 3\nepisode_seconds = 1.0\n")
    env = vertiwheel.RockCrawlEnv(config=cfg)
    assert env.stage == 3 and env.max_steps == 10
    assert vertiwheel.RockCrawlEnv(config=cfg, stage=2).stage == 2


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, np.nan]])
def test_nan_action(bad) -> None:
    env = gym.make(vertiwheel.ENV_ID, stage=1)
    env.reset(seed=0)
    with pytest.raises(ActionError, match="finite"):
        env.unwrapped.step(np.array(bad, dtype=np.float32))
    # The episode is untouched: a valid action still works.
    env.unwrapped.step(np.array([0.5, 0.0], dtype=np.float32))


@pytest.mark.parametrize("shape", [(3,), (1,), (2, 1), (1, 2), ()])
def test_wrong_action_shape(shape) -> None:
    env = vertiwheel.RockCrawlEnv(stage=1)
    env.reset(seed=0)
    with pytest.raises(ActionError, match=r"shape \(2,\)"):
        env.step(np.zeros(shape, dtype=np.float32))


def test_out_of_range_action_is_clipped_not_an_error() -> None:
    env = vertiwheel.RockCrawlEnv(stage=1)
    env.reset(seed=0)
    env.step(np.array([5.0, -7.0]))


def test_step_before_reset_and_after_the_end() -> None:
    env = vertiwheel.RockCrawlEnv(stage=1, episode_seconds=0.3)
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    for _ in range(3):
        *_, terminated, truncated, _info = env.step(np.zeros(2))
    assert truncated
    with pytest.raises(RuntimeError, match="after the episode ended"):
        env.step(np.zeros(2))


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, "3"])
def test_bad_seed(seed) -> None:
    env = vertiwheel.RockCrawlEnv(stage=1)
    with pytest.raises(ConfigError, match="seed"):
        env.reset(seed=seed)


def test_bad_reset_options() -> None:
    env = vertiwheel.RockCrawlEnv(stage=1)
    with pytest.raises(ConfigError, match="unknown reset options"):
        env.reset(seed=0, options={"goal_xy": (0, 0)})
    with pytest.raises(ConfigError, match="both"):
        env.reset(seed=0, options={"goal": (0.0, 0.0)})


def test_vector_env_bad_input() -> None:
    with pytest.raises(ConfigError, match="num_envs"):
        vertiwheel.RockCrawlVectorEnv(num_envs=0)
    with pytest.raises(ConfigError, match="stage"):
        vertiwheel.RockCrawlVectorEnv(num_envs=2, stage=9)
    venv = vertiwheel.RockCrawlVectorEnv(num_envs=3, stage=1)
    venv.reset(seed=0)
    with pytest.raises(ActionError, match=r"shape \(3, 2\)"):
        venv.step(np.zeros((2, 2)))
    with pytest.raises(ActionError, match=r"shape \(3, 2\)"):
        venv.step(np.zeros(6))
    bad = np.zeros((3, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ActionError, match="finite"):
        venv.step(bad)
    with pytest.raises(ConfigError, match="list of seeds"):
        venv.reset(seed=[1, 5, 9])
    # Still usable after every error.
    venv.step(np.zeros((3, 2)))


def test_core_rejects_wrong_dtype_without_crashing() -> None:
    """The native layer on its own: a float64 array is a TypeError, not a crash."""
    core = vertiwheel._core.VecEnv(2, stage=1)
    core.reset(0)
    with pytest.raises(TypeError):
        core.step(np.zeros((2, 2), dtype=np.float64))
    with pytest.raises(ActionError):
        core.step(np.zeros((2, 3), dtype=np.float32))


@pytest.mark.parametrize(
    "start", [(float("nan"), 0.0, 0.0), (50.0, 0.0, 0.0)], ids=["nan", "off-map"]
)
def test_bad_start_in_reset_options(start) -> None:
    env = vertiwheel.RockCrawlEnv(stage=2)
    with pytest.raises(ConfigError, match="invalid spawn pose"):
        env.reset(seed=0, options={"start": start, "goal": (0.0, 0.0)})
    env.reset(seed=0)  # still usable
