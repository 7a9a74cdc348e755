//! Vertiwheel's learning stack on [burn](https://burn.dev) (pure-Rust `flex` CPU backend):
//! the Sliced-Wasserstein Autoencoder (SWAE) that compresses the 64 x 64 local elevation
//! crop into a latent vector for the policy (paper section III-C), and the building blocks
//! the PPO learner reuses.
//!
//! - [`dataset`]: seeded crop data sets from the curriculum stages and real scans, and
//!   their checked `.vwcrops` file format;
//! - [`model`]: the convolutional encoder/decoder;
//! - [`swd`]: the sliced Wasserstein distance;
//! - [`train`]: pretraining (Adam, cosine learning rate, per-epoch log);
//! - [`eval`]: reconstruction RMSE against the crop-mean baseline, latent statistics;
//! - [`swae_dir`]: config + manifest + burnpack weights, checked on load;
//! - [`FrozenEncoder`]: the inference-only encoder for RL, on a hand-written CPU kernel
//!   (`fast`) with burn as the reference.

pub mod config;
pub mod dataset;
mod error;
pub mod eval;
mod fast;
mod frozen;
pub mod model;
pub mod swae_dir;
pub mod swd;
pub mod train;

use std::path::{Path, PathBuf};

pub use burn::tensor::Device;
pub use config::{DatasetConfig, ModelConfig, Prior, SwaeConfig, TrainConfig};
pub use dataset::{CropDataset, generate_datasets};
pub use error::{Result, SwaeError};
pub use eval::{EvalReport, GroupEval, LatentNorm, evaluate};
pub use fast::LayerTimes;
pub use frozen::FrozenEncoder;
pub use model::Swae;
pub use swae_dir::{Checkpoint, Manifest, TrainingSummary, load_checkpoint, save_checkpoint};
pub use train::{EpochRecord, Progress, StepLosses, Trained, Trainer, train};

/// Where the bundled pretrained encoder lives inside an asset directory.
pub fn bundled_encoder_dir(assets: &Path) -> PathBuf {
    assets.join("swae")
}

/// [`vw_files::write_atomic`], its error as a [`SwaeError`].
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    vw_files::write_atomic(path, bytes).map_err(|e| SwaeError::io(e.action, &e.path, e.source))
}
