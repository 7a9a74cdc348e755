"""RockCrawl-v0 on Ray RLlib (new API stack): PPO's config, the driver-side curriculum
and Ray on loopback. Needs ``pip install "ray[rllib]" torch``; ``import vertiwheel``
alone does not import this module. ``python/examples/train_rllib.py`` is the command line
around it and docs/SCALE_OUT.md the guide.

Each env runner steps one native vector env (``RockCrawlVectorEnv``, latent
observations, its own Rust thread pool) made by ``make_env`` (``gym.make_vec`` of
``vertiwheel/RockCrawl-v0``) with ``autoreset_mode="next_step"``: RLlib's
``SingleAgentEnvRunner`` treats the observation returned by the step after an episode's
end as the next episode's reset and never reads ``final_obs``, which is Gymnasium's
next-step rule; the vector env's default same-step rule would hand RLlib the next
episode's first observation as the last one of the finished episode and lose that
episode's first transition.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Tuple

import gymnasium as gym
import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.callbacks.callbacks import RLlibCallback
from ray.rllib.connectors.env_to_module import MeanStdFilter
from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

from . import _core
from .curriculum import Curriculum

#: The Gymnasium id with its module, so that each runner's ``gym.make_vec`` imports
#: ``vertiwheel`` (which registers the id) before looking it up.
ENV = "vertiwheel:vertiwheel/RockCrawl-v0"


class SpreadSeeds(gym.vector.VectorWrapper):
    """Makes the runners' episodes distinct: RLlib resets runner ``w`` with ``seed + w``
    and the vector env seeds its environment ``i`` with that ``+ i``, so runners would
    share seeds; this resets with ``(seed + w) * num_envs`` instead, giving environment
    ``i`` of runner ``w`` the seed ``(seed + w) * num_envs + i``, unique per ``(w, i)``."""

    def reset(self, *, seed: Any = None, options: Optional[Dict[str, Any]] = None) -> Any:
        if seed is not None:
            seed = int(seed) * self.num_envs
        return self.env.reset(seed=seed, options=options)


def make_env(ctx: Any) -> gym.vector.VectorEnv:
    """The env creator RLlib calls on each runner with its ``EnvContext`` (the
    ``env_config`` plus ``num_envs``): ``vertiwheel/RockCrawl-v0``'s native vector env
    through ``gym.make_vec``, seeds spread by ``SpreadSeeds``."""
    kwargs = dict(ctx)
    num_envs = int(kwargs.pop("num_envs", 1))
    venv = gym.make_vec(ENV, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    return SpreadSeeds(venv)

#: The name ``make_env`` is registered under with RLlib (``register``).
RLLIB_ENV = "vertiwheel_rockcrawl_vector"

#: Where the per-stage episode counts of an iteration land in ``result``.
METRICS_KEY = "vertiwheel"


def register() -> str:
    """Registers ``make_env`` with RLlib's env registry (needed before building or
    restoring an algorithm in a process); returns the name."""
    from ray.tune.registry import register_env

    register_env(RLLIB_ENV, make_env)
    return RLLIB_ENV


#: Ray's switch for its multi-node support (on by default on Linux). "0" makes Ray
#: local-only, as on macOS and Windows: the node is 127.0.0.1 and the GCS, raylet, workers
#: and agents listen on 127.0.0.1 only. Ray reads it when ``ray`` is imported, so it must
#: be in the environment before that (``train_rllib.py`` sets it first thing).
LOCAL_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def init_local_ray(num_cpus: int, *, address: Optional[str] = None) -> None:
    """Starts a local Ray cluster on loopback with ``num_cpus`` CPUs, or with
    ``address`` joins a running one. Usage statistics off, no dashboard either way.

    The local cluster needs ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` set before ``ray``
    was imported: without it Ray 2.61 replaces ``_node_ip_address="127.0.0.1"`` by the
    machine's address and its servers listen on every interface. This checks that the
    node came up on 127.0.0.1 and stops Ray with a ``ConfigError`` if not."""
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    if address is not None:
        ray.init(address=address, include_dashboard=False)
        return
    if num_cpus < 1:
        raise _core.ConfigError(f"num_cpus must be >= 1, got {num_cpus}")
    if os.environ.get(LOCAL_ONLY_ENV) != "0":
        raise _core.ConfigError(
            f"a local cluster on loopback needs {LOCAL_ONLY_ENV}=0 in the environment "
            "before ray is imported (export it, or let train_rllib.py set it)"
        )
    ray.init(num_cpus=num_cpus, _node_ip_address="127.0.0.1", include_dashboard=False)
    nodes = sorted({n["NodeManagerAddress"] for n in ray.nodes()})
    if nodes != ["127.0.0.1"]:
        ray.shutdown()
        raise _core.ConfigError(
            f"Ray started on {nodes}, not 127.0.0.1: {LOCAL_ONLY_ENV}=0 was set after ray "
            "was imported; set it before"
        )


def check_cpu_plan(
    num_cpus: float, driver_cpus: float, num_env_runners: int, runner_cpus: float
) -> None:
    """The driver (PPO's learner runs in it) and the runners' reservations must fit the
    cluster's CPUs: ``driver_cpus + num_env_runners * runner_cpus <= num_cpus``."""
    if num_env_runners < 1:
        raise _core.ConfigError(f"num_env_runners must be >= 1, got {num_env_runners}")
    if driver_cpus <= 0 or runner_cpus <= 0:
        raise _core.ConfigError(
            f"driver_cpus and runner_cpus must be > 0, got {driver_cpus} and {runner_cpus}"
        )
    need = driver_cpus + num_env_runners * runner_cpus
    if need > num_cpus + 1e-9:
        raise _core.ConfigError(
            f"the plan needs {need:g} CPUs (driver {driver_cpus:g} + {num_env_runners} "
            f"runners x {runner_cpus:g}) but the cluster has {num_cpus:g}: lower "
            "runner_cpus (fractions are allowed) or the number of runners"
        )


def ppo_config(
    *,
    num_env_runners: int,
    envs_per_runner: int,
    runner_threads: int,
    runner_cpus: float,
    driver_cpus: float,
    rollout_length: int,
    seed: int,
    env_config: Optional[Dict[str, Any]] = None,
) -> PPOConfig:
    """PPO close to ``vw train``'s ``rl`` run where RLlib has the knob (assets/policy/
    resolved_config.toml): 64-64 tanh actor and critic, lr 3e-4, gamma 0.99, lambda 0.95, clip
    0.2, entropy 1e-3, grad clip 0.5, 10 epochs, observations standardised
    (``MeanStdFilter``, as ``ppo.norm_obs``). A train batch is
    ``num_env_runners * envs_per_runner * rollout_length`` env steps, in 8 minibatches.

    ``env_config`` adds keywords for ``RockCrawlVectorEnv`` (``stage``, ``terrain``, ...);
    ``obs_mode``, ``autoreset_mode`` and ``num_threads`` are set here.
    """
    batch = num_env_runners * envs_per_runner * rollout_length
    env_kwargs = dict(env_config or {})
    env_kwargs.update(obs_mode="latent", autoreset_mode="next_step", num_threads=runner_threads)
    config = (
        PPOConfig()
        .environment(register(), env_config=env_kwargs)
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=envs_per_runner,
            gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
            num_cpus_per_env_runner=runner_cpus,
            rollout_fragment_length=rollout_length,
            env_to_module_connector=lambda env, spaces, device: MeanStdFilter(),
        )
        .resources(num_cpus_for_main_process=driver_cpus)
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=batch,
            minibatch_size=max(1, batch // 8),
            num_epochs=10,
            lr=3e-4,
            gamma=0.99,
            lambda_=0.95,
            clip_param=0.2,
            entropy_coeff=1e-3,
            vf_loss_coeff=0.5,
            grad_clip=0.5,
        )
        .rl_module(
            model_config=DefaultModelConfig(
                fcnet_hiddens=[64, 64], fcnet_activation="tanh", vf_share_layers=False
            )
        )
        .callbacks(CurriculumCallback)
        .debugging(seed=seed)
    )
    return config


class CurriculumCallback(RLlibCallback):
    """On the runners, counts the episodes that end per stage (and their successes)
    into the iteration's metrics; on the driver, feeds them to ``self.curriculum`` (set
    it after building the algorithm; None leaves the stage alone) and moves every
    runner when it says so."""

    def __init__(self) -> None:
        super().__init__()
        self.curriculum: Optional[Curriculum] = None

    def on_episode_end(self, *, episode: Any, metrics_logger: Any = None, **kwargs: Any) -> None:
        info = episode.get_infos(-1)
        stage = int(info["stage"])
        metrics_logger.log_value((METRICS_KEY, f"episodes_stage{stage}"), 1, reduce="sum")
        metrics_logger.log_value(
            (METRICS_KEY, f"successes_stage{stage}"), int(bool(info["success"])), reduce="sum"
        )

    def on_train_result(self, *, algorithm: Any, result: Dict[str, Any], **kwargs: Any) -> None:
        c = self.curriculum
        if c is None:
            return
        episodes, successes = stage_counts(result, c.stage)
        if c.update(episodes, successes):
            set_stage(algorithm, c.stage)
        rate = c.success_rate()
        result[METRICS_KEY] = {
            "stage": c.stage,
            "stage_episodes": episodes,
            "stage_successes": successes,
            "success_rate": float("nan") if rate is None else rate,
        }


def curriculum_callback(algorithm: Any) -> CurriculumCallback:
    """The driver's ``CurriculumCallback`` (``algorithm.callbacks`` is one callback or,
    in recent Ray versions, a list)."""
    found = algorithm.callbacks
    for cb in found if isinstance(found, (list, tuple)) else [found]:
        if isinstance(cb, CurriculumCallback):
            return cb
    raise _core.ConfigError(
        "the algorithm has no vertiwheel.rllib.CurriculumCallback: build its config with ppo_config"
    )


def stage_counts(result: Dict[str, Any], stage: int) -> Tuple[int, int]:
    """This iteration's ``(episodes, successes)`` on ``stage`` (0, 0 when none ended)."""
    counts = result.get("env_runners", {}).get(METRICS_KEY, {})
    episodes = int(round(float(counts.get(f"episodes_stage{stage}", 0))))
    successes = int(round(float(counts.get(f"successes_stage{stage}", 0))))
    return episodes, successes


def set_stage(algorithm: Any, stage: int) -> List[int]:
    """Moves every remote env runner's vector env to ``stage`` (at its next step);
    returns the stages they report."""
    return algorithm.env_runner_group.foreach_env_runner(
        lambda runner: _set_runner_stage(runner, stage), local_env_runner=False
    )


def _set_runner_stage(runner: Any, stage: int) -> int:
    runner.env.unwrapped.set_stage(stage)
    return stage


def runner_threads(algorithm: Any) -> List[Dict[str, Any]]:
    """What each remote runner really runs on: its Ray node, its ``OMP_NUM_THREADS`` (set
    by Ray from its CPU reservation), torch's thread count and its vector env's Rust
    threads."""
    return algorithm.env_runner_group.foreach_env_runner(_threads, local_env_runner=False)


def _threads(runner: Any) -> Dict[str, Any]:
    import torch

    return {
        "worker_index": int(runner.worker_index),
        "node_id": ray.get_runtime_context().get_node_id(),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "torch_threads": torch.get_num_threads(),
        "rust_threads": runner.env.unwrapped.num_threads,
    }


def runner_steps(algorithm: Any) -> List[Tuple[int, int]]:
    """``(worker_index, transitions its vector env stepped)`` of every remote runner
    (counted by the env itself: RLlib syncs its own lifetime step counter from the
    driver, so that one reads the total on every runner)."""
    return algorithm.env_runner_group.foreach_env_runner(
        lambda r: (int(r.worker_index), int(r.env.unwrapped.transitions)),
        local_env_runner=False,
    )
