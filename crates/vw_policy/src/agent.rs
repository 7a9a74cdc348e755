//! The trained policy for driving: frozen encoder + observation normaliser + actor mean,
//! no optimiser, no autodiff. What evaluation and deployment load.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use burn::tensor::{Device, Tensor, TensorData};
use vw_env::{Action, Observation, Policy, PolicyError};
use vw_swae::FrozenEncoder;

use crate::action_map::ActionMap;
use crate::config::{ACT_DIM, PolicyConfig};
use crate::error::{AgentError, Result};
use crate::features::FeatureExtractor;
use crate::learner::Learner;
use crate::network::ActorCritic;
use crate::normalizer::RunningMeanStd;
use crate::policy_dir::load_policy_checkpoint;
use crate::prior::{ActionPrior, PriorBank};
use crate::tensors::to_vec;

/// The frozen encoder in `dir` (the bundled one in `assets` when `None`) and the
/// checksum of its weights.
pub fn load_encoder(dir: Option<&Path>, assets: &Path) -> Result<(Arc<FrozenEncoder>, String)> {
    let dir = dir.map_or_else(|| vw_swae::bundled_encoder_dir(assets), Path::to_path_buf);
    let (_, manifest) = vw_swae::swae_dir::read_manifest(&dir)?;
    let encoder = FrozenEncoder::load(&dir)?;
    Ok((Arc::new(encoder), manifest.weights_fnv1a64))
}

/// A trained actor ready to drive (deterministic: the Gaussian's mean, clipped to the
/// action box and mapped by the run's `ppo.action_scale` and `ppo.speed_output`).
#[derive(Debug)]
pub struct Agent {
    features: FeatureExtractor,
    net: ActorCritic,
    obs_rms: Option<RunningMeanStd>,
    obs_clip: f32,
    action_scale: [f32; ACT_DIM],
    action_map: ActionMap,
    prior: ActionPrior,
    teacher_samples: Option<usize>,
    device: Device,
    dir: PathBuf,
}

impl Agent {
    /// Loads a checkpoint or exported policy directory; the encoder is the one its config
    /// names (the bundled one in `assets` by default) and must match the checksum the
    /// policy was trained with.
    pub fn load(dir: &Path, assets: &Path) -> Result<Self> {
        let device = Device::default();
        let ck = load_policy_checkpoint(dir, &device)?;
        let (encoder, sum) = load_encoder(ck.encoder.as_deref(), assets)?;
        if sum != ck.encoder_fnv1a64 {
            return Err(AgentError::bad_checkpoint(
                dir,
                format!(
                    "the policy was trained on encoder weights {}, but the encoder found is {sum}",
                    ck.encoder_fnv1a64
                ),
            ));
        }
        let features = FeatureExtractor::for_config(encoder, &ck.config);
        if features.dim() != ck.model.obs_dim() {
            return Err(AgentError::bad_checkpoint(
                dir,
                format!(
                    "the network takes {} inputs, the encoder gives {}",
                    ck.model.obs_dim(),
                    features.dim()
                ),
            ));
        }
        let obs_rms = ck.config.norm_obs.then_some(ck.obs_rms);
        let mut agent =
            Self::from_parts(features, ck.model, obs_rms, &ck.config, ck.teacher_samples);
        agent.dir = dir.to_path_buf();
        Ok(agent)
    }

    /// [`Agent::load`], refusing a policy that is not `learner` (an `rl_residual` policy
    /// asked for as `rl`, say).
    pub fn load_as(dir: &Path, assets: &Path, learner: Learner) -> Result<Self> {
        let agent = Self::load(dir, assets)?;
        learner.expect(agent.learner()?, dir)?;
        Ok(agent)
    }

    /// An agent from an in-memory network (validation during training); clipping, scale
    /// and prior from `config`; `teacher_samples` as [`Learner::of`] takes them.
    pub fn from_parts(
        features: FeatureExtractor,
        net: ActorCritic,
        obs_rms: Option<RunningMeanStd>,
        config: &PolicyConfig,
        teacher_samples: Option<usize>,
    ) -> Self {
        Self {
            features,
            net,
            obs_rms,
            obs_clip: config.obs_clip,
            action_scale: config.action_scale,
            action_map: config.action_map(),
            prior: config.action_prior,
            teacher_samples,
            device: Device::default(),
            dir: PathBuf::new(),
        }
    }

