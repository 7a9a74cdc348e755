"""The native vector env: N RockCrawl-v0 envs stepped in parallel in Rust."""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from ._common import (
    PathLike,
    action_space,
    check_seed,
    check_stage,
    env_observation_space,
    latent_policy_path,
    read_config,
    resolve_assets,
)

Obs = Union[Dict[str, np.ndarray], np.ndarray]

_AUTORESET = {"same_step": AutoresetMode.SAME_STEP, "next_step": AutoresetMode.NEXT_STEP}


class RockCrawlVectorEnv(VectorEnv):
    """``num_envs`` RockCrawl-v0 environments on one shared terrain, stepped together by
    the Rust ``vw_env::VecEnv`` on all cores (rayon) with the GIL released.

    Observations are batched numpy arrays built from the Rust buffers (one ``memcpy``
    per crop, no Python object per element): ``crop`` ``(n, 64, 64)``, ``heading_error``
    and ``speed`` ``(n, 1)``, all float32; with ``obs_mode="latent"`` one ``(n, 66)``
    float32 array of the paper's rows (see ``RockCrawlEnv``), encoded in Rust on the
    same threads. Actions: ``(n, 2)`` (any float dtype; cast to float32); a wrong shape
    or a NaN raises ``ActionError``.

    Autoreset (``metadata["autoreset_mode"]``), by default ``AutoresetMode.SAME_STEP``:
    an environment that terminates or truncates is reset inside the same ``step``: the
    returned observation is the new episode's first, the finished episode's last is in
    ``info["final_obs"][i]`` (an object array, None where not finished, mask
    ``info["_final_obs"]``) and its step info in ``info["final_info"]`` (a dict of
    arrays, masks ``info["final_info"]["_<key>"]``, and ``info["_final_info"]``). Rewards,
    ``terminated`` and ``truncated`` belong to the step that was taken.
    ``autoreset_mode="next_step"`` (Gymnasium's ``NEXT_STEP``, what RLlib's env runner
    expects): the finishing step returns the last observation itself, and that
    environment's next ``step`` ignores its action and returns the new episode's first
    observation with reward 0, no flags and a zero-reward info. Both modes play the same
    episodes from the same seed.

    ``info`` holds, for every environment, the per-step keys of ``RockCrawlEnv`` as
    ``(n,)`` arrays (``position`` ``(n, 3)``, ``termination`` an object array) and
    ``stage`` (the curriculum stage the step was taken on), each with an all-True
    ``_<key>`` mask. One difference from Gymnasium's ``SyncVectorEnv`` in
    same-step mode: for an environment that just finished, these top-level entries are
    the info of the step it took (what ``final_info`` holds too), not of its reset.

    Seeding: ``reset(seed=s)`` seeds environment ``i`` with ``s + i`` (a list of seeds
    must be exactly that, ``[s, s + 1, ...]``); environment ``i`` then reproduces
    ``RockCrawlEnv`` ``reset(seed=s + i)``. Later autoresets continue each one's stream.

    Curriculum: ``set_stage(k)`` moves every environment to stage ``k`` (see there).

    Threads: ``num_threads=None`` steps on rayon's global pool (every core, or
    ``RAYON_NUM_THREADS`` when set before the first env is made); ``num_threads=k`` gives
    this env a pool of its own with ``k`` threads, for sharing a machine with other
    processes (one per RLlib env runner, say).
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.SAME_STEP,
    }

    def __init__(
        self,
        num_envs: int = 8,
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
        num_threads: Optional[int] = None,
        autoreset_mode: str = "same_step",
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise _core.ConfigError(f"num_envs must be a positive integer, got {num_envs!r}")
        if num_threads is not None and (
            isinstance(num_threads, bool)
            or not isinstance(num_threads, (int, np.integer))
            or num_threads < 1
        ):
            raise _core.ConfigError(
                f"num_threads must be a positive integer or None (all cores), got {num_threads!r}"
            )
        if autoreset_mode not in _AUTORESET:
            raise _core.ConfigError(
                f"unknown autoreset_mode {autoreset_mode!r}: use 'same_step' or 'next_step'"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _core.ConfigError(
                f"render_mode must be None or 'rgb_array', got {render_mode!r}"
            )
        self._core = _core.VecEnv(
            int(num_envs),
            stage=check_stage(stage),
            terrain=terrain,
            terrain_seed=check_seed(terrain_seed, "terrain_seed"),
            episode_seconds=None if episode_seconds is None else float(episode_seconds),
            config_toml=read_config(config),
            assets=resolve_assets(assets),
            obs_mode=str(obs_mode),
            latent_policy=latent_policy_path(latent_policy),
            num_threads=None if num_threads is None else int(num_threads),
            autoreset_mode=autoreset_mode,
        )
        self.metadata = {**self.metadata, "autoreset_mode": _AUTORESET[autoreset_mode]}
        self.num_envs = int(num_envs)
        self.obs_mode = str(obs_mode)
        self.render_mode = render_mode
        self.pixels_per_metre = float(pixels_per_metre)
        self.single_observation_space = env_observation_space(
            self._core.observation_bounds(), self._core.latent_bounds()
        )
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rust_seeded = False
        self._all = np.ones(self.num_envs, dtype=np.bool_)
        # next_step: the envs whose next step is a reset (not a transition).
        self._resetting = np.zeros(self.num_envs, dtype=np.bool_)
        self._transitions = 0

    @property
    def max_steps(self) -> int:
        """Control steps per episode (the truncation limit)."""
        return self._core.max_steps

    @property
    def stage(self) -> int:
        """The curriculum stage the environments drive on (after a pending ``set_stage``
        took effect)."""
        return self._core.stage

    @property
    def num_threads(self) -> Optional[int]:
        """Threads of this env's own pool, None on the global pool."""
        return self._core.num_threads

    @property
    def transitions(self) -> int:
        """Environment transitions stepped since construction, over all environments
        (a ``next_step`` reset step is not one)."""
        return self._transitions

    def set_stage(self, stage: int) -> None:
        """Moves every environment to curriculum stage ``stage`` (1-4) at the next
        ``step`` (or ``reset``): that step is still taken on the old stage, every episode
        still running ends there as truncated, and the new stage's first episodes are
        seeded from this env's ``np_random`` (so from the ``reset`` seed). The new
        terrain is built here; a bad stage raises ``ConfigError`` here."""
        stage = check_stage(stage)
        if stage is None:
            raise _core.ConfigError("stage must be an integer 1-4, got None")
        self._core.set_stage(stage, int(self.np_random.integers(0, 2**63)))

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[int]]] = None,
        options: Optional[Dict[str, Any]] = None,
    ) -> Tuple[Obs, Dict[str, Any]]:
        if options:
            raise _core.ConfigError(
                "RockCrawlVectorEnv.reset takes no options (fixed tasks are a single-env option)"
            )
        if seed is not None and not isinstance(seed, (int, np.integer)):
            seeds = [check_seed(s) for s in seed]
            if len(seeds) != self.num_envs or any(
                s is None or s != seeds[0] + i for i, s in enumerate(seeds)
            ):
                raise _core.ConfigError(
                    "a list of seeds must be [s, s + 1, ..., s + num_envs - 1] (environment i "
                    f"is seeded with s + i); got {list(seed)!r}"
                )
            seed = seeds[0]
        rust_seed = check_seed(seed)
        super().reset(seed=rust_seed)
        if rust_seed is None and not self._rust_seeded:
            rust_seed = int(self.np_random.integers(0, 2**63))
        obs = self._core.reset(rust_seed)
        self._rust_seeded = True
        self._resetting[:] = False
        return self._obs(obs), {}

    def step(
        self, actions: Any
    ) -> Tuple[Obs, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        a = np.ascontiguousarray(actions, dtype=np.float32)
        if a.shape != (self.num_envs, 2):
            raise _core.ActionError(
                f"actions must have shape ({self.num_envs}, 2), got shape {a.shape}"
            )
        # The stage this step is taken on (a pending set_stage applies after it).
        stage = self._core.stage
        obs, rewards, terminated, truncated, raw, done_idx, final = self._core.step(a)
        raw["stage"] = np.full(self.num_envs, stage, dtype=np.int64)
        self._transitions += int(self.num_envs - np.count_nonzero(self._resetting))
        if self._core.autoreset_mode == "next_step":
            self._resetting = terminated | truncated
        info: Dict[str, Any] = {}
        for key, value in raw.items():
            if key == "termination":
                column = np.empty(self.num_envs, dtype=object)
                column[:] = value
                value = column
            info[key] = value
            info[f"_{key}"] = self._all.copy()
        if len(done_idx):
            done = np.zeros(self.num_envs, dtype=np.bool_)
            done[done_idx] = True
            final_obs = np.full(self.num_envs, None, dtype=object)
            for j, i in enumerate(done_idx):
                final_obs[i] = self._final(final, j)
            final_info: Dict[str, Any] = {}
            for key, value in raw.items():
                final_info[key] = info[key]
                final_info[f"_{key}"] = done
            info["final_obs"], info["_final_obs"] = final_obs, done
            info["final_info"], info["_final_info"] = final_info, done.copy()
        return (
            self._obs(obs),
            rewards.astype(np.float64),
            terminated,
            truncated,
            info,
        )

    def render(self) -> Optional[Tuple[np.ndarray, ...]]:
        if self.render_mode != "rgb_array":
            return None
        return tuple(self._core.render(i, self.pixels_per_metre) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        pass

    def _obs(self, obs: Any) -> Obs:
        """The core's batch as the mode returns it (latent rows are one array)."""
        if self.obs_mode == "latent":
            return obs
        return _obs(*obs)

    def _final(self, final: Any, j: int) -> Any:
        """Row ``j`` of the core's final-observation batch, as one env's observation."""
        if self.obs_mode == "latent":
            return final[j]
        fcrops, fheading, fspeed = final
        return {
            "crop": fcrops[j],
            "heading_error": fheading[j : j + 1],
            "speed": fspeed[j : j + 1],
        }


def _obs(crops: np.ndarray, heading: np.ndarray, speed: np.ndarray) -> Dict[str, np.ndarray]:
    return {
        "crop": crops,
        "heading_error": heading[:, None],
        "speed": speed[:, None],
    }


__all__: List[str] = ["RockCrawlVectorEnv"]
