"""Recordings: ``vw eval --record`` writes rerun recordings that the pinned rerun SDK
reads back with the terrain, the chassis pose at every control step (the trial's own
trajectory), the crops and the reward terms; ``vw train`` writes TensorBoard event files
that TensorBoard's own reader follows while the run goes on.

These tests drive the ``vw`` binary: ``$VW_BIN`` (CI sets it), else
``target/{release,debug}/vw`` in the repository.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]

# The converter as `vw` embeds it (the repository's file), loaded on its own: it needs
# only numpy and rerun, not the native core.
_spec = importlib.util.spec_from_file_location("vw_recording", REPO / "python" / "vertiwheel" / "recording.py")
recording = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(recording)


def _vw() -> Path:
    env = os.environ.get("VW_BIN")
    if env:
        path = Path(env)
        assert path.is_file(), f"VW_BIN={env} does not exist"
        return path
    for profile in ("release", "debug"):
        path = REPO / "target" / profile / "vw"
        if path.is_file():
            return path
    pytest.skip("no vw binary: build it (cargo build --release) or set VW_BIN")


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, VW_PYTHON=sys.executable, VW_ASSET_DIR=str(REPO / "assets"))
    out = subprocess.run([str(_vw()), *args], cwd=cwd, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out


def _chunks_by_entity(rrd: Path) -> dict[str, list]:
    rr = pytest.importorskip("rerun")
    assert rr.__version__ == recording.RERUN_SDK
    from rerun.chunk import RrdReader

    by_entity: dict[str, list] = {}
    for chunk in RrdReader(rrd).stream().to_chunks():
        by_entity.setdefault(chunk.entity_path, []).append(chunk)
    return by_entity


def _column(chunks: list, suffix: str) -> tuple[np.ndarray, list]:
    """(step index, values) of the column whose name ends in ``suffix``, over chunks."""
    steps, values = [], []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        names = batch.schema.names
        col = [n for n in names if n.endswith(suffix)]
        if not col or "step" not in names:
            continue
        steps.extend(batch.column("step").to_pylist())
        values.extend(batch.column(col[0]).to_pylist())
    order = np.argsort(steps, kind="stable")
    return np.asarray(steps)[order], [values[i] for i in order]


@pytest.fixture(scope="module")
def recorded_eval(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("eval")
    _run(["eval", "--approach", "rl", "--stages", "4", "--trials", "1", "--record", "--out", str(out)], out)
    return out


def test_recording_holds_terrain_poses_crops_and_rewards(recorded_eval: Path) -> None:
    trial = json.loads((recorded_eval / "trials.json").read_text())[0]["stages"][0]["trial_results"][0]
    path = np.asarray(trial["path"], dtype=np.float64)
    rrd = recorded_eval / "recordings" / "stage4_rl_00.rrd"
    assert rrd.is_file()
    assert not (recorded_eval / "recordings" / "stage4_rl_00.vwep").exists()
    chunks = _chunks_by_entity(rrd)

    terrain = chunks["/world/terrain"]
    assert all(c.is_static for c in terrain)
    vertices = terrain[0].to_record_batch().column(
        [n for n in terrain[0].to_record_batch().schema.names if n.endswith("vertex_positions")][0]
    )
    assert len(vertices[0]) > 10_000  # the whole grid, not a placeholder

    steps, translations = _column(chunks["/world/vehicle/chassis"], "translation")
    assert list(steps) == list(range(len(path))), "one chassis pose per control step, from the reset"
    xy = np.asarray([t[0][:2] for t in translations], dtype=np.float64)
    np.testing.assert_allclose(xy, path, atol=1e-5, rtol=0)

    crop_steps, crops = _column(chunks["/policy/crop"], "buffer")
    assert list(crop_steps) == list(range(len(path)))
    assert len(crops[0][0]) == 64 * 64 * 4  # float32 heights

    reward_steps, totals = _column(chunks["/reward/total"], "scalars")
    assert list(reward_steps) == list(range(1, len(path)))
    assert sum(t[0] for t in totals) == pytest.approx(trial["episode_return"], rel=1e-4, abs=1e-2)
    for term in ("progress", "stuck", "rollover", "goal", "failure", "timeout"):
        assert f"/reward/{term}" in chunks
    assert "/attitude/roll_deg" in chunks and "/attitude/pitch_deg" in chunks
    assert "/termination" in chunks


def test_replay_reproduces_the_trial_and_writes_a_gif(recorded_eval: Path, tmp_path: Path) -> None:
    out = _run(
        ["replay", "--eval", str(recorded_eval), "--approach", "rl", "--stage", "4", "--trial", "0",
         "--gif", "--gif-stride", "5", "--out", str(tmp_path)],
        tmp_path,
    )
    assert "wrote" in out.stdout
    assert (tmp_path / "stage4_rl_00.rrd").is_file()
    assert (tmp_path / "stage4_rl_00.gif").read_bytes()[:6] == b"GIF89a"


def test_a_bad_episode_file_is_a_clear_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.vwep"
    bad.write_bytes(b"not an episode")
    with pytest.raises(ValueError, match="not an episode file"):
        recording.read_episode(bad)
    assert recording.main(["convert", str(bad), str(tmp_path / "out.rrd")]) == 1


TINY_TRAIN = """
total_steps = 1920
checkpoint_every = 100
[ppo]
num_envs = 2
num_steps = 16
num_minibatches = 2
update_epochs = 2
[validation]
every = 0
"""


def test_training_curves_are_readable_while_the_run_goes_on(tmp_path: Path) -> None:
    loader_mod = pytest.importorskip("tensorboard.backend.event_processing.event_file_loader")
    cfg = tmp_path / "train.toml"
    cfg.write_text(TINY_TRAIN)
    run = tmp_path / "run"
    env = dict(os.environ, VW_ASSET_DIR=str(REPO / "assets"))
    proc = subprocess.Popen(
        [str(_vw()), "train", "--config", str(cfg), "--out", str(run)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )

    def scalars() -> dict[int, dict[str, float]]:
        files = sorted((run / "tb").glob("events.out.tfevents.*"))
        out: dict[int, dict[str, float]] = {}
        for f in files:
            for event in loader_mod.EventFileLoader(str(f)).Load():
                for v in event.summary.value:
                    out.setdefault(event.step, {})[v.tag] = v.simple_value
        return out

    try:
        seen_live = {}
        deadline = time.monotonic() + 300
        while proc.poll() is None and time.monotonic() < deadline:
            if (run / "tb").is_dir():
                seen_live = scalars()
                if len(seen_live) >= 2:
                    break
            time.sleep(0.2)
        still_running = proc.poll() is None
    finally:
        _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert still_running and len(seen_live) >= 2, "two iterations read back before the run ended"
    final = scalars()
    assert sorted(final) == [32 * k for k in range(1, 61)]  # 60 iterations of 2 x 16 steps
    assert {"charts/SPS", "losses/policy_loss", "losses/value_loss"} <= set(final[1920])
    for step, values in seen_live.items():
        assert values == final[step]
