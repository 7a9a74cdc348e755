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
//! - [`checkpoint`]: config + manifest + burnpack weights, checked on load;
//! - [`FrozenEncoder`]: the inference-only encoder for RL, on a hand-written CPU kernel
//!   (`fast`) with burn as the reference.

pub mod checkpoint;
pub mod config;
pub mod dataset;
mod error;
pub mod eval;
mod fast;
mod frozen;
pub mod model;
pub mod swd;
pub mod train;

use std::path::{Path, PathBuf};

pub use burn::tensor::Device;
pub use checkpoint::{Checkpoint, Manifest, TrainingSummary, load_checkpoint, save_checkpoint};
pub use config::{DatasetConfig, ModelConfig, Prior, SwaeConfig, TrainConfig};
pub use dataset::{CropDataset, generate_datasets};
pub use error::{Result, SwaeError};
pub use eval::{EvalReport, GroupEval, LatentNorm, evaluate};
pub use fast::LayerTimes;
pub use frozen::FrozenEncoder;
pub use model::Swae;
pub use train::{EpochRecord, Progress, StepLosses, Trained, Trainer, train};

/// Where the bundled pretrained encoder lives inside an asset directory.
pub fn bundled_encoder_dir(assets: &Path) -> PathBuf {
    assets.join("swae")
}

/// FNV-1a 64-bit hash (file checksums).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let file = path
        .file_name()
        .map_or_else(|| "out".into(), |f| f.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{file}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| SwaeError::io("writing", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        SwaeError::io("renaming into", path, e)
    })
}
