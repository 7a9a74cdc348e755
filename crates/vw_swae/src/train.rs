//! SWAE pretraining: Adam on reconstruction MSE (+ optional L1) + lambda * sliced
//! Wasserstein distance between each batch of latent codes and prior samples.

use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::SwaeConfig;
use crate::dataset::CropDataset;
use crate::error::{Result, SwaeError};
use crate::eval::{LatentNorm, latent_norm, reconstruction_rmse};
use crate::model::Swae;
use crate::swd::{matrix, prior_samples, random_projections, sliced_wasserstein};

/// ChaCha8 stream of the batch order.
pub const SHUFFLE_STREAM: u64 = 20;
/// ChaCha8 stream of prior samples and projection directions.
pub const LOSS_STREAM: u64 = 21;

/// Loss terms of one step (network units: heights / `height_scale`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepLosses {
    /// Total loss.
    pub loss: f32,
    /// Mean squared reconstruction error.
    pub mse: f32,
    /// Mean absolute reconstruction error.
    pub l1: f32,
    /// Sliced Wasserstein term (before lambda).
    pub swd: f32,
}

/// One line of the training log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochRecord {
    /// Epoch, from 1.
    pub epoch: usize,
    /// Optimiser steps so far.
    pub steps: usize,
    /// Learning rate at the epoch's last step.
    pub lr: f64,
    /// Mean loss terms over the epoch's steps.
    pub losses: StepLosses,
    /// Training reconstruction RMSE (m), from the epoch's mean MSE.
    pub train_rmse_m: f32,
    /// Held-out reconstruction RMSE (m) at the end of the epoch, if a held-out set was given.
    pub heldout_rmse_m: Option<f32>,
    /// Seconds since training started.
    pub wall_s: f64,
}

impl EpochRecord {
    /// CSV header matching [`csv_line`](Self::csv_line).
    pub const CSV_HEADER: &'static str =
        "epoch,steps,lr,loss,mse,l1,swd,train_rmse_m,heldout_rmse_m,wall_s";

    /// One CSV line (no newline).
    pub fn csv_line(&self) -> String {
        format!(
            "{},{},{:.6e},{:.6},{:.6},{:.6},{:.6},{:.6},{},{:.2}",
            self.epoch,
            self.steps,
            self.lr,
            self.losses.loss,
            self.losses.mse,
            self.losses.l1,
            self.losses.swd,
            self.train_rmse_m,
            self.heldout_rmse_m
                .map_or(String::new(), |r| format!("{r:.6}")),
            self.wall_s
        )
    }
}

/// Where training is, for progress bars.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Current epoch, from 1.
    pub epoch: usize,
    /// Total epochs.
    pub epochs: usize,
    /// Steps done in total.
    pub step: usize,
    /// Total steps.
    pub total_steps: usize,
    /// Loss terms of the last step.
    pub last: StepLosses,
}

/// Result of [`train`].
#[derive(Debug)]
pub struct Trained {
    /// The trained network, on the plain (non-autodiff) device.
    pub model: Swae,
    /// Per-dimension latent statistics over the training crops.
    pub norm: LatentNorm,
    /// One record per epoch.
    pub log: Vec<EpochRecord>,
    /// Wall time of the whole run, normalisation statistics included (s).
    pub wall_s: f64,
}

/// The optimisation state: network, Adam, and the seeded stream for prior samples and
/// projections.
pub struct Trainer {
    /// Always `Some` between calls; taken out while the optimiser steps it.
    model: Option<Swae>,
    optim: ModuleOptimizer,
    config: SwaeConfig,
    size: usize,
    device: Device,
    loss_rng: ChaCha8Rng,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("model", &self.model)
            .field("size", &self.size)
            .field("device", &self.device)
            .finish_non_exhaustive()
    }
}

impl Trainer {
    /// A fresh network for crops of side `size` on `device` (made autodiff here).
    pub fn new(config: &SwaeConfig, size: usize, device: &Device) -> Result<Self> {
        config.validate()?;
        if size != config.dataset.crop.size {
            return Err(SwaeError::InvalidInput(format!(
                "crops of side {size}, but the config's crop size is {}",
                config.dataset.crop.size
            )));
        }
        let device = device.clone().autodiff();
        let model = Swae::new(&config.model, size, config.seed, &device)?;
        let optim = AdamConfig::new().init();
        let mut loss_rng = ChaCha8Rng::seed_from_u64(config.seed);
        loss_rng.set_stream(LOSS_STREAM);
        Ok(Self {
            model: Some(model),
            optim,
            config: config.clone(),
            size,
            device,
            loss_rng,
        })
    }

