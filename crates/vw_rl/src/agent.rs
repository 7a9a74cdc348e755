//! The trained policy for driving: frozen encoder + observation normaliser + actor mean,
//! no optimiser, no autodiff. What evaluation and deployment load.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use burn::tensor::{Device, Tensor, TensorData};
use vw_env::{Action, Observation, Policy};

use crate::checkpoint::load_checkpoint;
use crate::config::PpoConfig;
use crate::error::{Result, RlError};
use crate::features::FeatureExtractor;
use crate::network::ActorCritic;
use crate::normalize::RunningMeanStd;
use crate::prior::{ActionPrior, PriorBank};
use crate::tensors::to_vec;
use crate::trainer::{ACT_DIM, load_encoder, to_env_action};

/// Where the bundled trained policy lives inside an asset directory.
pub fn bundled_policy_dir(assets: &Path) -> PathBuf {
    assets.join("policy")
}

/// A trained actor ready to drive (deterministic: the Gaussian's mean, clipped to the
/// action box and scaled by the run's `ppo.action_scale`).
#[derive(Debug)]
pub struct Agent {
    features: FeatureExtractor,
    net: ActorCritic,
    obs_rms: Option<RunningMeanStd>,
    obs_clip: f32,
    action_scale: [f32; ACT_DIM],
    prior: ActionPrior,
    device: Device,
    dir: PathBuf,
}

impl Agent {
    /// Loads a checkpoint or exported policy directory; the encoder is the one its config
    /// names (the bundled one in `assets` by default) and must match the checksum the
    /// policy was trained with.
    pub fn load(dir: &Path, assets: &Path) -> Result<Self> {
        let device = Device::default();
        let ck = load_checkpoint(dir, &device)?;
        let (encoder, sum) = load_encoder(&ck.config, assets)?;
        if sum != ck.manifest.encoder_fnv1a64 {
            return Err(RlError::bad_checkpoint(
                dir,
                format!(
                    "the policy was trained on encoder weights {}, but the encoder found is {sum}",
                    ck.manifest.encoder_fnv1a64
                ),
            ));
        }
        let features = FeatureExtractor::for_config(encoder, &ck.config.ppo);
        if features.dim() != ck.manifest.obs_dim {
            return Err(RlError::bad_checkpoint(
                dir,
                format!(
                    "the network takes {} inputs, the encoder gives {}",
                    ck.manifest.obs_dim,
                    features.dim()
                ),
            ));
        }
        Ok(Self {
            features,
            net: ck.model,
            obs_rms: ck.config.ppo.norm_obs.then_some(ck.manifest.state.obs_rms),
            obs_clip: ck.config.ppo.obs_clip,
            action_scale: ck.config.ppo.action_scale,
            prior: ck.config.ppo.action_prior,
            device,
            dir: dir.to_path_buf(),
        })
    }

    /// An agent from an in-memory network (validation during training); clipping, scale
    /// and prior from `ppo`.
    pub fn from_parts(
        features: FeatureExtractor,
        net: ActorCritic,
        obs_rms: Option<RunningMeanStd>,
        ppo: &PpoConfig,
    ) -> Self {
        Self {
            features,
            net,
            obs_rms,
            obs_clip: ppo.obs_clip,
            action_scale: ppo.action_scale,
            prior: ppo.action_prior,
            device: Device::default(),
            dir: PathBuf::new(),
        }
    }

    /// The directory it was loaded from.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Cells of the square elevation crop it takes (`size * size`).
    pub fn crop_len(&self) -> usize {
        self.features.encoder().crop_len()
    }

    /// Whether it reads the chassis roll and pitch (`ppo.tilt_input`) besides the crop,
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
        let prior = priors.means(obs);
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
            .map(|m| to_env_action([m[0], m[1]], self.action_scale))
            .collect())
    }
}

/// [`Agent`] as a [`Policy`], one episode at a time (the agent is shared; the prior's
/// controller is this policy's own).
#[derive(Debug)]
pub struct LearnedPolicy {
    agent: Arc<Agent>,
    priors: PriorBank,
    errors: usize,
}

impl LearnedPolicy {
    /// Wraps a shared agent.
    pub fn new(agent: Arc<Agent>) -> Self {
        let priors = agent.prior_bank(1);
        Self {
            agent,
            priors,
            errors: 0,
        }
    }

    /// Observations the agent could not act on (and stopped the vehicle instead).
    pub fn errors(&self) -> usize {
        self.errors
    }
}

impl Policy for LearnedPolicy {
    fn name(&self) -> &str {
        "rl"
    }

    /// A new episode: the prior's controller starts afresh.
    fn reset(&mut self) {
        self.priors.reset_all();
    }

    /// The agent's action; a malformed observation (wrong crop size, NaN) stops the
    /// vehicle rather than panicking, and is counted in [`LearnedPolicy::errors`].
    fn act(&mut self, obs: &Observation) -> Action {
        match self
            .agent
            .act_batch(std::slice::from_ref(obs), &mut self.priors)
        {
            Ok(a) => a.first().copied().unwrap_or([0.0, 0.0]),
            Err(_) => {
                self.errors += 1;
                [0.0, 0.0]
            }
        }
    }
}

/// Makes a [`LearnedPolicy`] per evaluation trial (all share one agent).
#[derive(Debug, Clone)]
pub struct LearnedPolicyFactory(pub Arc<Agent>);

impl vw_eval::PolicyFactory for LearnedPolicyFactory {
    fn name(&self) -> String {
        "rl".into()
    }

    fn make(&self) -> Box<dyn Policy> {
        Box::new(LearnedPolicy::new(self.0.clone()))
    }
}
