//! The frozen encoder RL uses: crops in, standardised latent vectors out, no autodiff.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use burn::tensor::Device;

use crate::config::ModelConfig;
use crate::error::{Result, SwaeError};
use crate::eval::{LatentNorm, crops_tensor, read_vec};
use crate::fast::{FastEncoder, LayerTimes};
use crate::model::Encoder;
use crate::swae_dir::load_checkpoint;

/// A pretrained SWAE encoder with its latent normalisation, ready for inference.
///
/// `encode_batch` maps `B` crops (`B * size * size` heights in metres, each crop row-major
/// as [`vw_terrain::CropSampler`] writes it, relative to the ground under the vehicle) to
/// `B * latent` values `(z - mean) / std`, with the per-dimension statistics of the
/// training crops saved in the checkpoint.
///
/// It runs on a hand-written CPU kernel (the weights copied from the burn encoder at
/// load); [`encode_batch_reference`](Self::encode_batch_reference) runs the same weights
/// through burn, and the two agree to rounding (the tests hold them within 1e-4).
#[derive(Debug)]
pub struct FrozenEncoder {
    encoder: Encoder,
    fast: FastEncoder,
    model: ModelConfig,
    size: usize,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    norm: LatentNorm,
    device: Device,
    /// `encode_batch` runs the burn reference instead of the fast kernel (benchmarks).
    reference: AtomicBool,
}

impl FrozenEncoder {
    /// Makes [`encode_batch`](Self::encode_batch) run the burn reference path (`true`)
    /// or the fast kernel (`false`, the default): the benchmarks time whole pipelines
    /// with either.
    pub fn use_reference_path(&self, on: bool) {
        self.reference.store(on, Ordering::Relaxed);
    }

    /// Loads the encoder of a checkpoint directory on the default (CPU) device.
    pub fn load(dir: impl AsRef<Path>) -> Result<Self> {
        Self::load_on(dir, &Device::default())
    }

    /// Loads the bundled pretrained encoder, `<assets>/swae`.
    pub fn load_bundled(assets: &Path) -> Result<Self> {
        Self::load(crate::bundled_encoder_dir(assets))
    }

    /// Loads the encoder of a checkpoint directory on `device` (autodiff is stripped).
    pub fn load_on(dir: impl AsRef<Path>, device: &Device) -> Result<Self> {
        let device = device.clone().inner();
        let ck = load_checkpoint(dir, &device)?;
        let size = ck.manifest.crop_size;
        Self::from_parts(
            &ck.model.encoder,
            ck.config.model,
            size,
            ck.manifest.norm,
            &device,
        )
    }

    /// Wraps an encoder (moved to `device` without autodiff) with its statistics.
    pub fn from_parts(
        encoder: &Encoder,
        model: ModelConfig,
        size: usize,
        norm: LatentNorm,
        device: &Device,
    ) -> Result<Self> {
        use burn::module::Module;
        model.validate(size)?;
        norm.validate(model.latent)?;
        if encoder.latent() != model.latent {
            return Err(SwaeError::InvalidInput(format!(
                "encoder outputs {} values, config latent is {}",
                encoder.latent(),
                model.latent
            )));
        }
        let device = device.clone().inner();
        let encoder = encoder.valid().to_device(&device);
        let fast = FastEncoder::new(&encoder, size, model.height_scale)?;
        Ok(Self {
            encoder,
            fast,
            size,
            mean: norm.mean.clone(),
            inv_std: norm.std.iter().map(|s| 1.0 / s).collect(),
            norm,
            model,
            device,
            reference: AtomicBool::new(false),
        })
    }

    /// Latent size.
    pub fn latent(&self) -> usize {
        self.model.latent
    }

    /// Crop side (cells).
    pub fn crop_size(&self) -> usize {
        self.size
    }

    /// Values per crop.
    pub fn crop_len(&self) -> usize {
        self.size * self.size
    }

    /// The instruction set the fast kernel uses (`"AVX2 + FMA"` where the CPU has them,
    /// else `"portable"`).
    pub fn kernel(&self) -> &'static str {
        self.fast.isa_name()
    }

    /// The normalisation statistics.
    pub fn norm(&self) -> &LatentNorm {
        &self.norm
    }

    /// Standardised latents of `batch` crops, `batch * latent` values row-major.
    pub fn encode_batch(&self, crops: &[f32], batch: usize) -> Result<Vec<f32>> {
        let mut out = vec![0.0; batch * self.latent()];
        self.encode_batch_into(crops, batch, &mut out)?;
        Ok(out)
    }

    /// Like [`encode_batch`](Self::encode_batch), into `out` (`batch * latent` values).
    pub fn encode_batch_into(&self, crops: &[f32], batch: usize, out: &mut [f32]) -> Result<()> {
        if self.reference.load(Ordering::Relaxed) {
            return self.encode_batch_reference_into(crops, batch, out);
        }
        self.check(crops, batch, out)?;
        self.fast.encode_raw_into(crops, batch, out, None);
        self.standardise(out);
        Ok(())
    }

    /// Like [`encode_batch_into`](Self::encode_batch_into), also returning the time each
    /// stage of the fast kernel took (summed over the batch; the clock reads cost about
    /// 0.1 us per crop).
    pub fn encode_batch_profiled(
        &self,
        crops: &[f32],
        batch: usize,
        out: &mut [f32],
    ) -> Result<LayerTimes> {
        self.check(crops, batch, out)?;
        let mut times = LayerTimes::default();
        self.fast
            .encode_raw_into(crops, batch, out, Some(&mut times));
        let t = Instant::now();
        self.standardise(out);
        times.norm = t.elapsed();
        Ok(times)
    }

    /// [`encode_batch`](Self::encode_batch) through burn's backend (the reference the fast
    /// kernel is tested and benchmarked against).
    pub fn encode_batch_reference(&self, crops: &[f32], batch: usize) -> Result<Vec<f32>> {
        let mut out = vec![0.0; batch * self.latent()];
        self.encode_batch_reference_into(crops, batch, &mut out)?;
        Ok(out)
    }

    /// Like [`encode_batch_reference`](Self::encode_batch_reference), into `out`.
    pub fn encode_batch_reference_into(
        &self,
        crops: &[f32],
        batch: usize,
        out: &mut [f32],
    ) -> Result<()> {
        self.check(crops, batch, out)?;
        let x = crops_tensor(
            crops,
            batch,
            self.size,
            self.model.height_scale,
            &self.device,
        );
        let z = read_vec(self.encoder.forward(x))?;
        if z.len() != out.len() {
            return Err(SwaeError::Tensor(format!(
                "encoder returned {} values, expected {}",
                z.len(),
                out.len()
            )));
        }
        out.copy_from_slice(&z);
        self.standardise(out);
        Ok(())
    }

    /// Errors unless `crops` holds `batch >= 1` finite crops and `out` their latents.
    fn check(&self, crops: &[f32], batch: usize, out: &[f32]) -> Result<()> {
        let len = self.crop_len();
        let d = self.latent();
        if batch == 0 || crops.len() != batch * len {
            return Err(SwaeError::InvalidInput(format!(
                "encode_batch: {} values for {batch} crops of {len}",
                crops.len()
            )));
        }
        if out.len() != batch * d {
            return Err(SwaeError::InvalidInput(format!(
                "encode_batch: output holds {} values, need {batch} x {d}",
                out.len()
            )));
        }
        // Branch-free within a chunk, so the check vectorises.
        let finite = |c: &[f32]| c.iter().fold(true, |ok, h| ok & h.is_finite());
        if !crops.chunks(1024).all(finite) {
            return Err(SwaeError::InvalidInput(
                "encode_batch: non-finite crop height".into(),
            ));
        }
        Ok(())
    }

    /// `(z - mean) / std` in place, row by row.
    fn standardise(&self, z: &mut [f32]) {
        for row in z.chunks_exact_mut(self.latent()) {
            for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.inv_std) {
                *v = (*v - m) * s;
            }
        }
    }
}