    /// The network (autodiff device).
    pub fn model(&self) -> Result<&Swae> {
        self.model
            .as_ref()
            .ok_or_else(|| SwaeError::Training("the model was lost in a failed step".into()))
    }

    /// One Adam step on `batch` crops (metres, `n * size * size` values) at learning rate `lr`.
    pub fn step(&mut self, crops: &[f32], n: usize, lr: f64) -> Result<StepLosses> {
        let len = self.size * self.size;
        if n < 2 || crops.len() != n * len {
            return Err(SwaeError::InvalidInput(format!(
                "a step needs >= 2 crops of {len} values, got {} values for {n}",
                crops.len()
            )));
        }
        let t = &self.config.train;
        let latent = self.config.model.latent;
        let inv = 1.0 / self.config.model.height_scale;
        let scaled: Vec<f32> = crops.iter().map(|h| h * inv).collect();
        let x: Tensor<4> = Tensor::from_data(
            TensorData::new(scaled, [n, 1, self.size, self.size]),
            &self.device,
        );
        let (recon, z) = self.model()?.forward(x.clone());
        let diff = recon - x;
        let mse = diff.clone().square().mean();
        let l1 = diff.abs().mean();
        let prior = matrix(
            prior_samples(&mut self.loss_rng, t.prior, n, latent),
            n,
            latent,
            &self.device,
        );
        let theta = matrix(
            random_projections(&mut self.loss_rng, latent, t.projections),
            latent,
            t.projections,
            &self.device,
        );
        let swd = sliced_wasserstein(z, prior, theta, t.swd_power);
        let loss =
            mse.clone() + l1.clone().mul_scalar(t.l1_weight) + swd.clone().mul_scalar(t.swd_weight);
        let losses = StepLosses {
            loss: scalar(&loss)?,
            mse: scalar(&mse)?,
            l1: scalar(&l1)?,
            swd: scalar(&swd)?,
        };
        if !losses.loss.is_finite() {
            return Err(SwaeError::Training(format!(
                "non-finite loss {losses:?}; lower train.learning_rate"
            )));
        }
        let model = self
            .model
            .take()
            .ok_or_else(|| SwaeError::Training("the model was lost in a failed step".into()))?;
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        self.model = Some(self.optim.step(lr, model, grads));
        Ok(losses)
    }

    /// Consumes the trainer, returning the network on the plain device.
    pub fn into_model(self) -> Result<Swae> {
        Ok(self.model()?.valid())
    }
}

fn scalar(t: &Tensor<1>) -> Result<f32> {
    t.clone()
        .try_into_scalar::<f32>()
        .map_err(|e| SwaeError::Tensor(format!("{e:?}")))
}

/// Cosine decay from `lr0` to `lr0 * final_fraction` over `total` steps.
pub fn cosine_lr(lr0: f64, final_fraction: f64, step: usize, total: usize) -> f64 {
    let t = if total <= 1 {
        1.0
    } else {
        step as f64 / (total - 1) as f64
    };
    lr0 * (final_fraction + (1.0 - final_fraction) * 0.5 * (1.0 + (std::f64::consts::PI * t).cos()))
}

