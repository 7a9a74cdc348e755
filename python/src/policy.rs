//! `vertiwheel._core.Policy`: a trained policy ([`vw_policy::Agent`]) that turns one
//! observation into one action, for driving the env from Python or a robot's stack.

use std::path::PathBuf;
use std::sync::{Mutex, PoisonError};

use numpy::{PyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use vw_env::Observation;
use vw_policy::{Agent, AgentError, Learner, PriorBank};

use crate::config::resolve_assets;
use crate::errors::{Kind, err};

/// A trained actor (frozen encoder, observation normaliser, actor mean; no noise) and the
/// state of its action prior for one episode at a time.
#[pyclass(module = "vertiwheel._core")]
#[derive(Debug)]
pub struct Policy {
    /// Boxed: `Agent` is 64-byte aligned, more than a Python object's 16 (see below).
    agent: Box<Agent>,
    /// Behind a lock because the prior's controllers are `Send` but not `Sync`, and a
    /// pyclass must be both; `&mut self` methods never contend for it.
    priors: Mutex<PriorBank>,
    crop_size: usize,
}

/// The exception class a policy error belongs to.
fn kind_of(e: &AgentError) -> Kind {
    match e {
        AgentError::Io { .. } => Kind::Asset,
        AgentError::Swae(vw_swae::SwaeError::Io { .. }) => Kind::Asset,
        AgentError::InvalidInput(_) | AgentError::Swae(vw_swae::SwaeError::InvalidInput(_)) => {
            Kind::Observation
        }
        AgentError::Prior(_) => Kind::Observation,
        AgentError::Config { .. }
        | AgentError::WrongLearner { .. }
        | AgentError::NotALearner(_) => Kind::Config,
        _ => Kind::Base,
    }
}

fn rl_err(context: &str, e: &AgentError) -> PyErr {
    err(kind_of(e), format!("{context}: {e}"))
}

/// The prior's controllers (a panic while they were held leaves them usable: the worst is
/// one step of a stale recovery state, and `reset` clears it).
fn unlocked(priors: &mut Mutex<PriorBank>) -> &mut PriorBank {
    priors.get_mut().unwrap_or_else(PoisonError::into_inner)
}

impl Policy {
    /// One observation from a `(crop_size, crop_size)` crop, roll and pitch 0; a crop of
    /// another shape is an `ObservationError`.
    fn observation(
        &self,
        crop: &PyReadonlyArray2<'_, f32>,
        heading_error: f32,
        speed: f32,
    ) -> PyResult<Observation> {
        let n = self.crop_size;
        if crop.shape() != [n, n] {
            return Err(err(
                Kind::Observation,
                format!("crop must have shape ({n}, {n}), got {:?}", crop.shape()),
            ));
        }
        Ok(Observation {
            heading_error,
            speed,
            roll: 0.0,
            pitch: 0.0,
            crop: crop.as_array().iter().copied().collect(),
        })
    }
}

#[pymethods]
impl Policy {
    /// Loads the `learner` policy (`rl`, the paper's end-to-end learner, or
    /// `rl_residual`) in `path`, default its bundled one (`assets/policy` or
    /// `assets/policy_residual`); a policy of the other learner is refused. Its encoder is
    /// the one its config names, by default `assets/swae`. `assets` falls back as the
    /// envs' does (`$VW_ASSET_DIR`, then the checkout).
    #[new]
    #[pyo3(signature = (path=None, assets=None, learner="rl"))]
    fn new(
        py: Python<'_>,
        path: Option<PathBuf>,
        assets: Option<PathBuf>,
        learner: &str,
    ) -> PyResult<Self> {
        let learner = Learner::parse(learner).ok_or_else(|| {
            err(
                Kind::Config,
                format!("unknown learner {learner:?}: use \"rl\" or \"rl_residual\""),
            )
        })?;
        let assets = resolve_assets(assets)?;
        let path = path.unwrap_or_else(|| learner.bundled_dir(&assets));
        if !path.is_dir() {
            return Err(err(
                Kind::Asset,
                format!("policy directory {} does not exist", path.display()),
            ));
        }
        let agent = py
            .detach(|| Agent::load_as(&path, &assets, learner))
            .map_err(|e| rl_err("cannot load the policy", &e))?;
        let priors = agent.prior_bank(1);
        let crop_size = agent.crop_len().isqrt();
        Ok(Self {
            agent: Box::new(agent),
            priors: Mutex::new(priors),
            crop_size,
        })
    }

    /// Starts a new episode: the action prior's controller (stuck recovery) starts afresh.
    fn reset(&mut self) {
        unlocked(&mut self.priors).reset_all();
    }

    /// The action `[speed, steering]` (each in [-1, 1]) for one observation; `roll` and
    /// `pitch` (rad) are needed only by a policy trained with `experimental.tilt_input`.
    // pyo3 extracts arguments by value; the borrow guard is what is passed.
    #[allow(clippy::needless_pass_by_value)]
    #[pyo3(signature = (crop, heading_error, speed, roll=None, pitch=None))]
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        crop: PyReadonlyArray2<'py, f32>,
        heading_error: f32,
        speed: f32,
        roll: Option<f32>,
        pitch: Option<f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let mut obs = self.observation(&crop, heading_error, speed)?;
        (obs.roll, obs.pitch) = match (self.agent.uses_tilt(), roll, pitch) {
            (true, Some(r), Some(p)) => (r, p),
            (true, _, _) => {
                return Err(err(
                    Kind::Observation,
                    "this policy was trained with roll and pitch as input (experimental.tilt_input): \
                     pass roll= and pitch= (rad, as info['roll'] and info['pitch'])",
                ));
            }
            (false, r, p) => (r.unwrap_or(0.0), p.unwrap_or(0.0)),
        };
        let actions = self
            .agent
            .act_batch(std::slice::from_ref(&obs), unlocked(&mut self.priors))
            .map_err(|e| rl_err("cannot act on the observation", &e))?;
        let action = actions
            .first()
            .ok_or_else(|| err(Kind::Base, "the policy returned no action"))?;
        Ok(PyArray1::from_slice(py, action))
    }

    /// The policy's input row for one observation before its normaliser
    /// (`vw_policy::FeatureExtractor`: `[latent, heading_error, speed]`, then the prior's
    /// action for `rl_residual`, then roll and pitch with `experimental.tilt_input`). Steps the
    /// prior's controller like `act` does, so call `reset` first for a fresh episode.
    #[allow(clippy::needless_pass_by_value)]
    #[pyo3(signature = (crop, heading_error, speed, roll=0.0, pitch=0.0))]
    fn features<'py>(
        &mut self,
        py: Python<'py>,
        crop: PyReadonlyArray2<'py, f32>,
        heading_error: f32,
        speed: f32,
        roll: f32,
        pitch: f32,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = Observation {
            roll,
            pitch,
            ..self.observation(&crop, heading_error, speed)?
        };
        let one = std::slice::from_ref(&obs);
        let prior = unlocked(&mut self.priors)
            .means(one)
            .map_err(|e| rl_err("cannot run the action prior", &AgentError::Prior(e)))?;
        let row = self
            .agent
            .features()
            .features(one, &prior)
            .map_err(|e| rl_err("cannot compute the features", &e))?;
        Ok(PyArray1::from_vec(py, row))
    }

    /// Cells per side of the elevation crop it takes.
    #[getter]
    fn crop_size(&self) -> usize {
        self.crop_size
    }

    /// Whether `act` needs `roll` and `pitch`.
    #[getter]
    fn needs_tilt(&self) -> bool {
        self.agent.uses_tilt()
    }

    /// Which learner it is: `rl` or `rl_residual`.
    #[getter]
    fn learner(&self) -> PyResult<&'static str> {
        self.agent
            .learner()
            .map(Learner::name)
            .map_err(|e| rl_err("cannot name the policy", &e))
    }

    /// The directory it was loaded from.
    #[getter]
    fn path(&self) -> String {
        self.agent.dir().display().to_string()
    }
}
// Python allocates objects 16-byte aligned; a pyclass holding a more-aligned value inline
// is written to a misaligned address (undefined behaviour, and a debug build's alignment
// check aborts). `Agent` is 64-byte aligned (burn's tensors), hence the box.
const _: () = assert!(std::mem::align_of::<Policy>() <= 16);
