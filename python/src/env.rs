//! `vertiwheel._core.Env`: one [`vw_env::RockCrawlEnv`].

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vw_env::{EnvConfig, ResetInfo, ResetOptions, RockCrawlEnv, StepInfo, Task, Termination};
use vw_terrain::Pose2;

use crate::config::{ConfigArgs, check_terrain_files, resolve_assets};
use crate::errors::{Kind, env_err, err};
use crate::latent::{LatentBounds, Observer};
use crate::render::{Background, DEFAULT_PIXELS_PER_METRE, Scene};

/// `(crop, heading_error, speed)`: the crop a `(size, size)` float32 array that owns the
/// Rust buffer (moved, not copied).
pub type PyObs<'py> = (Bound<'py, PyArray2<f32>>, f32, f32);

/// A task as `((x, y, yaw), (goal_x, goal_y))`.
pub type TaskTuple = ((f32, f32, f32), (f32, f32));

/// Terrain heights `(ny, nx)` and extent `(x, y)`.
pub type TerrainTuple<'py> = (Bound<'py, PyArray2<f32>>, (f32, f32));

/// Moves an observation's crop into a numpy array.
pub fn obs_to_py(py: Python<'_>, obs: vw_env::Observation, size: usize) -> PyResult<PyObs<'_>> {
    let crop = Array2::from_shape_vec((size, size), obs.crop)
        .map_err(|e| err(Kind::Base, format!("crop has the wrong size: {e}")))?;
    Ok((
        PyArray2::from_owned_array(py, crop),
        obs.heading_error,
        obs.speed,
    ))
}

/// The reward terms' names in `info` (`reward_<term>`), in [`vw_env::RewardTerms`] order.
pub const TERM_KEYS: [&str; 9] = [
    "reward_progress",
    "reward_stuck",
    "reward_rollover",
    "reward_timeout",
    "reward_goal",
    "reward_failure",
    "reward_tilt",
    "reward_action_rate",
    "reward_tilt_rate",
];

/// The terms of `info` in [`TERM_KEYS`] order.
pub fn terms(info: &StepInfo) -> [f32; 9] {
    let t = &info.terms;
    [
        t.progress,
        t.stuck,
        t.rollover,
        t.timeout,
        t.goal,
        t.failure,
        t.tilt,
        t.action_rate,
        t.tilt_rate,
    ]
}

/// `None`, `"goal"`, `"rolled_over"`, `"off_map"` or `"fault: <message>"`.
pub fn termination_str(t: Option<&Termination>) -> Option<String> {
    t.map(|t| match t {
        Termination::Goal => "goal".to_string(),
        Termination::RolledOver => "rolled_over".to_string(),
        Termination::OffMap => "off_map".to_string(),
        Termination::Fault(m) => format!("fault: {m}"),
    })
}

fn step_info_to_py<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in TERM_KEYS.iter().zip(terms(info)) {
        d.set_item(*k, v)?;
    }
    d.set_item("roll", info.roll)?;
    d.set_item("pitch", info.pitch)?;
    d.set_item("success", info.success)?;
    d.set_item("is_success", info.success)?;
    d.set_item("distance_to_goal", info.distance_to_goal)?;
    d.set_item("progress", info.progress)?;
    d.set_item("time", info.time)?;
    d.set_item("position", PyArray1::from_slice(py, &info.position))?;
    d.set_item("termination", termination_str(info.termination.as_ref()))?;
    Ok(d)
}

fn reset_info_to_py<'py>(py: Python<'py>, info: &ResetInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let s = info.task.start;
    d.set_item("start", PyArray1::from_slice(py, &[s.x, s.y, s.yaw]))?;
    d.set_item("goal", PyArray1::from_slice(py, &info.task.goal))?;
    d.set_item("seed", info.seed)?;
    d.set_item("position", PyArray1::from_slice(py, &info.position))?;
    d.set_item("distance_to_goal", info.distance_to_goal)?;
    Ok(d)
}

/// Observation bounds as a dict of `(low, high)` pairs plus `crop_size`.
pub fn bounds_to_py<'py>(
    py: Python<'py>,
    space: &vw_env::ObservationSpace,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "heading_error",
        (space.heading_error[0], space.heading_error[1]),
    )?;
    d.set_item("speed", (space.speed[0], space.speed[1]))?;
    d.set_item("crop", (space.crop[0], space.crop[1]))?;
    d.set_item("crop_size", space.crop_size)?;
    Ok(d)
}

