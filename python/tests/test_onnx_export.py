"""The exported ONNX policy under ONNX Runtime reproduces the Rust policy.

The Rust test ``crates/vw_export/tests/parity.rs`` exports an end-to-end policy (trained
for two iterations through the real trainer), records 200 observations from episodes on
all four stages and writes the graph, the observations and the Rust policy's actions into
``target/tmp/onnx-parity`` (or ``$VW_ONNX_PARITY_DIR``). CI runs it before pytest; when the
fixture is missing this test runs it itself.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ort = pytest.importorskip("onnxruntime", reason="pip install onnxruntime (CI installs it)")
onnx = pytest.importorskip("onnx", reason="pip install onnx (CI installs it)")

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def fixture(tmp_path_factory: pytest.TempPathFactory) -> Path:
    env_dir = os.environ.get("VW_ONNX_PARITY_DIR")
    default = Path(env_dir) if env_dir else REPO / "target" / "tmp" / "onnx-parity"
    if (default / "fixture.json").exists():
        return default
    out = tmp_path_factory.mktemp("onnx-parity")
    subprocess.run(
        ["cargo", "test", "--workspace", "--test", "parity"],
        cwd=REPO,
        env={**os.environ, "VW_ONNX_PARITY_DIR": str(out)},
        check=True,
    )
    return out


def load(fixture: Path) -> tuple[dict, np.ndarray, np.ndarray]:
    meta = json.loads((fixture / "fixture.json").read_text())
    n, s = meta["observations"], meta["crop_size"]
    obs = np.fromfile(fixture / "observations.f32", dtype="<f4").reshape(n, s * s + 4)
    actions = np.fromfile(fixture / "actions.f32", dtype="<f4").reshape(n, 2)
    return meta, obs, actions


def feeds(obs: np.ndarray, s: int, inputs: list[str]) -> dict[str, np.ndarray]:
    """The graph's inputs by name; after the crop each observation row holds heading
    error, speed, roll and pitch, and a graph takes the first ones its inputs name."""
    columns = ["heading_error", "speed", "roll", "pitch"]
    out = {"crop": obs[:, : s * s].reshape(-1, s, s).copy()}
    for name in inputs[1:]:
        k = s * s + columns.index(name)
        out[name] = obs[:, k : k + 1].copy()
    return out


def test_the_graph_passes_the_onnx_checker(fixture: Path) -> None:
    model = onnx.load(str(fixture / "policy.onnx"))
    onnx.checker.check_model(model, full_check=True)
    assert [i.name for i in model.graph.input] == ["crop", "heading_error", "speed"]
    assert [o.name for o in model.graph.output] == ["action"]


def test_onnx_runtime_reproduces_the_rust_actions(fixture: Path) -> None:
    meta, obs, want = load(fixture)
    assert obs.shape[0] == 200
    s = meta["crop_size"]
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    session = ort.InferenceSession(
        str(fixture / "policy.onnx"), opts, providers=["CPUExecutionProvider"]
    )
    got = session.run(["action"], feeds(obs, s, meta["inputs"]))[0]
    assert got.shape == (200, 2)
    worst = float(np.abs(got - want).max())
    assert worst <= meta["tolerance"], worst
    # One observation at a time, as the robot runs it.
    for i in range(0, 200, 20):
        one = session.run(["action"], feeds(obs[i : i + 1], s, meta["inputs"]))[0]
        assert float(np.abs(one - want[i : i + 1]).max()) <= meta["tolerance"]
    # The actions vary, so agreeing on them is not trivial.
    assert float(np.ptp(want[:, 1])) > 10 * meta["tolerance"]


def test_onnx_runtime_runs_the_roll_and_pitch_inputs(fixture: Path) -> None:
    tilt = fixture / "tilt"
    meta, obs, want = load(tilt)
    assert meta["inputs"] == ["crop", "heading_error", "speed", "roll", "pitch"]
    model = onnx.load(str(tilt / "policy.onnx"))
    onnx.checker.check_model(model, full_check=True)
    assert [i.name for i in model.graph.input] == meta["inputs"]
    session = ort.InferenceSession(str(tilt / "policy.onnx"), providers=["CPUExecutionProvider"])
    got = session.run(["action"], feeds(obs, meta["crop_size"], meta["inputs"]))[0]
    assert float(np.abs(got - want).max()) <= meta["tolerance"]
    # Roll and pitch are read: other values give other actions.
    moved = feeds(obs, meta["crop_size"], meta["inputs"])
    moved["roll"] = moved["roll"] + 0.5
    moved["pitch"] = moved["pitch"] - 0.5
    other = session.run(["action"], moved)[0]
    assert float(np.abs(other - got).max()) > 10 * meta["tolerance"]


def test_the_parameters_describe_the_graph(fixture: Path) -> None:
    import tomllib

    params = tomllib.loads((fixture / "policy.toml").read_text())
    assert params["inputs"] == ["crop", "heading_error", "speed"]
    assert params["crop"]["size"] == 64
    assert params["crop"]["cell_size_m"] == pytest.approx(0.02)
    assert params["action"]["max_speed_forward_m_s"] > 0
    # The fixture's policy has today's default forward-only speed on [0, 0.6]: the graph
    # scales the clipped output by 0.3 and adds 0.3 (docs/OBSERVATION.md, step 5).
    assert params["action"]["scale"] == pytest.approx([0.3, 1.0])
    assert params["action"]["offset"] == pytest.approx([0.3, 0.0])

