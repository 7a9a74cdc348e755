//! The SWAE network: a small convolutional encoder (the part that runs at every control
//! step during RL) and its mirror-image decoder.
//!
//! Weights are initialised from a ChaCha8 stream of the config seed, not from burn's global
//! RNG, so the same seed gives the same network whatever else runs in the process.

use burn::module::{Module, ModuleVisitor, Param};
use burn::nn::conv::{Conv2d, ConvTranspose2d};
use burn::nn::{Linear, PaddingConfig2d};
use burn::tensor::activation::leaky_relu;
use burn::tensor::{Device, Tensor, TensorData};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::ModelConfig;
use crate::error::{Result, SwaeError};

/// ChaCha8 stream of the weight initialisation.
pub const INIT_STREAM: u64 = 10;

const KERNEL: usize = 4;
const STRIDE: usize = 2;

/// Crops `[B, 1, S, S]` (scaled heights) -> latent codes `[B, latent]`.
#[derive(Module, Debug)]
pub struct Encoder {
    convs: Vec<Conv2d>,
    head: Linear,
    slope: f64,
}

/// Latent codes `[B, latent]` -> reconstructed crops `[B, 1, S, S]` (scaled heights).
#[derive(Module, Debug)]
pub struct Decoder {
    stem: Linear,
    deconvs: Vec<ConvTranspose2d>,
    bottleneck: [usize; 2],
    slope: f64,
}

/// Encoder + decoder.
#[derive(Module, Debug)]
pub struct Swae {
    /// The encoder (kept, frozen, for RL).
    pub encoder: Encoder,
    /// The decoder (used only in pretraining and evaluation).
    pub decoder: Decoder,
}

struct Init {
    rng: ChaCha8Rng,
}

impl Init {
    /// Uniform(-b, b) weights with b = gain * sqrt(3 / fan_in) (Kaiming uniform).
    fn uniform(&mut self, n: usize, fan_in: usize, gain: f32) -> Vec<f32> {
        let b = gain * (3.0 / fan_in.max(1) as f32).sqrt();
        (0..n)
            .map(|_| (self.rng.random::<f32>() * 2.0 - 1.0) * b)
            .collect()
    }

    fn conv(&mut self, cin: usize, cout: usize, gain: f32, device: &Device) -> Conv2d {
        let k2 = KERNEL * KERNEL;
        let w = self.uniform(cout * cin * k2, cin * k2, gain);
        Conv2d {
            weight: Param::from_data(TensorData::new(w, [cout, cin, KERNEL, KERNEL]), device),
            bias: Some(Param::from_data(
                TensorData::new(vec![0.0f32; cout], [cout]),
                device,
            )),
            stride: [STRIDE, STRIDE],
            kernel_size: [KERNEL, KERNEL],
            dilation: [1, 1],
            groups: 1,
            padding: PaddingConfig2d::Explicit(1, 1, 1, 1),
        }
    }

    fn deconv(&mut self, cin: usize, cout: usize, gain: f32, device: &Device) -> ConvTranspose2d {
        let k2 = KERNEL * KERNEL;
        // Each output cell of a stride-2, kernel-4 transposed convolution sums cin * 4 terms.
        let w = self.uniform(cin * cout * k2, cin * k2 / (STRIDE * STRIDE), gain);
        ConvTranspose2d {
            weight: Param::from_data(TensorData::new(w, [cin, cout, KERNEL, KERNEL]), device),
            bias: Some(Param::from_data(
                TensorData::new(vec![0.0f32; cout], [cout]),
                device,
            )),
            stride: [STRIDE, STRIDE],
            kernel_size: [KERNEL, KERNEL],
            dilation: [1, 1],
            groups: 1,
            padding: [1, 1],
            padding_out: [0, 0],
            channels: [cin, cout],
        }
    }

    fn linear(&mut self, din: usize, dout: usize, gain: f32, device: &Device) -> Linear {
        let w = self.uniform(din * dout, din, gain);
        Linear {
            weight: Param::from_data(TensorData::new(w, [din, dout]), device),
            bias: Some(Param::from_data(
                TensorData::new(vec![0.0f32; dout], [dout]),
                device,
            )),
        }
    }
}