/// Builds the config and checks its data files (shared with the vector env).
pub fn prepare(args: &ConfigArgs, assets: Option<PathBuf>) -> PyResult<(EnvConfig, PathBuf)> {
    let cfg = args.build()?;
    let assets = resolve_assets(assets)?;
    check_terrain_files(&cfg, &assets)?;
    Ok((cfg, assets))
}

/// Draws one frame of `env` (shared with the vector env).
pub fn frame<'py>(
    py: Python<'py>,
    env: &RockCrawlEnv,
    background: &Background,
    trail: &[[f32; 2]],
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let mut scene = Scene {
        trail: trail.to_vec(),
        ..Scene::default()
    };
    if let Some(task) = env.task() {
        scene.start = Some([task.start.x, task.start.y]);
        scene.goal = Some((task.goal, env.config().task.success_radius));
    }
    if let Ok(s) = env.simulator().state() {
        scene.vehicle = Some([s.position[0], s.position[1], s.yaw]);
    }
    let (h, w) = background.shape();
    let rgb = numpy::ndarray::Array3::from_shape_vec((h, w, 3), background.frame(&scene))
        .map_err(|e| err(Kind::Base, format!("render: {e}")))?;
    Ok(PyArray3::from_owned_array(py, rgb))
}

/// One RockCrawl-v0 environment (the Rust core of `vertiwheel.RockCrawlEnv`).
#[pyclass(module = "vertiwheel._core")]
#[derive(Debug)]
pub struct Env {
    inner: RockCrawlEnv,
    observer: Observer,
    background: Option<Background>,
    trail: Vec<[f32; 2]>,
}

