"""Shared fixtures of the vertiwheel tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vertiwheel  # noqa: F401  (registers the env)

REPO = Path(__file__).resolve().parents[2]
FIXTURES = Path(__file__).resolve().parent / "fixtures"


def fnv1a(crop: np.ndarray) -> str:
    """64-bit FNV-1a of the crop's little-endian f32 bytes (as the Rust example)."""
    h = 0xCBF29CE484222325
    for b in np.ascontiguousarray(crop, dtype="<f4").tobytes():
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def run_outside_repo(code: str, cwd: Path) -> str:
    """Runs ``code`` in a fresh interpreter in ``cwd`` (no ``assets/`` there) without
    ``VW_ASSET_DIR``, as an installed package is used; returns its stdout."""
    env = {k: v for k, v in os.environ.items() if k != "VW_ASSET_DIR"}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, check=True
    )
    return out.stdout


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO
