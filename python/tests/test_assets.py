"""The package's bundled scan is the repository's, and an installed package finds it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import vertiwheel
from vertiwheel._common import BUNDLED_ASSETS

from conftest import REPO


def test_bundled_scan_is_the_repository_scan() -> None:
    repo_scan = REPO / "assets" / "terrain" / "testbed" / "scan_19.bmp"
    if not repo_scan.is_file():
        pytest.skip("not run from a repository checkout")
    bundled = BUNDLED_ASSETS / "terrain" / "testbed" / "scan_19.bmp"
    assert bundled.read_bytes() == repo_scan.read_bytes()


def test_installed_package_builds_scan_terrains_from_its_own_data(tmp_path: Path) -> None:
    """In a directory without assets/ and without VW_ASSET_DIR."""
    env = {k: v for k, v in os.environ.items() if k != "VW_ASSET_DIR"}
    code = (
        "import vertiwheel, numpy as np\n"
        "e = vertiwheel.RockCrawlEnv(stage=4, terrain='scan_patches')\n"
        "o, _ = e.reset(seed=0)\n"
        "print(o['crop'].shape)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, check=True
    )
    assert "(64, 64)" in out.stdout


def test_package_metadata() -> None:
    assert vertiwheel.ENV_ID == "vertiwheel/RockCrawl-v0"
    assert "stage4" in vertiwheel.terrain_presets()
    assert "episode_seconds" in vertiwheel.default_config_toml()
    assert (Path(vertiwheel.__file__).parent / "py.typed").is_file()
    assert (Path(vertiwheel.__file__).parent / "_core.pyi").is_file()
