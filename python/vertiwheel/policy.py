"""The trained policy, to drive the env (or a robot) from Python."""

from __future__ import annotations

from typing import Any, Mapping, Optional

import numpy as np

from . import _core
from ._common import PathLike, resolve_assets


def _scalar(obs: Mapping[str, Any], key: str) -> float:
    a = np.asarray(obs[key], dtype=np.float32).reshape(-1)
    if a.shape != (1,):
        raise _core.ObservationError(f"obs[{key!r}] must hold one value, got shape {a.shape}")
    return float(a[0])


def _core_args(obs: Mapping[str, Any]) -> tuple[np.ndarray, float, float]:
    """``(crop, heading_error, speed)`` of a ``RockCrawlEnv`` observation, checked."""
    for key in ("crop", "heading_error", "speed"):
        if key not in obs:
            raise _core.ObservationError(f"the observation has no {key!r}")
    crop = np.ascontiguousarray(obs["crop"], dtype=np.float32)
    if crop.ndim != 2:
        raise _core.ObservationError(f"obs['crop'] must be 2-D, got shape {crop.shape}")
    return crop, _scalar(obs, "heading_error"), _scalar(obs, "speed")


class Policy:
    """A trained Vertiwheel policy: the frozen SWAE encoder of the elevation crop, the
    observation normaliser and the actor's mean (no exploration noise). ``learner="rl"``
    (the default) is the paper's end-to-end learner, the network alone;
    ``learner="rl_residual"`` is a learned correction over the optimistic planner with
    scripted stuck recovery, which runs inside the policy.

    Deterministic: the same observations after ``reset()`` give the same actions. One
    episode at a time (the prior keeps per-episode state): call ``reset()`` at each new
    episode, and use one ``Policy`` per environment.

    ::

        import vertiwheel
        env = vertiwheel.RockCrawlEnv(stage=3)
        policy = vertiwheel.Policy()          # the bundled end-to-end policy (rl)
        obs, info = env.reset(seed=0)
        policy.reset()
        while True:
            obs, reward, terminated, truncated, info = env.step(policy.act(obs))
            if terminated or truncated:
                break

    Args:
        path: an exported policy (``<run>/best``) or checkpoint directory written by ``vw
            train``; default the learner's bundled policy, ``<assets>/policy`` (``rl``) or
            ``<assets>/policy_residual`` (``rl_residual``).
        assets: the data directory holding ``swae/`` (the encoder the policy was trained
            on, checked by checksum) and, by default, the bundled policies. Default
            ``$VW_ASSET_DIR``, else the package's copy.
        learner: ``"rl"`` or ``"rl_residual"``; a policy of the other learner is refused
            (``ConfigError``).

    Raises:
        AssetError: a directory or file that does not exist or cannot be read.
        VertiwheelError: a policy that is corrupted, or was trained on another encoder.
    """

    def __init__(
        self,
        path: Optional[PathLike] = None,
        *,
        assets: Optional[PathLike] = None,
        learner: str = "rl",
    ):
        self._core = _core.Policy(
            None if path is None else str(path), resolve_assets(assets), learner
        )

    @property
    def learner(self) -> str:
        """Which learner it is: ``"rl"`` or ``"rl_residual"``."""
        return self._core.learner

    @property
    def path(self) -> str:
        """The directory the policy was loaded from."""
        return self._core.path

    @property
    def crop_size(self) -> int:
        """Cells per side of the elevation crop it takes (64 for the bundled policy)."""
        return self._core.crop_size

    @property
    def needs_tilt(self) -> bool:
        """Whether ``act`` needs ``roll`` and ``pitch`` (a policy trained with
        ``experimental.tilt_input``; the bundled one does not)."""
        return self._core.needs_tilt

    def reset(self) -> None:
        """Starts a new episode (an ``rl_residual`` prior's stuck-recovery state starts
        afresh)."""
        self._core.reset()

    def act(
        self,
        obs: Mapping[str, Any],
        *,
        roll: Optional[float] = None,
        pitch: Optional[float] = None,
    ) -> np.ndarray:
        """The action ``[speed, steering]`` (float32, each in [-1, 1]) for one observation
        of ``RockCrawlEnv`` (a dict with ``crop`` (n, n), ``heading_error`` and ``speed``).

        ``roll`` and ``pitch`` (rad, ``info["roll"]`` / ``info["pitch"]`` or the robot's
        IMU) only when ``needs_tilt``.

        Raises:
            ObservationError: a missing key, a crop of the wrong shape, a non-finite value.
        """
        return self._core.act(
            *_core_args(obs),
            None if roll is None else float(roll),
            None if pitch is None else float(pitch),
        )

    def features(
        self,
        obs: Mapping[str, Any],
        *,
        roll: Optional[float] = None,
        pitch: Optional[float] = None,
    ) -> np.ndarray:
        """The policy's input row for one ``RockCrawlEnv`` observation, before its
        observation normaliser (``vw_policy::FeatureExtractor``): for ``rl`` the 66
        values ``[SWAE latent, heading_error, speed]`` that ``obs_mode="latent"``
        returns. An ``rl_residual`` row also holds the prior's action, whose controller
        steps as in ``act``.

        Raises:
            ObservationError: as ``act``.
        """
        return self._core.features(
            *_core_args(obs),
            0.0 if roll is None else float(roll),
            0.0 if pitch is None else float(pitch),
        )

    def __repr__(self) -> str:
        return f"Policy(path={self.path!r}, learner={self.learner!r})"
