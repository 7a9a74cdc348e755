"""``vertiwheel/RockCrawl-v0``: one environment, a Gymnasium ``Env`` over the Rust core."""

from __future__ import annotations

from typing import Any, Dict, Optional, SupportsFloat, Tuple, Union

import gymnasium as gym
import numpy as np

from . import _core
from ._common import (
    PathLike,
    action_space,
    check_seed,
    check_stage,
    env_observation_space,
    latent_policy_path,
    read_config,
    reset_options,
    resolve_assets,
)

Obs = Union[Dict[str, np.ndarray], np.ndarray]


class RockCrawlEnv(gym.Env):
    """Drive a 1/10-scale rock crawler to a goal 2-3 m away across rough terrain.

    Observation (``Dict``): ``crop`` the 64 x 64 elevation crop around the vehicle
    (float32, metres relative to the ground under it; row 0 ahead, column 0 left),
    ``heading_error`` (1,) the angle to the goal (rad, + = left), ``speed`` (1,) the speed
    along the heading (m/s). With ``obs_mode="latent"`` it is instead the paper's
    observation (docs/OBSERVATION.md): ``Box((66,), float32)`` holding the frozen SWAE
    latent of the crop (64 values, standardised, unbounded), then ``heading_error`` and
    ``speed``, encoded in Rust with the encoder the bundled ``rl`` policy was trained on.
    Action: ``Box(-1, 1, (2,))`` ``[speed, steering]``, clipped; NaN raises
    ``ActionError``.

    ``terminated`` on reaching the goal (0.3 m), rolling over or leaving the map;
    ``truncated`` at the 15 s time limit (the env truncates itself: no ``TimeLimit``
    wrapper is needed) or on a physics fault, which is the simulator's failure, not a
    state of the task (``termination`` then reads "fault: ..." and the observation is the
    last valid one). ``info`` holds every reward term
    (``reward_progress``, ``reward_stuck``, ``reward_rollover``, ``reward_timeout``,
    ``reward_goal``, ``reward_failure``, ``reward_tilt``, ``reward_action_rate``,
    ``reward_tilt_rate``; they sum to the reward),
    ``roll``, ``pitch``, ``success`` (and ``is_success``, for SB3), ``distance_to_goal``,
    ``progress``, ``time``, ``position`` and ``termination`` (None, "goal", "rolled_over",
    "off_map", "fault: ...").

    Args:
        stage: curriculum stage 1-4 (terrain roughness weight 0.25, 0.5, 0.75, 1.0);
            default 1 (or the config file's).
        terrain: default "generated" (or the config file's). "generated" (the boulder
            course), "scan_patches" (tiled patches of real scan 19), "real_scan" (the
            real scan 19 rock field), a built-in preset name or a path to a ``.toml``
            terrain preset.
        terrain_seed: another course of the same kind.
        episode_seconds: the time limit T (default 15).
        config: path to a full ``EnvConfig`` TOML file (as ``vw eval --env-config``);
            the keywords above override it.
        assets: data directory (default ``$VW_ASSET_DIR``, else the package's copy).
        render_mode: None or "rgb_array" (a top-down ``(H, W, 3)`` uint8 image).
        pixels_per_metre: render resolution (200: a 3.1 m course is 620 px wide).
        obs_mode: ``"dict"`` (default; crop, heading_error, speed) or ``"latent"`` (the
            66-value row above); anything else is a ``ConfigError``.
        latent_policy: with ``obs_mode="latent"``, a ``vw train`` policy directory whose
            encoder to use (checked against the checksum it recorded); default the
            bundled ``rl`` policy's (``<assets>/policy``, encoder ``<assets>/swae``).

    Seeding: ``reset(seed=s)`` gives exactly the Rust ``RockCrawlEnv::reset(Some(s))``
    episode; ``reset()`` continues the env's stream. The first reset without a seed draws
    one from ``self.np_random`` (so unseeded envs differ, as in Gymnasium).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        stage: Optional[int] = None,
        terrain: Optional[str] = None,
        *,
        terrain_seed: Optional[int] = None,
        episode_seconds: Optional[float] = None,
        config: Optional[PathLike] = None,
        assets: Optional[PathLike] = None,
        render_mode: Optional[str] = None,
        pixels_per_metre: float = 200.0,
        obs_mode: str = "dict",
        latent_policy: Optional[PathLike] = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _core.ConfigError(
                f"render_mode must be None or 'rgb_array', got {render_mode!r}"
            )
        config_toml = read_config(config)
        self._core = _core.Env(
            stage=check_stage(stage),
            terrain=terrain,
            terrain_seed=check_seed(terrain_seed, "terrain_seed"),
            episode_seconds=None if episode_seconds is None else float(episode_seconds),
            config_toml=config_toml,
            assets=resolve_assets(assets),
            obs_mode=str(obs_mode),
            latent_policy=latent_policy_path(latent_policy),
        )
        self.obs_mode = str(obs_mode)
        self.render_mode = render_mode
        self.pixels_per_metre = float(pixels_per_metre)
        self.observation_space = env_observation_space(
            self._core.observation_bounds(), self._core.latent_bounds()
        )
        self.action_space = action_space()
        self._rust_seeded = False

    @property
    def stage(self) -> int:
        """The curriculum stage."""
        return self._core.stage

    @property
    def max_steps(self) -> int:
        """Control steps per episode (the truncation limit)."""
        return self._core.max_steps

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Obs, Dict[str, Any]]:
        rust_seed = check_seed(seed)
        super().reset(seed=rust_seed)
        if rust_seed is None and not self._rust_seeded:
            rust_seed = int(self.np_random.integers(0, 2**63))
        kwargs = reset_options(options)
        obs, info = self._core.reset(rust_seed, **kwargs)
        self._rust_seeded = True
        return self._obs(obs), info

    def step(
        self, action: Any
    ) -> Tuple[Obs, SupportsFloat, bool, bool, Dict[str, Any]]:
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (2,):
            raise _core.ActionError(
                f"action must have shape (2,) ([speed, steering]), got shape {a.shape}"
            )
        obs, reward, terminated, truncated, info = self._core.step(float(a[0]), float(a[1]))
        return self._obs(obs), float(reward), terminated, truncated, info

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode != "rgb_array":
            if self.render_mode is None:
                gym.logger.warn(
                    "render() called without a render_mode: make the env with render_mode='rgb_array'"
                )
            return None
        return self._core.render(self.pixels_per_metre)

    def task(self) -> Optional[Tuple[Tuple[float, float, float], Tuple[float, float]]]:
        """The current task ``((x, y, yaw), (goal_x, goal_y))``, None before a reset."""
        return self._core.task()

    def terrain(self) -> Tuple[np.ndarray, Tuple[float, float]]:
        """The terrain heights ``(ny, nx)`` (row 0 = minimum y) and extent (m)."""
        return self._core.terrain()

    def config_toml(self) -> str:
        """The full environment configuration as TOML."""
        return self._core.config_toml()

    def _obs(self, obs: Any) -> Obs:
        """The core's observation as the mode returns it (the latent row is already an
        array)."""
        if self.obs_mode == "latent":
            return obs
        return _obs(*obs)


def _obs(crop: np.ndarray, heading: float, speed: float) -> Dict[str, np.ndarray]:
    return {
        "crop": crop,
        "heading_error": np.array([heading], dtype=np.float32),
        "speed": np.array([speed], dtype=np.float32),
    }
