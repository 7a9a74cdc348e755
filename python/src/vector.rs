//! `vertiwheel._core.VecEnv`: a [`vw_env::VecEnv`], stepped on all cores (rayon) with the
//! GIL released; results come back as whole numpy arrays, one per field.

use std::path::PathBuf;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vw_env::Observation;

use crate::config::ConfigArgs;
use crate::env::{TERM_KEYS, bounds_to_py, frame, prepare, termination_str, terms};
use crate::errors::{Kind, env_err, err};
use crate::render::{Background, DEFAULT_PIXELS_PER_METRE};

/// Batched observations: crops `(n, size, size)`, heading errors `(n,)`, speeds `(n,)`.
pub type PyBatch<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<f32>>,
);

/// Packs observations into three arrays: one `memcpy` per crop, no Python objects per
/// element; the arrays own their Rust buffers.
fn batch<'py>(py: Python<'py>, obs: &[&Observation], size: usize) -> PyResult<PyBatch<'py>> {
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

/// N RockCrawl-v0 environments on one shared terrain (the Rust core of
/// `vertiwheel.RockCrawlVectorEnv`). Same-step autoreset: see `step`.
#[pyclass(module = "vertiwheel._core")]
#[derive(Debug)]
pub struct VecEnv {
    inner: vw_env::VecEnv,
    crop_size: usize,
    background: Option<Background>,
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (num_envs, stage=None, terrain=None, terrain_seed=None, episode_seconds=None, config_toml=None, assets=None))]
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
        let (cfg, assets) = prepare(&args, assets)?;
        let crop_size = cfg.crop.size;
        let inner = py
            .detach(|| vw_env::VecEnv::new(&cfg, num_envs, &assets))
            .map_err(|e| env_err("cannot build the vector environment", &e))?;
        Ok(Self {
            inner,
            crop_size,
            background: None,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// Resets every environment; `seed` seeds environment `i` with `seed + i` (None
    /// continues each one's stream). Returns `(crops, heading_errors, speeds)`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<PyBatch<'py>> {
        let env = &mut self.inner;
        let obs = py
            .detach(|| env.reset(seed))
            .map_err(|e| env_err("reset failed", &e))?;
        let refs: Vec<&Observation> = obs.iter().collect();
        batch(py, &refs, self.crop_size)
    }

    /// Steps every environment with its row of `actions` (`(num_envs, 2)` float32, C
    /// order), in parallel, without the GIL. Finished environments are reset at once
    /// (same-step autoreset): `obs` is then their new episode's first observation.
    ///
    /// Returns `(obs, rewards, terminated, truncated, info, done_idx, final_obs)`: `info`
    /// a dict of `(num_envs,)` arrays (every reward term, roll, pitch, success, ...) of the
    /// step taken; `done_idx` the indices that finished, `final_obs` their last
    /// observations as a `(crops, heading_errors, speeds)` batch in `done_idx` order.
    // pyo3 extracts arguments by value; the borrow guard is what is passed.
    #[allow(clippy::type_complexity, clippy::needless_pass_by_value)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        PyBatch<'py>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
        Bound<'py, PyArray1<i64>>,
        PyBatch<'py>,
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
        let env = &mut self.inner;
        let step = py
            .detach(|| env.step(&acts))
            .map_err(|e| env_err("step failed", &e))?;

        let refs: Vec<&Observation> = step.obs.iter().collect();
        let obs = batch(py, &refs, self.crop_size)?;
        let done: Vec<i64> = (0..n)
            .filter(|&i| step.final_obs[i].is_some())
            .map(|i| i as i64)
            .collect();
        let finals: Vec<&Observation> = step.final_obs.iter().flatten().collect();
        let final_obs = batch(py, &finals, self.crop_size)?;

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
