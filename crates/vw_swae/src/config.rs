//! Every hyper-parameter of SWAE pretraining, in one TOML-serialisable struct.
//!
//! The defaults are the bundled encoder's (`assets/swae/config.toml`) but for
//! `dataset.held_out_scans`, which leaves the held-out scans out of any retrain; they train
//! in a few minutes on a 2-core CPU. Units are in the field docs.

use std::path::Path;

use serde::{Deserialize, Serialize};
use vw_terrain::{CropConfig, HELD_OUT_SCANS, OffMap};

use crate::error::{Result, SwaeError};

/// The whole SWAE pretraining configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwaeConfig {
    /// Master seed: data set poses, weight initialisation, batch order, prior samples and
    /// projections all derive from it (separate ChaCha8 streams). Same seed, same build ->
    /// same weights.
    pub seed: u64,
    /// Which crops the encoder is trained on.
    pub dataset: DatasetConfig,
    /// Network shape.
    pub model: ModelConfig,
    /// Optimisation and loss.
    pub train: TrainConfig,
}

impl Default for SwaeConfig {
    fn default() -> Self {
        Self {
            seed: 7,
            dataset: DatasetConfig::default(),
            model: ModelConfig::default(),
            train: TrainConfig::default(),
        }
    }
}

/// Crop data set: where the 64 x 64 training and held-out crops come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetConfig {
    /// Number of training crops. Default 16384.
    pub train_crops: usize,
    /// Number of held-out crops (a separate random stream of poses). Default 1024.
    pub heldout_crops: usize,
    /// Curriculum stages to crop from (1..=4). Default all four.
    pub stages: Vec<usize>,
    /// Also crop from the bundled real testbed scans. Default true.
    pub include_scans: bool,
    /// Fraction of crops taken from the real scans when they are included, in [0, 1].
    /// Default 0.2; the rest is spread evenly over the stages.
    pub scan_fraction: f32,
    /// Testbed scans (by number, `scan_NN.bmp`) left out of the crops, so that results on
    /// them stay results on unseen rock. Default `vw_terrain::HELD_OUT_SCANS` (10, 11, 12);
    /// the bundled encoder predates it and says `[]` (it saw all 13 scans).
    pub held_out_scans: Vec<u32>,
    /// Poses are drawn at least this far inside the map edge (m). Default 0.1.
    pub edge_margin: f32,
    /// Crop geometry (cells, spacing, off-map value); must match the environment's.
    pub crop: CropConfig,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        Self {
            train_crops: 16384,
            heldout_crops: 1024,
            stages: vec![1, 2, 3, 4],
            include_scans: true,
            scan_fraction: 0.2,
            held_out_scans: HELD_OUT_SCANS.to_vec(),
            edge_margin: 0.1,
            crop: CropConfig::default(),
        }
    }
}

/// Encoder/decoder shape.
///
/// Encoder: `channels.len()` convolutions (kernel 4, stride 2, padding 1, leaky ReLU), each
/// halving the crop, then a linear layer to `latent`. Decoder: the mirror image, with
/// transposed convolutions and a linear last layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelConfig {
    /// Latent size. Default 64, as the original.
    pub latent: usize,
    /// Output channels of each encoder convolution. Default `[4, 8, 16, 32]` (64 -> 4 cells):
    /// about 0.5 M multiply-adds per crop, sized for the per-step cost in RL.
    pub channels: Vec<usize>,
    /// Heights are divided by this before entering the network (m). Default 0.1.
    pub height_scale: f32,
    /// Negative slope of the leaky ReLUs. Default 0.2.
    pub leaky_slope: f32,
}

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            latent: 64,
            channels: vec![4, 8, 16, 32],
            height_scale: 0.1,
            leaky_slope: 0.2,
        }
    }
}

/// Distribution the latent codes are pushed towards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prior {
    /// Standard normal in every dimension.
    Normal,
    /// Uniform in [-1, 1] in every dimension.
    Uniform,
}

/// Optimisation and loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Passes over the training crops. Default 10.
    pub epochs: usize,
    /// Crops per step. Default 64.
    pub batch_size: usize,
    /// Adam learning rate at the start. Default 5e-3.
    pub learning_rate: f64,
    /// The learning rate decays on a cosine to this fraction of its start. Default 0.05.
    pub final_lr_fraction: f64,
    /// Weight of the L1 reconstruction term (added to the MSE). Default 0.
    pub l1_weight: f32,
    /// Weight lambda of the sliced Wasserstein term. Default 1.0.
    pub swd_weight: f32,
    /// Random projections L per step. Default 200, as the original.
    pub projections: usize,
    /// Power p of the sliced Wasserstein distance, >= 1. Default 2, as the original.
    pub swd_power: f32,
    /// Prior of the latent codes. Default normal.
    pub prior: Prior,
    /// Crops of the training set used to compute the latent normalisation statistics
    /// (0 = all). Default 0.
    pub norm_crops: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            epochs: 10,
            batch_size: 64,
            learning_rate: 5e-3,
            final_lr_fraction: 0.05,
            l1_weight: 0.0,
            swd_weight: 1.0,
            projections: 200,
            swd_power: 2.0,
            prior: Prior::Normal,
            norm_crops: 0,
        }
    }
}