/// Trains an SWAE on `train` with `config`, evaluating `heldout` after every epoch, then
/// computes the latent normalisation statistics on the training crops.
pub fn train(
    config: &SwaeConfig,
    train: &CropDataset,
    heldout: Option<&CropDataset>,
    device: &Device,
    mut progress: impl FnMut(&Progress),
) -> Result<Trained> {
    let start = Instant::now();
    let size = train.size();
    let mut trainer = Trainer::new(config, size, device)?;
    let tc = &config.train;
    let bs = tc.batch_size.min(train.len());
    check_sets(train, heldout, bs)?;
    let mut schedule = Schedule::new(config, train, bs);
    let mut log = Vec::with_capacity(tc.epochs);
    for epoch in 1..=tc.epochs {
        let (mean, lr) = schedule.epoch(&mut trainer, train, config, epoch, &mut progress)?;
        let heldout_rmse_m = heldout_rmse(&trainer, config, heldout, device)?;
        log.push(EpochRecord {
            epoch,
            steps: schedule.step,
            lr,
            losses: mean,
            train_rmse_m: mean.mse.sqrt() * config.model.height_scale,
            heldout_rmse_m,
            wall_s: start.elapsed().as_secs_f64(),
        });
    }
    let model = trainer.into_model()?;
    let norm = training_norm(&model, config, train, device)?;
    Ok(Trained {
        model,
        norm,
        log,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// A batch needs at least two crops (the sliced Wasserstein term compares a batch with
/// prior samples), and held-out crops must have the training crops' side.
fn check_sets(train: &CropDataset, heldout: Option<&CropDataset>, bs: usize) -> Result<()> {
    let size = train.size();
    if bs < 2 {
        return Err(SwaeError::InvalidInput(format!(
            "{} training crops; need at least 2",
            train.len()
        )));
    }
    if let Some(h) = heldout
        && h.size() != size
    {
        return Err(SwaeError::InvalidInput(format!(
            "held-out crops are {0} x {0}, training crops {size} x {size}",
            h.size()
        )));
    }
    Ok(())
}

/// What carries from one epoch to the next: the batch order and the seeded stream that
/// reshuffles it, the batch buffer, and the optimiser steps taken so far out of the
/// total that the cosine schedule spans.
struct Schedule {
    order: Vec<usize>,
    shuffle: ChaCha8Rng,
    batch: Vec<f32>,
    bs: usize,
    steps_per_epoch: usize,
    step: usize,
    total: usize,
}

impl Schedule {
    fn new(config: &SwaeConfig, train: &CropDataset, bs: usize) -> Self {
        let steps_per_epoch = train.len() / bs;
        let mut shuffle = ChaCha8Rng::seed_from_u64(config.seed);
        shuffle.set_stream(SHUFFLE_STREAM);
        Self {
            order: (0..train.len()).collect(),
            shuffle,
            batch: vec![0.0f32; bs * train.crop_len()],
            bs,
            steps_per_epoch,
            step: 0,
            total: steps_per_epoch * config.train.epochs,
        }
    }

    /// One epoch: a Fisher-Yates reshuffle of the order, then one Adam step per full
    /// batch (a last partial batch is dropped). Returns the mean loss terms over the
    /// epoch's steps and the learning rate of its last step.
    fn epoch(
        &mut self,
        trainer: &mut Trainer,
        train: &CropDataset,
        config: &SwaeConfig,
        epoch: usize,
        progress: &mut impl FnMut(&Progress),
    ) -> Result<(StepLosses, f64)> {
        let tc = &config.train;
        for i in (1..self.order.len()).rev() {
            let j = self.shuffle.random_range(0..=i);
            self.order.swap(i, j);
        }
        let len = train.crop_len();
        let mut sum = StepLosses::default();
        let mut lr = tc.learning_rate;
        for chunk in self.order.chunks_exact(self.bs) {
            for (dst, &idx) in self.batch.chunks_exact_mut(len).zip(chunk) {
                dst.copy_from_slice(train.crop(idx));
            }
            lr = cosine_lr(
                tc.learning_rate,
                tc.final_lr_fraction,
                self.step,
                self.total,
            );
            let l = trainer.step(&self.batch, self.bs, lr)?;
            sum.loss += l.loss;
            sum.mse += l.mse;
            sum.l1 += l.l1;
            sum.swd += l.swd;
            self.step += 1;
            progress(&Progress {
                epoch,
                epochs: tc.epochs,
                step: self.step,
                total_steps: self.total,
                last: l,
            });
        }
        let k = self.steps_per_epoch.max(1) as f32;
        let mean = StepLosses {
            loss: sum.loss / k,
            mse: sum.mse / k,
            l1: sum.l1 / k,
            swd: sum.swd / k,
        };
        Ok((mean, lr))
    }
}

/// Reconstruction RMSE (m) of the current network on the held-out crops; `None` without
/// a held-out set or with an empty one.
fn heldout_rmse(
    trainer: &Trainer,
    config: &SwaeConfig,
    heldout: Option<&CropDataset>,
    device: &Device,
) -> Result<Option<f32>> {
    match heldout {
        Some(h) if !h.is_empty() => {
            let plain = trainer.model()?.valid();
            Ok(Some(reconstruction_rmse(
                &plain,
                &config.model,
                h,
                &device.clone().inner(),
            )?))
        }
        _ => Ok(None),
    }
}

/// The latent normalisation statistics, over the first `train.norm_crops` training
/// crops (all of them when that is 0).
fn training_norm(
    model: &Swae,
    config: &SwaeConfig,
    train: &CropDataset,
    device: &Device,
) -> Result<LatentNorm> {
    let tc = &config.train;
    let norm_set = if tc.norm_crops == 0 {
        train.clone()
    } else {
        train.head(tc.norm_crops)
    };
    latent_norm(
        &model.encoder,
        &config.model,
        &norm_set,
        &device.clone().inner(),
    )
}
