"""Shared fixtures of the vertiwheel tests."""

from __future__ import annotations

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


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO
