"""RLlib's PPO on RockCrawl-v0 (python/examples/train_rllib.py) on a local Ray cluster
bound to 127.0.0.1 with 2 CPUs, and what RLlib's env runner makes of the two autoreset
modes. Skipped without ray[rllib] and torch (several GB; .ci/integration installs them).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "train_rllib.py"

missing = [m for m in ("ray", "torch") if importlib.util.find_spec(m) is None]
pytestmark = pytest.mark.skipif(
    bool(missing),
    reason=f"needs {' and '.join(missing)} (pip install 'ray[rllib]' torch; several GB, "
    "so only .ci/integration installs them)",
)


def run(out: Path, *extra: str) -> str:
    cmd = [
        sys.executable, str(EXAMPLE), "--out", str(out), "--num-cpus", "2",
        "--num-env-runners", "2", "--runner-cpus", "0.5", "--runner-threads", "1",
        "--envs-per-runner", "4", "--rollout-length", "128", "--checkpoint-every", "1",
        *extra,
    ]  # fmt: skip
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=1200, env=env)
    print(done.stdout[-6000:])
    print(done.stderr[-6000:], file=sys.stderr)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_two_runners_train_checkpoint_and_restore(tmp_path: Path) -> None:
    out = tmp_path / "run"
    first = run(out, "--iterations", "2")
    assert "starting at iteration 0" in first
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["iterations"]
    assert [r["iteration"] for r in rows] == [1, 2]
    # 2 runners x 4 envs x 128 steps per iteration.
    assert all(r["env_steps"] >= 1000 for r in rows), rows
    runners = summary["runners"]
    assert sorted(r["worker_index"] for r in runners) == [1, 2]
    # Each runner's own vector env stepped its share (4 envs x 128 steps x 2 iterations).
    assert all(r["env_steps"] >= 900 for r in runners), runners
    assert sum(r["env_steps"] for r in runners) == rows[-1]["env_steps_lifetime"]
    assert (out / "checkpoint").is_dir() and (out / "curriculum.json").is_file()
    # Ray's local-only mode: the node is loopback (and so are its servers).
    assert summary["ray_nodes"] == ["127.0.0.1"]
    assert all(t["rust_threads"] == 1 and t["torch_threads"] == 1 for t in summary["runner_threads"])

    second = run(out, "--iterations", "3", "--resume")
    assert "starting at iteration 2" in second
    summary = json.loads((out / "summary.json").read_text())
    assert summary["final_iteration"] == 3
    assert [r["iteration"] for r in summary["iterations"]] == [1, 2, 3]
    assert summary["iterations"][-1]["env_steps"] >= 1000
    # The restored runners are new processes: their envs count from 0.
    assert all(r["env_steps"] >= 450 for r in summary["runners"]), summary["runners"]


def test_a_local_cluster_without_local_only_mode_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    from vertiwheel import ConfigError
    from vertiwheel.rllib import init_local_ray

    monkeypatch.delenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", raising=False)
    with pytest.raises(ConfigError, match="RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0"):
        init_local_ray(2)


def test_runners_get_distinct_seeds() -> None:
    from ray.rllib.env.env_context import EnvContext

    from vertiwheel.rllib import make_env

    firsts = []
    for w in (1, 2):
        ctx = EnvContext({"num_envs": 3, "obs_mode": "latent"}, worker_index=w)
        env = make_env(ctx)
        obs, _ = env.reset(seed=7 + w)  # what RLlib's runner w passes with seed=7
        firsts.extend(obs)
    rows = {tuple(r.round(5)) for r in firsts}
    assert len(rows) == 6, "six environments, six different first states"


def sampled_episodes(mode: str) -> list:
    """Complete episodes of a local SingleAgentEnvRunner on the native vector env with
    1 s episodes (10 steps), random actions."""
    import gymnasium as gym
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

    config = (
        PPOConfig()
        .environment(
            "vertiwheel:vertiwheel/RockCrawl-v0",
            env_config={
                "obs_mode": "latent",
                "autoreset_mode": mode,
                "episode_seconds": 1.0,
                "num_threads": 1,
            },
        )
        .env_runners(
            num_envs_per_env_runner=3,
            gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
        )
        .debugging(seed=3)
    )
    runner = SingleAgentEnvRunner(config=config)
    try:
        eps = runner.sample(num_timesteps=120, random_actions=True)
    finally:
        runner.stop()
    return [e for e in eps if e.is_done]


def test_rllib_sees_whole_episodes_only_with_next_step_autoreset() -> None:
    done = sampled_episodes("next_step")
    truncated = [e for e in done if e.is_truncated]
    assert len(truncated) >= 6
    assert {len(e) for e in truncated} == {10}
    # What RLlib's runner does with same-step autoreset (the vector env's default): it
    # takes the step after an episode's end for the next episode's reset, so every
    # episode after the first loses its first transition.
    lost = [e for e in sampled_episodes("same_step") if e.is_truncated]
    assert len(lost) >= 6
    assert sorted({len(e) for e in lost}) == [9, 10]