impl Swae {
    /// A freshly initialised network for crops of side `size` (validated config).
    pub fn new(config: &ModelConfig, size: usize, seed: u64, device: &Device) -> Result<Self> {
        config.validate(size)?;
        let mut init = Init {
            rng: {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(INIT_STREAM);
                rng
            },
        };
        let slope = f64::from(config.leaky_slope);
        let gain = (2.0 / (1.0 + config.leaky_slope * config.leaky_slope)).sqrt();
        let side = config.bottleneck_side(size);
        let last = *config
            .channels
            .last()
            .ok_or_else(|| SwaeError::invalid("model.channels", "[]", "must not be empty"))?;
        let flat = last * side * side;

        let mut convs = Vec::new();
        let mut cin = 1;
        for &c in &config.channels {
            convs.push(init.conv(cin, c, gain, device));
            cin = c;
        }
        let head = init.linear(flat, config.latent, 1.0, device);
        let encoder = Encoder { convs, head, slope };

        let stem = init.linear(config.latent, flat, gain, device);
        let mut deconvs = Vec::new();
        let n = config.channels.len();
        for i in (0..n).rev() {
            let cin = config.channels[i];
            let cout = if i == 0 { 1 } else { config.channels[i - 1] };
            let g = if i == 0 { 1.0 } else { gain };
            deconvs.push(init.deconv(cin, cout, g, device));
        }
        let decoder = Decoder {
            stem,
            deconvs,
            bottleneck: [last, side],
            slope,
        };
        Ok(Self { encoder, decoder })
    }

    /// Reconstruction `[B, 1, S, S]` and latent codes `[B, latent]` of `x` `[B, 1, S, S]`.
    pub fn forward(&self, x: Tensor<4>) -> (Tensor<4>, Tensor<2>) {
        let z = self.encoder.forward(x);
        (self.decoder.forward(z.clone()), z)
    }
}

struct Collect {
    values: Vec<f32>,
    error: Option<String>,
}

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        match param.val().try_into_data().map(|d| d.try_to_vec::<f32>()) {
            Ok(Ok(v)) => self.values.extend(v),
            Ok(Err(e)) => self.error = Some(format!("{e:?}")),
            Err(e) => self.error = Some(format!("{e:?}")),
        }
    }
}

/// Every float parameter of `module`, flattened in visiting order (tests, checksums).
pub fn flat_parameters<M: Module>(module: &M) -> Result<Vec<f32>> {
    let mut c = Collect {
        values: Vec::new(),
        error: None,
    };
    module.visit(&mut c);
    match c.error {
        Some(e) => Err(SwaeError::Tensor(e)),
        None => Ok(c.values),
    }
}

impl Encoder {
    /// Latent codes of scaled crops `[B, 1, S, S]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let mut h = x;
        for conv in &self.convs {
            h = leaky_relu(conv.forward(h), self.slope);
        }
        let [b, c, hh, ww] = h.dims();
        self.head.forward(h.reshape([b, c * hh * ww]))
    }

    /// Latent size.
    pub fn latent(&self) -> usize {
        self.head.weight.dims()[1]
    }

    /// The convolutions, first to last (the fast CPU kernel and the ONNX export copy
    /// their weights).
    pub fn convs(&self) -> &[Conv2d] {
        &self.convs
    }

    /// The linear head.
    pub fn head(&self) -> &Linear {
        &self.head
    }

    /// Negative slope of the leaky ReLUs.
    pub fn slope(&self) -> f64 {
        self.slope
    }
}

impl Decoder {
    /// Scaled reconstructions `[B, 1, S, S]` of latent codes `[B, latent]`.
    pub fn forward(&self, z: Tensor<2>) -> Tensor<4> {
        let [b, _] = z.dims();
        let [c, side] = self.bottleneck;
        let mut h = leaky_relu(self.stem.forward(z), self.slope).reshape([b, c, side, side]);
        let n = self.deconvs.len();
        for (i, deconv) in self.deconvs.iter().enumerate() {
            h = deconv.forward(h);
            if i + 1 < n {
                h = leaky_relu(h, self.slope);
            }
        }
        h
    }
}
