"""Stable-Baselines3 PPO trains on the env unchanged (examples/train_sb3.py, tiny budget)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "train_sb3.py"

missing = [m for m in ("torch", "stable_baselines3") if importlib.util.find_spec(m) is None]


@pytest.mark.skipif(
    bool(missing),
    reason=f"SB3 smoke test needs {' and '.join(missing)} (pip install stable-baselines3 torch); "
    "CI does not install torch",
)
def test_sb3_ppo_trains_a_few_thousand_steps() -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--timesteps", "2048", "--n-envs", "2", "--n-steps", "256"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    print(out.stdout[-4000:])
    print(out.stderr[-4000:], file=sys.stderr)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "SB3 PPO OK" in out.stdout
    assert "trained 2048 steps" in out.stdout


def test_sb3_env_checker_if_available() -> None:
    """SB3's own checker accepts the env (skipped without SB3)."""
    pytest.importorskip("stable_baselines3", reason="stable_baselines3 not installed")
    import gymnasium as gym
    from stable_baselines3.common.env_checker import check_env

    import vertiwheel

    check_env(gym.make(vertiwheel.ENV_ID, stage=1), warn=True)
