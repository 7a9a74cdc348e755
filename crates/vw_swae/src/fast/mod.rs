//! The frozen encoder as a hand-written CPU kernel: the burn `Encoder`'s weights copied
//! once into layouts a direct convolution can stream through, then each crop runs through
//! every layer while its activations stay in cache.
//!
//! Activations are channel-last (`[row][column][channel]`) with a zero border for the
//! padding. The first layer ([`first::PixelConv`], one input channel) runs along output
//! rows, 16 pixels by 4 channels at a time; the others ([`conv::ConvLayer`]) and the
//! head are [`tile::accumulate`] calls: `P` output pixels (crops, for the head) times
//! `G` panels of eight output channels, `P * G = 8` independent vector multiply-adds
//! accumulated over the `16 * cin` inputs of a 4 x 4 window. The vector operations run
//! with AVX2 + FMA where the CPU has them ([`simd::Isa`]). The arithmetic is burn's,
//! summed in another order: results agree to rounding.

mod conv;
mod first;
mod head;
mod scratch;
mod simd;
mod tile;
mod timing;

pub use timing::LayerTimes;
use timing::{Clock, Stage};

use conv::{ConvLayer, OutView};
use first::PixelConv;
use head::Head;
use scratch::ScratchCache;
use simd::{Isa, Kernel, Lanes};

use crate::error::{Result, SwaeError};
use crate::model::Encoder;

/// The frozen encoder's weights in the fast kernel's layout.
#[derive(Debug)]
pub(crate) struct FastEncoder {
    isa: Isa,
    size: usize,
    inv_scale: f32,
    first: PixelConv,
    rest: Vec<ConvLayer>,
    head: Head,
    cache: ScratchCache,
}

impl FastEncoder {
    /// Copies `encoder` (crops of side `size`, heights divided by `height_scale`).
    pub(crate) fn new(encoder: &Encoder, size: usize, height_scale: f32) -> Result<Self> {
        let slope = encoder.slope() as f32;
        let (first, later) = encoder
            .convs()
            .split_first()
            .ok_or_else(|| SwaeError::InvalidInput("fast encoder: no convolution".into()))?;
        let first = PixelConv::from_burn(first, size, slope)?;
        let (mut side, mut channels) = (first.out_side(), first.cout());
        let mut rest = Vec::with_capacity(later.len());
        for conv in later {
            let layer = ConvLayer::from_burn(conv, side, slope)?;
            (side, channels) = (layer.out_side(), layer.cout());
            rest.push(layer);
        }
        let head = Head::from_burn(encoder.head(), channels, side)?;
        Ok(Self {
            isa: Isa::detect(),
            size,
            inv_scale: 1.0 / height_scale,
            first,
            rest,
            head,
            cache: ScratchCache::default(),
        })
    }

    /// The instruction set the kernel runs with.
    pub(crate) fn isa_name(&self) -> &'static str {
        self.isa.name()
    }

    /// Raw latent codes of `batch` crops (`batch * size * size` heights, m) into `out`
    /// (`batch * latent`); the caller checks the lengths. Stage times go to `times`.
    pub(crate) fn encode_raw_into(
        &self,
        crops: &[f32],
        batch: usize,
        out: &mut [f32],
        times: Option<&mut LayerTimes>,
    ) {
        self.isa.run(Run {
            enc: self,
            crops,
            batch,
            out,
            times,
        });
    }
}

/// One call of [`FastEncoder::encode_raw_into`], run with the detected instructions.
struct Run<'a> {
    enc: &'a FastEncoder,
    crops: &'a [f32],
    batch: usize,
    out: &'a mut [f32],
    times: Option<&'a mut LayerTimes>,
}

impl Kernel for Run<'_> {
    type Output = ();

    #[inline(always)]
    fn run<L: Lanes>(self, s: L) {
        let Self {
            enc,
            crops,
            batch,
            out,
            times,
        } = self;
        let mut clock = Clock::start(times);
        let (first, rest) = (&enc.first, &enc.rest);
        let padded: Vec<usize> = rest.iter().map(ConvLayer::padded_len).collect();
        let din = enc.head.din();
        let mut sc = enc.cache.take(first.phases_len(), &padded, batch * din);
        let len = enc.size * enc.size;
        for (crop, feat) in crops
            .chunks_exact(len)
            .zip(sc.feats.as_mut_slice().chunks_exact_mut(din))
            .take(batch)
        {
            let phases = sc.phases.as_mut_slice();
            first.load(crop, enc.inv_scale, phases);
            clock.lap(Stage::Input);
            let (so, c) = (first.out_side(), first.cout());
            match sc.inputs.first_mut() {
                Some(next) => first.forward(s, phases, next.as_mut_slice(), bordered(so, c)),
                None => first.forward(s, phases, feat, dense(so, c)),
            }
            clock.lap(Stage::Conv(0));
            for (i, layer) in rest.iter().enumerate() {
                let (done, later) = sc.inputs.split_at_mut(i + 1);
                let input = done[i].as_slice();
                let (so, c) = (layer.out_side(), layer.cout());
                match later.first_mut() {
                    Some(next) => layer.forward(s, input, next.as_mut_slice(), bordered(so, c)),
                    None => layer.forward(s, input, feat, dense(so, c)),
                }
                clock.lap(Stage::Conv(i + 1));
            }
        }
        enc.head.forward(s, sc.feats.as_slice(), batch, out);
        clock.lap(Stage::Head);
        enc.cache.put(sc);
    }
}
/// Output view into the interior of a zero-bordered `(side + 2)^2 x channels` array.
fn bordered(side: usize, channels: usize) -> OutView {
    let row_stride = (side + 2) * channels;
    OutView {
        offset: row_stride + channels,
        row_stride,
    }
}

/// Output view into a dense `side^2 x channels` array.
fn dense(side: usize, channels: usize) -> OutView {
    OutView {
        offset: 0,
        row_stride: side * channels,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "test: a failure is a test failure")]

    use burn::tensor::Device;

    use super::*;
    use crate::config::ModelConfig;
    use crate::eval::encode_raw;
    use crate::model::Swae;

    fn raw(enc: &FastEncoder, isa: Isa, crops: &[f32], batch: usize, latent: usize) -> Vec<f32> {
        let mut out = vec![0.0; batch * latent];
        isa.run(Run {
            enc,
            crops,
            batch,
            out: &mut out,
            times: None,
        });
        out
    }

    #[test]
    fn portable_and_detected_instructions_both_match_burn() {
        let device = Device::default();
        for (channels, size) in [(vec![4, 8, 16, 32], 64), (vec![3, 10], 16), (vec![1], 4)] {
            let model = ModelConfig {
                latent: 11,
                channels,
                ..ModelConfig::default()
            };
            let swae = Swae::new(&model, size, 5, &device).unwrap();
            let enc = FastEncoder::new(&swae.encoder, size, model.height_scale).unwrap();
            let batch = 5;
            let crops: Vec<f32> = (0..batch * size * size)
                .map(|i| ((i as f32) * 0.37).sin() * 0.2)
                .collect();
            let want = encode_raw(&swae.encoder, &model, &crops, size, &device).unwrap();
            for isa in [Isa::Portable, Isa::detect()] {
                let got = raw(&enc, isa, &crops, batch, model.latent);
                let d = got
                    .iter()
                    .zip(&want)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0f32, f32::max);
                assert!(d < 1e-4, "{isa:?}, {:?} on {size}: {d}", model.channels);
            }
        }
    }
}
