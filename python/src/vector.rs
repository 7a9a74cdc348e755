//! `vertiwheel._core.VecEnv`: a [`vw_env::VecEnv`], stepped on all cores (rayon) with the
//! GIL released; results come back as whole numpy arrays, one per field.

use std::path::PathBuf;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vw_env::Observation;

use crate::autoreset::{Autoreset, Envs};
use crate::config::ConfigArgs;
use crate::env::{TERM_KEYS, bounds_to_py, frame, prepare, termination_str, terms};
use crate::errors::{Kind, env_err, err};
use crate::latent::{LatentBounds, Observer, on_pool};
use crate::render::{Background, DEFAULT_PIXELS_PER_METRE};

/// Batched observations: crops `(n, size, size)`, heading errors `(n,)`, speeds `(n,)`.
pub type PyBatch<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<f32>>,
);

/// Packs observations into three arrays: one `memcpy` per crop, no Python objects per
/// element; the arrays own their Rust buffers.
pub fn batch<'py>(py: Python<'py>, obs: &[&Observation], size: usize) -> PyResult<PyBatch<'py>> {
    let n = obs.len();
    let mut crops = Vec::with_capacity(n * size * size);
    let mut heading = Vec::with_capacity(n);
    let mut speed = Vec::with_capacity(n);
    for o in obs {
        crops.extend_from_slice(&o.crop);
        heading.push(o.heading_error);
        speed.push(o.speed);
    }
    let crops = Array3::from_shape_vec((n, size, size), crops)
        .map_err(|e| err(Kind::Base, format!("crops have the wrong size: {e}")))?;
    Ok((
        PyArray3::from_owned_array(py, crops),
        PyArray1::from_vec(py, heading),
        PyArray1::from_vec(py, speed),
    ))
}

/// A stage change waiting for the next `step`: the environments already built on the
/// new stage, and the seed their first reset takes.
#[derive(Debug)]
struct PendingStage {
    envs: Envs,
    stage: usize,
    seed: u64,
}

/// N RockCrawl-v0 environments on one shared terrain (the Rust core of
/// `vertiwheel.RockCrawlVectorEnv`). Same-step autoreset: see `step`.
#[pyclass(module = "vertiwheel._core")]
#[derive(Debug)]
pub struct VecEnv {
    inner: Envs,
    /// The config the envs were built from (a stage change rebuilds from it).
    config: vw_env::EnvConfig,
    assets: PathBuf,
    observer: Observer,
    /// Its own rayon pool when `num_threads` was given, else the global one.
    pool: Option<rayon::ThreadPool>,
    pending: Option<PendingStage>,
    background: Option<Background>,
}

