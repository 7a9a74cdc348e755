//! Batched inference helpers, latent statistics and the reconstruction report.

use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::config::ModelConfig;
use crate::dataset::CropDataset;
use crate::error::{Result, SwaeError};
use crate::model::{Encoder, Swae};

/// Crops per forward pass in the evaluation helpers.
const EVAL_BATCH: usize = 256;

/// Per-dimension statistics of the latent codes, used to standardise them for RL.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatentNorm {
    /// Mean of each latent dimension over the training crops.
    pub mean: Vec<f32>,
    /// Standard deviation of each dimension (floored at 1e-6).
    pub std: Vec<f32>,
}

impl LatentNorm {
    /// Checks lengths and values.
    pub fn validate(&self, latent: usize) -> Result<()> {
        if self.mean.len() != latent || self.std.len() != latent {
            return Err(SwaeError::InvalidInput(format!(
                "normalisation has {} means and {} deviations for latent size {latent}",
                self.mean.len(),
                self.std.len()
            )));
        }
        if self.mean.iter().any(|m| !m.is_finite())
            || self.std.iter().any(|s| !(s.is_finite() && *s > 0.0))
        {
            return Err(SwaeError::InvalidInput(
                "normalisation statistics must be finite with positive deviations".into(),
            ));
        }
        Ok(())
    }
}

pub(crate) fn read_vec<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.try_into_data()
        .map_err(|e| SwaeError::Tensor(format!("{e:?}")))?
        .try_to_vec::<f32>()
        .map_err(|e| SwaeError::Tensor(format!("{e:?}")))
}

pub(crate) fn crops_tensor(
    crops: &[f32],
    n: usize,
    size: usize,
    height_scale: f32,
    device: &Device,
) -> Tensor<4> {
    let inv = 1.0 / height_scale;
    let scaled: Vec<f32> = crops.iter().map(|h| h * inv).collect();
    Tensor::from_data(TensorData::new(scaled, [n, 1, size, size]), device)
}

/// Errors unless `crops` holds a whole number of `size x size` crops.
fn check_whole_crops(crops: &[f32], size: usize) -> Result<()> {
    if crops.len().is_multiple_of(size * size) {
        Ok(())
    } else {
        Err(SwaeError::InvalidInput(format!(
            "{} values is not a whole number of {size} x {size} crops",
            crops.len()
        )))
    }
}

/// Raw (unnormalised) latent codes of `crops` (m), `[n, latent]` row-major.
pub fn encode_raw(
    encoder: &Encoder,
    config: &ModelConfig,
    crops: &[f32],
    size: usize,
    device: &Device,
) -> Result<Vec<f32>> {
    let len = size * size;
    check_whole_crops(crops, size)?;
    let mut out = Vec::with_capacity(crops.len() / len * config.latent);
    for chunk in crops.chunks(EVAL_BATCH * len) {
        let n = chunk.len() / len;
        let x = crops_tensor(chunk, n, size, config.height_scale, device);
        out.extend(read_vec(encoder.forward(x))?);
    }
    Ok(out)
}

/// Reconstructions (m) of `crops` (m), same layout.
pub fn reconstruct(
    model: &Swae,
    config: &ModelConfig,
    crops: &[f32],
    size: usize,
    device: &Device,
) -> Result<Vec<f32>> {
    let len = size * size;
    check_whole_crops(crops, size)?;
    let mut out = Vec::with_capacity(crops.len());
    for chunk in crops.chunks(EVAL_BATCH * len) {
        let n = chunk.len() / len;
        let x = crops_tensor(chunk, n, size, config.height_scale, device);
        let (recon, _) = model.forward(x);
        out.extend(
            read_vec(recon)?
                .into_iter()
                .map(|v| v * config.height_scale),
        );
    }
    Ok(out)
}

/// Reconstruction RMSE (m) over every cell of every crop of `set`.
pub fn reconstruction_rmse(
    model: &Swae,
    config: &ModelConfig,
    set: &CropDataset,
    device: &Device,
) -> Result<f32> {
    let recon = reconstruct(model, config, set.crops(), set.size(), device)?;
    let se: f64 = recon
        .iter()
        .zip(set.crops())
        .map(|(r, c)| f64::from(r - c).powi(2))
        .sum();
    Ok((se / set.crops().len().max(1) as f64).sqrt() as f32)
}

/// Latent statistics of `set` under `encoder`.
pub fn latent_norm(
    encoder: &Encoder,
    config: &ModelConfig,
    set: &CropDataset,
    device: &Device,
) -> Result<LatentNorm> {
    let d = config.latent;
    let z = encode_raw(encoder, config, set.crops(), set.size(), device)?;
    let n = (z.len() / d).max(1) as f64;
    let mut mean = vec![0.0f64; d];
    for row in z.chunks_exact(d) {
        for (m, v) in mean.iter_mut().zip(row) {
            *m += f64::from(*v);
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = vec![0.0f64; d];
    for row in z.chunks_exact(d) {
        for ((s, v), m) in var.iter_mut().zip(row).zip(&mean) {
            *s += (f64::from(*v) - m).powi(2);
        }
    }
    let norm = LatentNorm {
        mean: mean.iter().map(|&m| m as f32).collect(),
        std: var
            .iter()
            .map(|&s| ((s / n).sqrt() as f32).max(1e-6))
            .collect(),
    };
    norm.validate(d)?;
    Ok(norm)
}

/// Reconstruction errors of one group of crops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupEval {
    /// Group name ("all", a source name).
    pub name: String,
    /// Crops in the group.
    pub crops: usize,
    /// SWAE reconstruction RMSE (m).
    pub rmse_m: f32,
    /// RMSE (m) of predicting every cell as the crop's own mean height.
    pub mean_baseline_rmse_m: f32,
    /// RMSE (m) of predicting 0 (the ground height under the vehicle) everywhere.
    pub zero_baseline_rmse_m: f32,
}

/// The held-out reconstruction report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// All crops together.
    pub overall: GroupEval,
    /// Per source terrain.
    pub per_source: Vec<GroupEval>,
}

impl EvalReport {
    /// A Markdown table of the report.
    pub fn to_markdown(&self) -> String {
        let mut s = String::from(
            "| crops | n | SWAE RMSE (mm) | crop-mean baseline (mm) | zero baseline (mm) |\n\
             |---|---|---|---|---|\n",
        );
        for g in std::iter::once(&self.overall).chain(&self.per_source) {
            s.push_str(&format!(
                "| {} | {} | {:.1} | {:.1} | {:.1} |\n",
                g.name,
                g.crops,
                g.rmse_m * 1e3,
                g.mean_baseline_rmse_m * 1e3,
                g.zero_baseline_rmse_m * 1e3
            ));
        }
        s
    }
}

#[derive(Default, Clone, Copy)]
struct Acc {
    n: usize,
    cells: usize,
    se: f64,
    se_mean: f64,
    se_zero: f64,
}

impl Acc {
    fn finish(self, name: String) -> GroupEval {
        let c = self.cells.max(1) as f64;
        GroupEval {
            name,
            crops: self.n,
            rmse_m: (self.se / c).sqrt() as f32,
            mean_baseline_rmse_m: (self.se_mean / c).sqrt() as f32,
            zero_baseline_rmse_m: (self.se_zero / c).sqrt() as f32,
        }
    }
}

/// Reconstruction RMSE of `set` against the crop-mean and zero baselines, overall and per
/// source.
pub fn evaluate(
    model: &Swae,
    config: &ModelConfig,
    set: &CropDataset,
    device: &Device,
) -> Result<EvalReport> {
    let recon = reconstruct(model, config, set.crops(), set.size(), device)?;
    let len = set.crop_len();
    let mut groups = vec![Acc::default(); set.source_names().len()];
    let mut all = Acc::default();
    for (i, (crop, rec)) in set
        .crops()
        .chunks_exact(len)
        .zip(recon.chunks_exact(len))
        .enumerate()
    {
        let mean = crop.iter().map(|&h| f64::from(h)).sum::<f64>() / len as f64;
        let mut a = Acc {
            n: 1,
            cells: len,
            ..Acc::default()
        };
        for (&h, &r) in crop.iter().zip(rec) {
            let h = f64::from(h);
            a.se += (f64::from(r) - h).powi(2);
            a.se_mean += (mean - h).powi(2);
            a.se_zero += h * h;
        }
        for acc in [&mut all, &mut groups[usize::from(set.sources()[i])]] {
            acc.n += a.n;
            acc.cells += a.cells;
            acc.se += a.se;
            acc.se_mean += a.se_mean;
            acc.se_zero += a.se_zero;
        }
    }
    Ok(EvalReport {
        overall: all.finish("all".into()),
        per_source: groups
            .into_iter()
            .zip(set.source_names())
            .filter(|(g, _)| g.n > 0)
            .map(|(g, name)| g.finish(name.clone()))
            .collect(),
    })
}