impl SwaeConfig {
    /// Parses TOML text (unknown fields are an error) and validates it.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        let config: Self = toml::from_str(text).map_err(|e| SwaeError::ConfigParse {
            origin: origin.to_string(),
            source: Box::new(e),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and validates a TOML file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| SwaeError::io("reading", path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Serialises to TOML.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|source| SwaeError::Serialize {
            what: "SWAE config".into(),
            source,
        })
    }

    /// Checks every value; NaN and infinities are rejected everywhere.
    pub fn validate(&self) -> Result<()> {
        self.dataset.validate()?;
        self.model.validate(self.dataset.crop.size)?;
        self.train.validate()
    }
}

impl DatasetConfig {
    /// Checks the data set settings.
    pub fn validate(&self) -> Result<()> {
        if self.train_crops == 0 {
            return Err(SwaeError::invalid("dataset.train_crops", 0, "must be > 0"));
        }
        if self.stages.is_empty() && !self.include_scans {
            return Err(SwaeError::invalid(
                "dataset.stages",
                "[]",
                "need at least one stage or include_scans = true",
            ));
        }
        for &s in &self.stages {
            if !(1..=4).contains(&s) {
                return Err(SwaeError::invalid("dataset.stages", s, "stages are 1..=4"));
            }
        }
        let f = self.scan_fraction;
        vw_range::unit("dataset.scan_fraction", f)?;
        if self.stages.is_empty() && self.include_scans && f < 1.0 {
            return Err(SwaeError::invalid(
                "dataset.scan_fraction",
                f,
                "must be 1 when no stages are listed",
            ));
        }
        let bundled = vw_terrain::testbed_scans()?;
        if let Some(&n) = self.held_out_scans.iter().find(|n| !bundled.contains(n)) {
            return Err(SwaeError::invalid(
                "dataset.held_out_scans",
                n,
                "not a bundled testbed scan (1-12, 19)",
            ));
        }
        vw_range::non_negative("dataset.edge_margin", self.edge_margin)?;
        let c = &self.crop;
        if c.size < 2 || c.size > 1024 {
            return Err(SwaeError::invalid(
                "dataset.crop.size",
                c.size,
                "must be in 2..=1024",
            ));
        }
        vw_range::positive("dataset.crop.cell_size", c.cell_size)?;
        if let OffMap::Height(h) = c.off_map
            && !h.is_finite()
        {
            return Err(SwaeError::invalid(
                "dataset.crop.off_map",
                h,
                "must be finite",
            ));
        }
        Ok(())
    }
}

impl ModelConfig {
    /// Checks the model settings against the crop side `size`.
    pub fn validate(&self, size: usize) -> Result<()> {
        if self.latent == 0 || self.latent > 4096 {
            return Err(SwaeError::invalid(
                "model.latent",
                self.latent,
                "must be in 1..=4096",
            ));
        }
        if self.channels.is_empty() || self.channels.len() > 8 {
            return Err(SwaeError::invalid(
                "model.channels",
                format!("{:?}", self.channels),
                "need 1..=8 convolution layers",
            ));
        }
        if let Some(&c) = self.channels.iter().find(|&&c| c == 0 || c > 1024) {
            return Err(SwaeError::invalid(
                "model.channels",
                c,
                "each must be in 1..=1024",
            ));
        }
        let factor = 1usize << self.channels.len();
        if !size.is_multiple_of(factor) {
            return Err(SwaeError::invalid(
                "model.channels",
                format!("{:?}", self.channels),
                format!(
                    "{} stride-2 layers need a crop side divisible by {factor}, got {size}",
                    self.channels.len()
                ),
            ));
        }
        vw_range::positive("model.height_scale", self.height_scale)?;
        let s = self.leaky_slope;
        if !(s.is_finite() && (0.0..1.0).contains(&s)) {
            return Err(SwaeError::invalid(
                "model.leaky_slope",
                s,
                "must be in [0, 1)",
            ));
        }
        Ok(())
    }

    /// Cells per side of the last encoder feature map.
    pub fn bottleneck_side(&self, size: usize) -> usize {
        size >> self.channels.len()
    }
}

impl TrainConfig {
    /// Checks the optimisation settings.
    pub fn validate(&self) -> Result<()> {
        if self.epochs == 0 {
            return Err(SwaeError::invalid("train.epochs", 0, "must be > 0"));
        }
        if self.batch_size < 2 {
            return Err(SwaeError::invalid(
                "train.batch_size",
                self.batch_size,
                "must be >= 2 (the Wasserstein term compares batches)",
            ));
        }
        vw_range::positive("train.learning_rate", self.learning_rate)?;
        let f = self.final_lr_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(SwaeError::invalid(
                "train.final_lr_fraction",
                f,
                "must be in (0, 1]",
            ));
        }
        vw_range::non_negative("train.l1_weight", self.l1_weight)?;
        vw_range::non_negative("train.swd_weight", self.swd_weight)?;
        if self.projections == 0 {
            return Err(SwaeError::invalid("train.projections", 0, "must be > 0"));
        }
        let p = self.swd_power;
        if !(p.is_finite() && p >= 1.0) {
            return Err(SwaeError::invalid(
                "train.swd_power",
                p,
                "must be finite and >= 1",
            ));
        }
        Ok(())
    }
}
