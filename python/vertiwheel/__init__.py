"""Vertiwheel: a 1/10-scale rock crawler on vertically challenging terrain, as a
Gymnasium environment built from the Rust core.

Importing the package registers ``vertiwheel/RockCrawl-v0`` with Gymnasium::

    import gymnasium as gym
    import vertiwheel  # noqa: F401  (registers the env)

    env = gym.make("vertiwheel/RockCrawl-v0", stage=2, terrain="generated")
    venv = gym.make_vec("vertiwheel/RockCrawl-v0", num_envs=8,
                        vectorization_mode="vector_entry_point")

``obs_mode="latent"`` (both envs) returns the paper's observation, the frozen SWAE latent
with heading error and speed, encoded in Rust. ``vertiwheel.Policy()`` loads the bundled
trained policy (or any ``vw train`` export) and maps the env's observations to actions,
one episode at a time. ``vertiwheel.curriculum`` is ``vw train``'s curriculum for other
trainers, and ``vertiwheel.rllib`` (needs ``ray[rllib]`` and torch; not imported here)
runs RLlib's PPO on the env (docs/SCALE_OUT.md).

Errors from the core are Python exceptions, all subclasses of ``VertiwheelError``:
``ConfigError`` (a ``ValueError``), ``ActionError`` (a ``ValueError``),
``ObservationError`` (a ``ValueError``), ``AssetError`` (a ``FileNotFoundError``) and
``ResetNeeded`` (a ``RuntimeError``).
"""

from __future__ import annotations

import gymnasium

from . import _core
from ._core import (
    ActionError,
    AssetError,
    ConfigError,
    ObservationError,
    ResetNeeded,
    VertiwheelError,
    default_config_toml,
    terrain_presets,
)
from .env import RockCrawlEnv
from .policy import Policy
from .vector import RockCrawlVectorEnv

__version__: str = _core.__version__

#: The Gymnasium id this package registers.
ENV_ID = "vertiwheel/RockCrawl-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="vertiwheel.env:RockCrawlEnv",
        vector_entry_point="vertiwheel.vector:RockCrawlVectorEnv",
        nondeterministic=False,
        # The env truncates itself at its time limit (episode_seconds, 150 steps of 0.1 s).
        max_episode_steps=None,
    )

__all__ = [
    "ENV_ID",
    "ActionError",
    "AssetError",
    "ConfigError",
    "ObservationError",
    "Policy",
    "ResetNeeded",
    "RockCrawlEnv",
    "RockCrawlVectorEnv",
    "VertiwheelError",
    "default_config_toml",
    "terrain_presets",
]