    /// The directory it was loaded from (empty for an in-memory agent).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The fixed controller its actions are added to ([`ActionPrior::None`]: the
    /// network alone drives).
    pub fn action_prior(&self) -> ActionPrior {
        self.prior
    }

    /// How its clipped outputs become environment actions (`action_scale`, `speed_output`).
    pub fn action_map(&self) -> ActionMap {
        self.action_map
    }

    /// Which learned approach it is (an error for a policy that is neither).
    pub fn learner(&self) -> Result<Learner> {
        Learner::of(self.prior, self.teacher_samples)
    }

    /// How it turns observations into its input rows (before the normaliser).
    pub fn features(&self) -> &FeatureExtractor {
        &self.features
    }

    /// Cells of the square elevation crop it takes (`size * size`).
    pub fn crop_len(&self) -> usize {
        self.features.encoder().crop_len()
    }

    /// Whether it reads the chassis roll and pitch (`experimental.tilt_input`) besides the crop,
    /// the heading error and the speed.
    pub fn uses_tilt(&self) -> bool {
        self.features.tilt_input()
    }

    /// Fresh prior controllers for `n` simultaneous episodes, to pass to
    /// [`Agent::act_batch`] (reset slot `i` when its episode ends).
    pub fn prior_bank(&self, n: usize) -> PriorBank {
        PriorBank::new(self.prior, n, self.action_scale)
    }

    /// Actions for a batch of observations (one encoder and one MLP call); observation
    /// `i` belongs to the episode of `priors`' slot `i`, whose controller steps once.
    pub fn act_batch(&self, obs: &[Observation], priors: &mut PriorBank) -> Result<Vec<Action>> {
        if obs.is_empty() {
            return Ok(Vec::new());
        }
        let prior = priors.means(obs)?;
        let mut x = self.features.features(obs, &prior)?;
        if let Some(rms) = &self.obs_rms {
            rms.normalize(&mut x, self.obs_clip);
        }
        let n = obs.len();
        let t = Tensor::<2>::from_data(TensorData::new(x, [n, self.features.dim()]), &self.device);
        let prior = Tensor::<2>::from_data(TensorData::new(prior, [n, ACT_DIM]), &self.device);
        let mean = to_vec(self.net.actor_mean(t) + prior)?;
        Ok(mean
            .chunks_exact(ACT_DIM)
            .map(|m| self.action_map.to_env([m[0], m[1]]))
            .collect())
    }
}

/// [`Agent`] as a [`Policy`], one episode at a time (the agent is shared; the prior's
/// controller is this policy's own). Its name is the agent's row in reports: `rl` for
/// the network alone, `rl_residual` for a network over an action prior.
#[derive(Debug)]
pub struct LearnedPolicy {
    agent: Arc<Agent>,
    priors: PriorBank,
    name: String,
}

impl LearnedPolicy {
    /// Wraps a shared agent under the report name `name`.
    pub fn new(agent: Arc<Agent>, name: impl Into<String>) -> Self {
        let priors = agent.prior_bank(1);
        Self {
            agent,
            priors,
            name: name.into(),
        }
    }
}

impl Policy for LearnedPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    /// A new episode: the prior's controller starts afresh.
    fn reset(&mut self) {
        self.priors.reset_all();
    }

    /// The agent's action; a malformed observation (wrong crop size, NaN) or a failed
    /// network call is an error with its cause, never a made-up action.
    fn act(&mut self, obs: &Observation) -> std::result::Result<Action, PolicyError> {
        let actions = self
            .agent
            .act_batch(std::slice::from_ref(obs), &mut self.priors)
            .map_err(|e| PolicyError::caused_by(self.name.clone(), e))?;
        actions
            .first()
            .copied()
            .ok_or_else(|| PolicyError::new(self.name.clone(), "the network returned no action"))
    }
}
