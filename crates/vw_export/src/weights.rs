//! The numbers of a trained policy, read out of its burn modules into plain row-major
//! arrays: the frozen encoder's convolutions and head, its latent standardisation, the
//! observation normaliser and the actor's layers.

use burn::module::Param;
use burn::nn::conv::Conv2d;
use burn::nn::{Linear, PaddingConfig2d};
use burn::tensor::Tensor;
use vw_policy::{ActorCritic, RunningMeanStd};
use vw_swae::LatentNorm;
use vw_swae::model::Encoder;

use crate::error::{ExportError, Result};

/// A dense array and its shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Shape, outermost first.
    pub dims: Vec<usize>,
    /// Values, row-major.
    pub data: Vec<f32>,
}

/// A convolution: weight `[cout, cin, kh, kw]`, bias `[cout]`, strides and
/// `[top, left, bottom, right]` zero padding (ONNX's `pads` order).
#[derive(Debug, Clone, PartialEq)]
pub struct ConvWeights {
    /// Kernel `[cout, cin, kh, kw]`.
    pub weight: Array,
    /// Bias `[cout]`.
    pub bias: Array,
    /// Strides `[h, w]`.
    pub stride: [usize; 2],
    /// Zero padding `[top, left, bottom, right]`.
    pub pads: [usize; 4],
}

/// A dense layer `y = x W + b`: weight `[din, dout]` (burn's layout), bias `[dout]`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseWeights {
    /// `[din, dout]`.
    pub weight: Array,
    /// `[dout]`.
    pub bias: Array,
}

fn array<const D: usize>(what: &str, p: &Param<Tensor<D>>) -> Result<Array> {
    let t = p.val();
    let dims = t.dims().to_vec();
    let data = t
        .into_data()
        .try_to_vec::<f32>()
        .map_err(|e| ExportError::Weights(format!("{what}: {e:?}")))?;
    if !data.iter().all(|v| v.is_finite()) {
        return Err(ExportError::Weights(format!("{what}: non-finite weight")));
    }
    Ok(Array { dims, data })
}

fn bias(what: &str, b: Option<&Param<Tensor<1>>>) -> Result<Array> {
    b.map_or_else(
        || Err(ExportError::Weights(format!("{what} has no bias"))),
        |b| array(what, b),
    )
}

/// The weights of one of the encoder's convolutions (dilation 1, one group: what
/// `vw_swae::model` builds; anything else is refused).
pub fn conv(i: usize, c: &Conv2d) -> Result<ConvWeights> {
    let what = format!("encoder convolution {i}");
    if c.dilation != [1, 1] || c.groups != 1 {
        return Err(ExportError::Weights(format!(
            "{what}: dilation {:?} and {} groups, the export handles dilation 1, one group",
            c.dilation, c.groups
        )));
    }
    let PaddingConfig2d::Explicit(top, left, bottom, right) = c.padding else {
        return Err(ExportError::Weights(format!(
            "{what}: padding {:?}, the export handles explicit padding",
            c.padding
        )));
    };
    Ok(ConvWeights {
        weight: array(&what, &c.weight)?,
        bias: bias(&what, c.bias.as_ref())?,
        stride: c.stride,
        pads: [top, left, bottom, right],
    })
}

/// The weights of a dense layer.
pub fn dense(what: &str, l: &Linear) -> Result<DenseWeights> {
    Ok(DenseWeights {
        weight: array(what, &l.weight)?,
        bias: bias(what, l.bias.as_ref())?,
    })
}

/// The frozen encoder: crops in metres are divided by `height_scale`, convolved with a
/// leaky ReLU of slope `slope` after each convolution, flattened (channel-major), sent
/// through `head`, then standardised `(z - mean) * inv_std`.
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderWeights {
    /// Crop side (cells).
    pub crop_size: usize,
    /// Metres per unit of the network's input.
    pub height_scale: f32,
    /// Leaky ReLU slope.
    pub slope: f32,
    /// Convolutions, first to last.
    pub convs: Vec<ConvWeights>,
    /// Linear head to the latent code.
    pub head: DenseWeights,
    /// Latent means.
    pub mean: Vec<f32>,
    /// Reciprocal latent standard deviations (as `FrozenEncoder` computes them).
    pub inv_std: Vec<f32>,
}

impl EncoderWeights {
    /// Reads an encoder's weights and its latent statistics.
    pub fn read(
        encoder: &Encoder,
        crop_size: usize,
        height_scale: f32,
        norm: &LatentNorm,
    ) -> Result<Self> {
        let convs = encoder
            .convs()
            .iter()
            .enumerate()
            .map(|(i, c)| conv(i, c))
            .collect::<Result<Vec<_>>>()?;
        let head = dense("encoder head", encoder.head())?;
        if norm.mean.len() != encoder.latent() || norm.std.len() != encoder.latent() {
            return Err(ExportError::Weights(format!(
                "latent statistics over {} values, the encoder gives {}",
                norm.mean.len(),
                encoder.latent()
            )));
        }
        Ok(Self {
            crop_size,
            height_scale,
            slope: encoder.slope() as f32,
            convs,
            head,
            mean: norm.mean.clone(),
            inv_std: norm.std.iter().map(|s| 1.0 / s).collect(),
        })
    }

    /// Latent size.
    pub fn latent(&self) -> usize {
        self.mean.len()
    }
}

/// The observation normaliser as the graph applies it: `clip((x - mean) * inv_std,
/// -clip, clip)`, the statistics rounded from f64 to f32.
#[derive(Debug, Clone, PartialEq)]
pub struct NormWeights {
    /// Means per feature.
    pub mean: Vec<f32>,
    /// `1 / sqrt(var + 1e-8)` per feature.
    pub inv_std: Vec<f32>,
    /// Clip bound.
    pub clip: f32,
}

impl NormWeights {
    /// From the run's running statistics.
    pub fn from_rms(rms: &RunningMeanStd, clip: f32) -> Self {
        Self {
            mean: rms.mean.iter().map(|&m| m as f32).collect(),
            inv_std: rms
                .var
                .iter()
                .map(|v| (1.0 / (v + vw_policy::normalizer::VAR_EPS).sqrt()) as f32)
                .collect(),
            clip,
        }
    }
}

/// The actor's layers, input first (tanh between them, none after the last).
pub fn actor(net: &ActorCritic) -> Result<Vec<DenseWeights>> {
    net.actor_layers()
        .iter()
        .enumerate()
        .map(|(i, l)| dense(&format!("actor layer {i}"), l))
        .collect()
}
