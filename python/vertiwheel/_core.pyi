"""Type stubs of the native module ``vertiwheel._core`` (python/src/*.rs)."""

from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
ENV_ID: str

class VertiwheelError(RuntimeError):
    """Base class of every error raised by vertiwheel."""

class ConfigError(VertiwheelError, ValueError):
    """An invalid environment configuration (stage, terrain, config value)."""

class ActionError(VertiwheelError, ValueError):
    """An invalid action: not finite, or the wrong shape."""

class ObservationError(VertiwheelError, ValueError):
    """An observation a policy cannot act on: wrong crop shape, or not finite."""

class AssetError(VertiwheelError, FileNotFoundError):
    """A data file (terrain scan, config file, policy) that cannot be read."""

class ResetNeeded(VertiwheelError, RuntimeError):
    """step() called before reset() or after the episode ended."""

F32 = npt.NDArray[np.float32]
Obs = Tuple[F32, float, float]
Batch = Tuple[F32, F32, F32]
# obs_mode="latent" gives a (66,) row for one env and an (n, 66) array for a batch.
AnyObs = Union[Obs, F32]
AnyBatch = Union[Batch, F32]

def default_asset_dir() -> str: ...
def terrain_presets() -> List[str]: ...
def default_config_toml() -> str: ...

class Env:
    def __init__(
        self,
        stage: Optional[int] = None,
        terrain: Optional[str] = None,
        terrain_seed: Optional[int] = None,
        episode_seconds: Optional[float] = None,
        config_toml: Optional[str] = None,
        assets: Optional[str] = None,
        obs_mode: str = "dict",
        latent_policy: Optional[str] = None,
    ) -> None: ...
    def reset(
        self,
        seed: Optional[int] = None,
        start: Optional[Tuple[float, float, float]] = None,
        goal: Optional[Tuple[float, float]] = None,
    ) -> Tuple[AnyObs, Dict[str, Any]]: ...
    def step(self, speed: float, steering: float) -> Tuple[AnyObs, float, bool, bool, Dict[str, Any]]: ...
    def observation_bounds(self) -> Dict[str, Any]: ...
    def latent_bounds(self) -> Optional[Tuple[F32, F32]]: ...
    def render(self, pixels_per_metre: float = 200.0) -> npt.NDArray[np.uint8]: ...
    def task(self) -> Optional[Tuple[Tuple[float, float, float], Tuple[float, float]]]: ...
    def terrain(self) -> Tuple[F32, Tuple[float, float]]: ...
    def config_toml(self) -> str: ...
    def rust_check(self, seed: int = 0, steps: int = 60) -> str: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def stage(self) -> int: ...

class VecEnv:
    def __init__(
        self,
        num_envs: int,
        stage: Optional[int] = None,
        terrain: Optional[str] = None,
        terrain_seed: Optional[int] = None,
        episode_seconds: Optional[float] = None,
        config_toml: Optional[str] = None,
        assets: Optional[str] = None,
        obs_mode: str = "dict",
        latent_policy: Optional[str] = None,
        num_threads: Optional[int] = None,
        autoreset_mode: str = "same_step",
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def stage(self) -> int: ...
    @property
    def num_threads(self) -> Optional[int]: ...
    @property
    def autoreset_mode(self) -> str: ...
    def set_stage(self, stage: int, seed: int) -> None: ...
    def reset(self, seed: Optional[int] = None) -> AnyBatch: ...
    def step(
        self, actions: F32
    ) -> Tuple[
        AnyBatch,
        F32,
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        Dict[str, Any],
        npt.NDArray[np.int64],
        AnyBatch,
    ]: ...
    def observation_bounds(self) -> Dict[str, Any]: ...
    def latent_bounds(self) -> Optional[Tuple[F32, F32]]: ...
    def render(self, index: int = 0, pixels_per_metre: float = 200.0) -> npt.NDArray[np.uint8]: ...

class Policy:
    def __init__(
        self, path: Optional[str] = None, assets: Optional[str] = None, learner: str = "rl"
    ) -> None: ...
    def reset(self) -> None: ...
    def act(
        self,
        crop: F32,
        heading_error: float,
        speed: float,
        roll: Optional[float] = None,
        pitch: Optional[float] = None,
    ) -> F32: ...
    def features(
        self, crop: F32, heading_error: float, speed: float, roll: float = 0.0, pitch: float = 0.0
    ) -> F32: ...
    @property
    def crop_size(self) -> int: ...
    @property
    def needs_tilt(self) -> bool: ...
    @property
    def path(self) -> str: ...
    @property
    def learner(self) -> str: ...