/// A rayon pool of `n` threads (`n` must be at least 1).
fn thread_pool(n: usize) -> PyResult<rayon::ThreadPool> {
    if n == 0 {
        return Err(err(
            Kind::Config,
            "num_threads must be >= 1 (or None: all cores)",
        ));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .thread_name(|i| format!("vertiwheel-{i}"))
        .build()
        .map_err(|e| err(Kind::Base, format!("cannot start {n} threads: {e}")))
}

impl VecEnv {
    /// Applies a pending stage change to a step just taken on the old stage: episodes
    /// still running end as truncated (their last observation becomes the final one),
    /// and every environment's observation is the first of its episode on the new stage.
    fn switch_stage(
        &mut self,
        py: Python<'_>,
        p: PendingStage,
        step: &mut vw_env::VecStep,
    ) -> PyResult<()> {
        let PendingStage {
            mut envs,
            stage,
            seed,
        } = p;
        match envs.mode() {
            Autoreset::SameStep => {
                let pool = self.pool.as_ref();
                let first = py
                    .detach(|| on_pool(pool, || envs.reset(Some(seed))))
                    .map_err(|e| env_err("reset on the new stage failed", &e))?;
                let last = std::mem::replace(&mut step.obs, first);
                for (i, o) in last.into_iter().enumerate() {
                    if step.final_obs[i].is_none() {
                        step.final_obs[i] = Some(o);
                        step.truncated[i] = true;
                    }
                }
            }
            Autoreset::NextStep => {
                // The step's observations are the episodes' last; the next step resets.
                for (t, &term) in step.truncated.iter_mut().zip(&step.terminated) {
                    *t = *t || !term;
                }
                envs.reset_on_next_step(seed);
            }
        }
        self.inner = envs;
        self.config.stage = stage;
        Ok(())
    }
}

#[pymethods]
impl VecEnv {
    /// `obs_mode` and `latent_policy` as `Env` takes them; `num_threads` the size of this
    /// env's own thread pool for stepping and encoding (None: rayon's global pool, all
    /// cores or `RAYON_NUM_THREADS`); `autoreset_mode` `"same_step"` or `"next_step"`
    /// (see `autoreset`).
    #[new]
    #[pyo3(signature = (num_envs, stage=None, terrain=None, terrain_seed=None, episode_seconds=None, config_toml=None, assets=None, obs_mode="dict", latent_policy=None, num_threads=None, autoreset_mode="same_step"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        stage: Option<i64>,
        terrain: Option<String>,
        terrain_seed: Option<u64>,
        episode_seconds: Option<f32>,
        config_toml: Option<String>,
        assets: Option<PathBuf>,
        obs_mode: &str,
        latent_policy: Option<PathBuf>,
        num_threads: Option<usize>,
        autoreset_mode: &str,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(err(Kind::Config, "num_envs must be >= 1"));
        }
        let args = ConfigArgs {
            stage,
            terrain,
            terrain_seed,
            episode_seconds,
            config_toml,
        };
        let (config, assets) = prepare(&args, assets)?;
        let mode = Autoreset::parse(autoreset_mode)?;
        let observer = Observer::new(obs_mode, latent_policy, &assets, config.crop.size)?;
        let pool = num_threads.map(thread_pool).transpose()?;
        let inner = py
            .detach(|| {
                on_pool(pool.as_ref(), || {
                    Envs::new(&config, num_envs, &assets, mode)
                })
            })
            .map_err(|e| env_err("cannot build the vector environment", &e))?;
        Ok(Self {
            inner,
            config,
            assets,
            observer,
            pool,
            pending: None,
            background: None,
        })
    }

    /// The curriculum stage the environments drive on (a pending change not yet).
    #[getter]
    fn stage(&self) -> usize {
        self.config.stage
    }

    /// Threads of this env's own pool, or None (the global pool).
    #[getter]
    fn num_threads(&self) -> Option<usize> {
        self.pool
            .as_ref()
            .map(rayon::ThreadPool::current_num_threads)
    }

    /// Moves every environment to curriculum `stage` at the next `step`: that step is
    /// taken on the old stage, every episode still running ends there as truncated, and
    /// the returned observations are the first of episodes on the new stage, reset with
    /// `seed` (environment `i` with `seed + i`). The new terrain is built now, so a bad
    /// stage is an error here. A second call before the step replaces the first.
    fn set_stage(&mut self, py: Python<'_>, stage: i64, seed: u64) -> PyResult<()> {
        let n = self.config.curriculum.weights.len();
        if stage < 1 || stage as usize > n {
            return Err(err(
                Kind::Config,
                format!("invalid stage {stage}: the curriculum has stages 1 to {n}"),
            ));
        }
        let mut config = self.config.clone();
        config.stage = stage as usize;
        let (len, assets, pool) = (self.inner.len(), &self.assets, self.pool.as_ref());
        let mode = self.inner.mode();
        let envs = py
            .detach(|| on_pool(pool, || Envs::new(&config, len, assets, mode)))
            .map_err(|e| env_err("cannot build the environments of the new stage", &e))?;
        self.pending = Some(PendingStage {
            envs,
            stage: config.stage,
            seed,
        });
        Ok(())
    }

    /// `"same_step"` or `"next_step"`.
    #[getter]
    fn autoreset_mode(&self) -> &'static str {
        self.inner.mode().name()
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// Resets every environment; `seed` seeds environment `i` with `seed + i` (None
    /// continues each one's stream). A pending stage change is applied first. Returns
    /// the observations: `(crops, heading_errors, speeds)` or the `(n, dim)` latent rows.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(p) = self.pending.take() {
            self.inner = p.envs;
            self.config.stage = p.stage;
        }
        let (env, pool) = (&mut self.inner, self.pool.as_ref());
        let obs = py
            .detach(|| on_pool(pool, || env.reset(seed)))
            .map_err(|e| env_err("reset failed", &e))?;
        let refs: Vec<&Observation> = obs.iter().collect();
        self.observer.many(py, &refs, self.pool.as_ref())
    }

    /// Steps every environment with its row of `actions` (`(num_envs, 2)` float32, C
    /// order), in parallel, without the GIL. Finished environments are reset at once
    /// (same-step autoreset): `obs` is then their new episode's first observation. After
    /// `set_stage`, every environment finishes here (see there).
    ///
    /// Returns `(obs, rewards, terminated, truncated, info, done_idx, final_obs)`: `info`
    /// a dict of `(num_envs,)` arrays (every reward term, roll, pitch, success, ...) of the
    /// step taken; `done_idx` the indices that finished, `final_obs` their last
    /// observations as a batch (as `obs`) in `done_idx` order.
    // pyo3 extracts arguments by value; the borrow guard is what is passed.
    #[allow(clippy::type_complexity, clippy::needless_pass_by_value)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyAny>,
    )> {
        let n = self.inner.len();
        if actions.shape() != [n, 2] {
            return Err(err(
                Kind::Action,
                format!(
                    "actions must have shape ({n}, 2), got {:?}",
                    actions.shape()
                ),
            ));
        }
        let flat = actions
            .as_slice()
            .map_err(|e| err(Kind::Action, format!("actions must be C-contiguous: {e}")))?;
        let acts: Vec<[f32; 2]> = flat.chunks_exact(2).map(|a| [a[0], a[1]]).collect();
        let (env, pool) = (&mut self.inner, self.pool.as_ref());
        let mut step = py
            .detach(|| on_pool(pool, || env.step(&acts)))
            .map_err(|e| env_err("step failed", &e))?;
        if let Some(p) = self.pending.take() {
            self.switch_stage(py, p, &mut step)?;
        }

        let refs: Vec<&Observation> = step.obs.iter().collect();
        let obs = self.observer.many(py, &refs, self.pool.as_ref())?;
        let done: Vec<i64> = (0..n)
            .filter(|&i| step.final_obs[i].is_some())
            .map(|i| i as i64)
            .collect();
        let finals: Vec<&Observation> = step.final_obs.iter().flatten().collect();
        let final_obs = self.observer.many(py, &finals, self.pool.as_ref())?;

        let info = PyDict::new(py);
        let mut columns = vec![Vec::with_capacity(n); TERM_KEYS.len()];
        for i in &step.infos {
            for (col, v) in columns.iter_mut().zip(terms(i)) {
                col.push(v);
            }
        }
        for (k, col) in TERM_KEYS.iter().zip(columns) {
            info.set_item(*k, PyArray1::from_vec(py, col))?;
        }
        let column = |f: fn(&vw_env::StepInfo) -> f32| {
            PyArray1::from_vec(py, step.infos.iter().map(f).collect())
        };
        info.set_item("roll", column(|i| i.roll))?;
        info.set_item("pitch", column(|i| i.pitch))?;
        info.set_item("distance_to_goal", column(|i| i.distance_to_goal))?;
        info.set_item("progress", column(|i| i.progress))?;
        info.set_item("time", column(|i| i.time))?;
        let success: Vec<bool> = step.infos.iter().map(|i| i.success).collect();
        info.set_item("success", PyArray1::from_vec(py, success.clone()))?;
        info.set_item("is_success", PyArray1::from_vec(py, success))?;
        let positions: Vec<f32> = step.infos.iter().flat_map(|i| i.position).collect();
        let positions = Array2::from_shape_vec((n, 3), positions)
            .map_err(|e| err(Kind::Base, format!("positions: {e}")))?;
        info.set_item("position", PyArray2::from_owned_array(py, positions))?;
        let terminations = PyList::new(
            py,
            step.infos
                .iter()
                .map(|i| termination_str(i.termination.as_ref())),
        )?;
        info.set_item("termination", terminations)?;

        Ok((
            obs,
            PyArray1::from_vec(py, step.rewards),
            PyArray1::from_owned_array(py, Array1::from(step.terminated)),
            PyArray1::from_owned_array(py, Array1::from(step.truncated)),
            info,
            PyArray1::from_vec(py, done),
            final_obs,
        ))
    }

    /// The latent row's `(low, high)` in latent mode, None in dict mode.
    fn latent_bounds<'py>(&self, py: Python<'py>) -> Option<LatentBounds<'py>> {
        self.observer.bounds(py, &self.inner.observation_space())
    }

    /// Observation bounds (the same for every environment).
    fn observation_bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        bounds_to_py(py, &self.inner.observation_space())
    }

    /// Control steps per episode.
    #[getter]
    fn max_steps(&self) -> usize {
        self.inner.envs()[0].config().max_steps()
    }

    /// A top-down frame of environment `index` (no path trail).
    #[pyo3(signature = (index=0, pixels_per_metre=DEFAULT_PIXELS_PER_METRE))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        index: usize,
        pixels_per_metre: f32,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let Some(env) = self.inner.envs().get(index) else {
            return Err(err(
                Kind::Config,
                format!("no environment {index}: there are {}", self.inner.len()),
            ));
        };
        let stale = self
            .background
            .as_ref()
            .is_none_or(|b| b.pixels_per_metre() != pixels_per_metre.clamp(10.0, 2000.0));
        if stale {
            let terrain = env.terrain();
            self.background = Some(py.detach(|| Background::new(terrain, pixels_per_metre)));
        }
        match &self.background {
            Some(b) => frame(py, env, b, &[]),
            None => Err(err(Kind::Base, "render: no background")),
        }
    }
}
// Python allocates objects 16-byte aligned (see `Policy` in policy.rs).
const _: () = assert!(std::mem::align_of::<VecEnv>() <= 16);
