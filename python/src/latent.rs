//! The observation modes: the raw `dict` (crop, heading error, speed) or the paper's
//! `latent` row `[frozen SWAE latent (64), heading_error, speed]` (docs/OBSERVATION.md,
//! steps 1-2), encoded here in Rust so that Python learners need no encoder of their own.

use std::path::{Path, PathBuf};

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use rayon::ThreadPool;
use rayon::prelude::*;
use vw_env::{Observation, ObservationSpace};
use vw_policy::{FeatureExtractor, Learner, load_encoder, load_policy_checkpoint};

use crate::env::obs_to_py;
use crate::errors::{Kind, err};
use crate::vector::batch;

/// What `reset` and `step` return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObsMode {
    /// `{crop, heading_error, speed}`.
    Dict,
    /// `[latent, heading_error, speed]`, float32.
    Latent,
}

impl ObsMode {
    /// `"dict"` or `"latent"`; anything else is a `ConfigError` naming both.
    pub fn parse(mode: &str) -> PyResult<Self> {
        match mode {
            "dict" => Ok(Self::Dict),
            "latent" => Ok(Self::Latent),
            other => Err(err(
                Kind::Config,
                format!(
                    "unknown obs_mode {other:?}: use \"dict\" (crop, heading_error, speed) or \"latent\" (the SWAE latent, heading_error, speed)"
                ),
            )),
        }
    }
}

/// Crops per rayon task when a batch is encoded in parallel: large enough that the
/// encoder's per-call set-up is amortised, small enough to spread 8-64 envs over cores.
const CHUNK: usize = 4;

/// The frozen encoder of a trained `rl` policy, as that policy's feature rows without
/// prior or tilt: exactly the 66 values OBSERVATION.md's step 2 defines.
#[derive(Debug)]
pub struct Latent {
    features: FeatureExtractor,
}

impl Latent {
    /// The encoder the `rl` policy in `policy` (default the bundled `<assets>/policy`)
    /// was trained on, checked against the checksum that policy recorded.
    pub fn load(policy: Option<PathBuf>, assets: &Path) -> PyResult<Self> {
        let dir = policy.unwrap_or_else(|| Learner::Rl.bundled_dir(assets));
        if !dir.is_dir() {
            return Err(err(
                Kind::Asset,
                format!(
                    "obs_mode=\"latent\" needs a trained policy's encoder: policy directory {} does not exist",
                    dir.display()
                ),
            ));
        }
        let ck = load_policy_checkpoint(&dir, &Default::default()).map_err(|e| {
            err(
                Kind::Asset,
                format!("cannot read the policy for the latent: {e}"),
            )
        })?;
        let (encoder, sum) = load_encoder(ck.encoder.as_deref(), assets).map_err(|e| {
            err(
                Kind::Asset,
                format!("cannot load the SWAE encoder for the latent: {e}"),
            )
        })?;
        if sum != ck.encoder_fnv1a64 {
            return Err(err(
                Kind::Config,
                format!(
                    "the policy {} was trained on encoder weights {}, but the encoder found is {sum}",
                    dir.display(),
                    ck.encoder_fnv1a64
                ),
            ));
        }
        Ok(Self {
            features: FeatureExtractor::new(encoder, false, false),
        })
    }

    /// Values per row: the latent size + 2.
    pub fn dim(&self) -> usize {
        self.features.dim()
    }

    /// Rows for `obs`, `[obs.len(), dim]` row-major, chunks encoded in parallel on the
    /// current rayon pool (each crop's latent does not depend on its batch-mates).
    pub fn rows(&self, obs: &[&Observation]) -> PyResult<Vec<f32>> {
        // The extractor takes owned observations; a chunk's copies are made on its thread.
        let parts: Vec<_> = obs
            .par_chunks(CHUNK)
            .map(|c| {
                let owned: Vec<Observation> = c.iter().map(|o| (*o).clone()).collect();
                self.features.features(&owned, &[])
            })
            .collect();
        let mut out = Vec::with_capacity(obs.len() * self.dim());
        for part in parts {
            let rows = part.map_err(|e| {
                err(
                    Kind::Observation,
                    format!("cannot encode the observation: {e}"),
                )
            })?;
            out.extend_from_slice(&rows);
        }
        Ok(out)
    }

    /// `(low, high)` of a row: the standardised latent is unbounded, then the env's
    /// heading-error and speed bounds.
    pub fn bounds(&self, space: &ObservationSpace) -> (Vec<f32>, Vec<f32>) {
        let d = self.features.encoder().latent();
        let mut low = vec![f32::NEG_INFINITY; d];
        let mut high = vec![f32::INFINITY; d];
        low.extend([space.heading_error[0], space.speed[0]]);
        high.extend([space.heading_error[1], space.speed[1]]);
        (low, high)
    }
}

/// Runs `f` on `pool`, or on the global rayon pool when there is none.
pub fn on_pool<R: Send>(pool: Option<&ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// Turns the core's observations into what the chosen mode returns.
#[derive(Debug)]
pub struct Observer {
    latent: Option<Latent>,
    crop_size: usize,
}

impl Observer {
    /// `mode` as [`ObsMode::parse`] reads it; `policy` (latent mode only) as
    /// [`Latent::load`] takes it.
    pub fn new(
        mode: &str,
        policy: Option<PathBuf>,
        assets: &Path,
        crop_size: usize,
    ) -> PyResult<Self> {
        let latent = match ObsMode::parse(mode)? {
            ObsMode::Dict if policy.is_some() => {
                return Err(err(
                    Kind::Config,
                    "latent_policy is only used with obs_mode=\"latent\"",
                ));
            }
            ObsMode::Dict => None,
            ObsMode::Latent => Some(Latent::load(policy, assets)?),
        };
        Ok(Self { latent, crop_size })
    }

    /// One observation: `(crop, heading_error, speed)` or a `(dim,)` float32 row.
    pub fn one<'py>(&self, py: Python<'py>, obs: Observation) -> PyResult<Bound<'py, PyAny>> {
        match &self.latent {
            None => Ok(obs_to_py(py, obs, self.crop_size)?
                .into_pyobject(py)?
                .into_any()),
            Some(l) => {
                let row = py.detach(|| l.rows(&[&obs]))?;
                Ok(PyArray1::from_vec(py, row).into_any())
            }
        }
    }

    /// A batch: `(crops, heading_errors, speeds)` or an `(n, dim)` float32 array, the
    /// latents encoded without the GIL on `pool` (the global rayon pool when None).
    pub fn many<'py>(
        &self,
        py: Python<'py>,
        obs: &[&Observation],
        pool: Option<&ThreadPool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        match &self.latent {
            None => Ok(batch(py, obs, self.crop_size)?
                .into_pyobject(py)?
                .into_any()),
            Some(l) => {
                let rows = py.detach(|| on_pool(pool, || l.rows(obs)))?;
                let rows = Array2::from_shape_vec((obs.len(), l.dim()), rows)
                    .map_err(|e| err(Kind::Base, format!("latent rows: {e}")))?;
                Ok(PyArray2::from_owned_array(py, rows).into_any())
            }
        }
    }

    /// The latent row's `(low, high)`, or None in dict mode.
    pub fn bounds<'py>(
        &self,
        py: Python<'py>,
        space: &ObservationSpace,
    ) -> Option<LatentBounds<'py>> {
        self.latent.as_ref().map(|l| {
            let (low, high) = l.bounds(space);
            (PyArray1::from_vec(py, low), PyArray1::from_vec(py, high))
        })
    }
}

/// `(low, high)` of the latent row.
pub type LatentBounds<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>);
