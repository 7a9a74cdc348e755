"""Helpers shared by the single and the vector environment."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping, Optional, Tuple, Union

import numpy as np
from gymnasium import spaces

from . import _core

PathLike = Union[str, "os.PathLike[str]"]

#: The data directory shipped inside the package (scan 19, see assets/README.md).
BUNDLED_ASSETS = Path(__file__).resolve().parent / "assets"

#: Largest seed the Rust core accepts (u64).
MAX_SEED = 2**64 - 1


def resolve_assets(assets: Optional[PathLike]) -> Optional[str]:
    """The asset directory handed to the Rust core.

    Order: the ``assets=`` keyword, ``$VW_ASSET_DIR`` (read by the core itself), the
    package's bundled copy, then the core's own fallback (the checkout it was built in).
    """
    if assets is not None:
        path = Path(assets)
        if not path.is_dir():
            raise _core.AssetError(f"assets={str(assets)!r} is not a directory")
        return str(path)
    if os.environ.get("VW_ASSET_DIR"):
        return None
    if (BUNDLED_ASSETS / "terrain" / "testbed" / "scan_19.bmp").is_file():
        return str(BUNDLED_ASSETS)
    return None


def read_config(config: Optional[PathLike]) -> Optional[str]:
    """The TOML text of an ``EnvConfig`` file (``vw eval --env-config`` format)."""
    if config is None:
        return None
    path = Path(config)
    if not path.is_file():
        raise _core.AssetError(f"config file {str(config)!r} does not exist")
    return path.read_text(encoding="utf-8")


def check_stage(stage: Optional[int]) -> Optional[int]:
    """Stage must be an int (the core checks its range)."""
    if stage is None:
        return None
    if isinstance(stage, bool) or not isinstance(stage, (int, np.integer)):
        raise _core.ConfigError(f"stage must be an integer 1-4, got {stage!r}")
    return int(stage)


def check_seed(seed: Any, what: str = "seed") -> Optional[int]:
    """A seed for the Rust core: None or an int in [0, 2**64)."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise _core.ConfigError(f"{what} must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    if not 0 <= seed <= MAX_SEED:
        raise _core.ConfigError(f"{what} must be in [0, 2**64), got {seed}")
    return seed


def observation_space(bounds: Mapping[str, Any]) -> spaces.Dict:
    """The single-env observation space from the core's bounds."""
    n = int(bounds["crop_size"])

    def box(key: str, shape: tuple) -> spaces.Box:
        lo, hi = bounds[key]
        return spaces.Box(low=np.float32(lo), high=np.float32(hi), shape=shape, dtype=np.float32)

    return spaces.Dict(
        {
            "crop": box("crop", (n, n)),
            "heading_error": box("heading_error", (1,)),
            "speed": box("speed", (1,)),
        }
    )


def env_observation_space(
    bounds: Mapping[str, Any], latent: Optional[Tuple[np.ndarray, np.ndarray]]
) -> spaces.Space:
    """The single-env space: the ``Dict`` (``latent`` None) or the latent row's ``Box``
    (``(low, high)`` from the core: the standardised latent unbounded, then heading error
    and speed with their bounds)."""
    if latent is None:
        return observation_space(bounds)
    low, high = latent
    return spaces.Box(low=low, high=high, shape=low.shape, dtype=np.float32)


def latent_policy_path(latent_policy: Optional[PathLike]) -> Optional[str]:
    """The policy directory whose encoder the latent mode uses (None: the bundled one)."""
    if latent_policy is None:
        return None
    path = Path(latent_policy)
    if not path.is_dir():
        raise _core.AssetError(f"latent_policy={str(latent_policy)!r} is not a directory")
    return str(path)


def action_space() -> spaces.Box:
    """``Box(-1, 1, (2,), float32)``: ``[speed, steering]``."""
    return spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)


def reset_options(options: Optional[Mapping[str, Any]]) -> dict:
    """``options={"start": (x, y, yaw), "goal": (x, y)}`` fixes the task."""
    if not options:
        return {}
    unknown = set(options) - {"start", "goal"}
    if unknown:
        raise _core.ConfigError(
            f"unknown reset options {sorted(unknown)}: supported are 'start' (x, y, yaw) and 'goal' (x, y)"
        )
    out = {}
    if options.get("start") is not None:
        out["start"] = tuple(float(v) for v in options["start"])
    if options.get("goal") is not None:
        out["goal"] = tuple(float(v) for v in options["goal"])
    return out
