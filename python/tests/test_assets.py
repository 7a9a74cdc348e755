"""The package's bundled scan and policy are the repository's, and an installed package
finds them."""

from __future__ import annotations

from pathlib import Path

import pytest

import vertiwheel
from vertiwheel._common import BUNDLED_ASSETS

from conftest import REPO, run_outside_repo


def test_bundled_scan_is_the_repository_scan() -> None:
    repo_scan = REPO / "assets" / "terrain" / "testbed" / "scan_19.bmp"
    if not repo_scan.is_file():
        pytest.skip("not run from a repository checkout")
    bundled = BUNDLED_ASSETS / "terrain" / "testbed" / "scan_19.bmp"
    assert bundled.read_bytes() == repo_scan.read_bytes()


def test_installed_package_builds_scan_terrains_from_its_own_data(tmp_path: Path) -> None:
    code = (
        "import vertiwheel, numpy as np\n"
        "e = vertiwheel.RockCrawlEnv(stage=4, terrain='scan_patches')\n"
        "o, _ = e.reset(seed=0)\n"
        "print(o['crop'].shape)\n"
    )
    assert "(64, 64)" in run_outside_repo(code, tmp_path)


def test_bundled_policy_files_are_the_repository_policy() -> None:
    policies = [f"{d}/{f}" for d in ("policy", "policy_residual")
                for f in ("config.toml", "resolved_config.toml", "manifest.json", "model.bpk")]
    for part in policies + ["swae/config.toml", "swae/encoder.toml", "swae/weights.bpk"]:
        repo_file = REPO / "assets" / part
        if not repo_file.is_file():
            pytest.skip("not run from a repository checkout")
        assert (BUNDLED_ASSETS / part).read_bytes() == repo_file.read_bytes(), part


def test_installed_package_loads_its_own_policy(tmp_path: Path) -> None:
    code = (
        "import vertiwheel\n"
        "for name in ('rl', 'rl_residual'):\n"
        "    p = vertiwheel.Policy(learner=name)\n"
        "    e = vertiwheel.RockCrawlEnv(stage=1)\n"
        "    o, _ = e.reset(seed=0)\n"
        "    print(p.act(o).shape, p.learner, p.path)\n"
    )
    out = run_outside_repo(code, tmp_path)
    assert "(2,) rl " in out and "(2,) rl_residual " in out and "vertiwheel" in out


def test_package_metadata() -> None:
    assert vertiwheel.ENV_ID == "vertiwheel/RockCrawl-v0"
    assert "stage4" in vertiwheel.terrain_presets()
    assert "episode_seconds" in vertiwheel.default_config_toml()
    assert (Path(vertiwheel.__file__).parent / "py.typed").is_file()
    assert (Path(vertiwheel.__file__).parent / "_core.pyi").is_file()