#[pymethods]
impl Env {
    /// `obs_mode`: `"dict"` (crop, heading error, speed) or `"latent"` (the frozen SWAE
    /// latent of the `rl` policy in `latent_policy`, default the bundled one, then heading
    /// error and speed).
    #[new]
    #[pyo3(signature = (stage=None, terrain=None, terrain_seed=None, episode_seconds=None, config_toml=None, assets=None, obs_mode="dict", latent_policy=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        stage: Option<i64>,
        terrain: Option<String>,
        terrain_seed: Option<u64>,
        episode_seconds: Option<f32>,
        config_toml: Option<String>,
        assets: Option<PathBuf>,
        obs_mode: &str,
        latent_policy: Option<PathBuf>,
    ) -> PyResult<Self> {
        let args = ConfigArgs {
            stage,
            terrain,
            terrain_seed,
            episode_seconds,
            config_toml,
        };
        let (cfg, assets) = prepare(&args, assets)?;
        let observer = Observer::new(obs_mode, latent_policy, &assets, cfg.crop.size)?;
        let inner = py
            .detach(|| RockCrawlEnv::new(cfg, &assets))
            .map_err(|e| env_err("cannot build the environment", &e))?;
        Ok(Self {
            inner,
            observer,
            background: None,
            trail: Vec::new(),
        })
    }

    /// Starts an episode: `(obs, info)`, `obs` as the mode gives it (see `new`). `seed` reseeds the env's
    /// RNG (None continues its stream); `start=(x, y, yaw)` with `goal=(x, y)` fixes the
    /// task instead of sampling one.
    #[pyo3(signature = (seed=None, start=None, goal=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        start: Option<(f32, f32, f32)>,
        goal: Option<(f32, f32)>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let task = match (start, goal) {
            (Some((x, y, yaw)), Some((gx, gy))) => Some(Task {
                start: Pose2::new(x, y, yaw),
                goal: [gx, gy],
            }),
            (None, None) => None,
            _ => {
                return Err(err(
                    Kind::Config,
                    "reset options: give both `start` (x, y, yaw) and `goal` (x, y), or neither",
                ));
            }
        };
        let env = &mut self.inner;
        let (obs, info) = py
            .detach(|| env.reset(seed, ResetOptions { task }))
            .map_err(|e| env_err("reset failed", &e))?;
        self.trail.clear();
        self.trail.push([info.position[0], info.position[1]]);
        Ok((self.observer.one(py, obs)?, reset_info_to_py(py, &info)?))
    }

    /// One control step with `[speed, steering]` (clipped to [-1, 1]; NaN is an
    /// `ActionError`): `(obs, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        speed: f32,
        steering: f32,
    ) -> PyResult<(Bound<'py, PyAny>, f32, bool, bool, Bound<'py, PyDict>)> {
        let env = &mut self.inner;
        let step = py
            .detach(|| env.step([speed, steering]))
            .map_err(|e| env_err("step failed", &e))?;
        let p = step.info.position;
        self.trail.push([p[0], p[1]]);
        let info = step_info_to_py(py, &step.info)?;
        Ok((
            self.observer.one(py, step.obs)?,
            step.reward,
            step.terminated,
            step.truncated,
            info,
        ))
    }

    /// `{heading_error: (lo, hi), speed: (lo, hi), crop: (lo, hi), crop_size: n}`.
    fn observation_bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        bounds_to_py(py, &self.inner.observation_space())
    }

    /// The latent row's `(low, high)` in latent mode, None in dict mode.
    fn latent_bounds<'py>(&self, py: Python<'py>) -> Option<LatentBounds<'py>> {
        self.observer.bounds(py, &self.inner.observation_space())
    }

    /// A top-down `(H, W, 3)` uint8 image: terrain, goal, start, path, vehicle.
    #[pyo3(signature = (pixels_per_metre=DEFAULT_PIXELS_PER_METRE))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        pixels_per_metre: f32,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let stale = self
            .background
            .as_ref()
            .is_none_or(|b| b.pixels_per_metre() != pixels_per_metre.clamp(10.0, 2000.0));
        if stale {
            let terrain = self.inner.terrain();
            self.background = Some(py.detach(|| Background::new(terrain, pixels_per_metre)));
        }
        match &self.background {
            Some(b) => frame(py, &self.inner, b, &self.trail),
            None => Err(err(Kind::Base, "render: no background")),
        }
    }

    /// The current task as `((x, y, yaw), (gx, gy))`, or None before the first reset.
    fn task(&self) -> Option<TaskTuple> {
        self.inner
            .task()
            .map(|t| ((t.start.x, t.start.y, t.start.yaw), (t.goal[0], t.goal[1])))
    }

    /// The terrain heights `(ny, nx)`, row 0 = minimum y, and the extent `(x, y)` in m.
    fn terrain<'py>(&self, py: Python<'py>) -> PyResult<TerrainTuple<'py>> {
        let t = self.inner.terrain();
        let heights = PyArray1::from_slice(py, t.heights()).reshape([t.ny(), t.nx()])?;
        let [ex, ey] = t.extent();
        Ok((heights, (ex, ey)))
    }

    /// The full configuration as TOML.
    fn config_toml(&self) -> PyResult<String> {
        self.inner
            .config()
            .to_toml()
            .map_err(|e| env_err("cannot serialise the config", &e))
    }

    /// Control steps per episode (the truncation limit).
    #[getter]
    fn max_steps(&self) -> usize {
        self.inner.config().max_steps()
    }

    /// Seconds per control step.
    #[getter]
    fn control_dt(&self) -> f32 {
        self.inner.config().sim.control_dt
    }

    /// The curriculum stage.
    #[getter]
    fn stage(&self) -> usize {
        self.inner.config().stage
    }

    /// Runs the Rust env checker (`vw_env::check_env`) on a fresh copy of this env's
    /// config; returns its report as text, raises `VertiwheelError` on a violation.
    #[pyo3(signature = (seed=0, steps=60))]
    fn rust_check(&self, py: Python<'_>, seed: u64, steps: usize) -> PyResult<String> {
        let cfg = self.inner.config().clone();
        let terrain = self.inner.terrain().clone();
        py.detach(|| {
            let mut env = RockCrawlEnv::with_terrain(cfg, &terrain)?;
            vw_env::check_env(&mut env, seed, steps)
        })
        .map(|r| format!("{r:?}"))
        .map_err(|e| env_err("Rust env check", &e))
    }
}
// Python allocates objects 16-byte aligned (see `Policy` in policy.rs).
const _: () = assert!(std::mem::align_of::<Env>() <= 16);
