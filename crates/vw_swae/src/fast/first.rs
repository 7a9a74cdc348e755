//! The first convolution (one input channel), vectorised over output pixels.
//!
//! With one input channel a window holds only 16 values, too few to amortise a per-pixel
//! tile, so this layer runs along output rows instead: the bordered crop is split into its
//! even and odd columns once, after which tap `(ky, kx)` of the outputs `ox..ox + PIXELS`
//! of row `oy` is the contiguous run starting at column `ox + kx / 2` of phase `kx % 2`,
//! row `2 * oy + ky`, times one weight.

use burn::nn::conv::Conv2d;

use super::conv::{KERNEL, OutView, check_conv};
use super::simd::{LANES, Lanes};
use crate::error::{Result, SwaeError};
use crate::eval::read_vec;

/// Vectors of output pixels computed together along a row.
const VECTORS: usize = 2;
/// Output pixels computed together along a row.
const PIXELS: usize = VECTORS * LANES;
/// Output channels computed together.
const CHANNELS: usize = 4;
const TAPS: usize = KERNEL * KERNEL;

/// The one-channel first convolution, weights as `ceil(cout / CHANNELS)` blocks of 16
/// taps (`ky * 4 + kx`) of `CHANNELS` output channels, zero past `cout`.
pub(crate) struct PixelConv {
    cout: usize,
    side: usize,
    weights: Vec<[f32; CHANNELS]>,
    bias: Vec<[f32; CHANNELS]>,
    slope: f32,
}

impl std::fmt::Debug for PixelConv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "PixelConv(1 -> {} channels, {1}x{1} -> {2}x{2})",
            self.cout,
            self.side,
            self.side / 2
        )
    }
}

impl PixelConv {
    /// Copies `conv` (weight `[cout, 1, 4, 4]`) for crops of side `side`.
    pub(crate) fn from_burn(conv: &Conv2d, side: usize, slope: f32) -> Result<Self> {
        check_conv(conv, side)?;
        let [cout, cin, _, _] = conv.weight.dims();
        if cin != 1 {
            return Err(SwaeError::InvalidInput(format!(
                "fast encoder: the first convolution takes {cin} channels, crops have one"
            )));
        }
        let w = read_vec(conv.weight.val())?;
        let b = match &conv.bias {
            Some(b) => read_vec(b.val())?,
            None => vec![0.0; cout],
        };
        if w.len() != cout * TAPS || b.len() != cout {
            return Err(SwaeError::InvalidInput(format!(
                "fast encoder: first convolution holds {} weights and {} biases for {cout} \
                 channels",
                w.len(),
                b.len()
            )));
        }
        let blocks = cout.div_ceil(CHANNELS);
        let mut weights = vec![[0.0; CHANNELS]; blocks * TAPS];
        let mut bias = vec![[0.0; CHANNELS]; blocks];
        for (co, &bv) in b.iter().enumerate() {
            bias[co / CHANNELS][co % CHANNELS] = bv;
            for tap in 0..TAPS {
                weights[(co / CHANNELS) * TAPS + tap][co % CHANNELS] = w[co * TAPS + tap];
            }
        }
        Ok(Self {
            cout,
            side,
            weights,
            bias,
            slope,
        })
    }

    /// Output channels.
    pub(crate) fn cout(&self) -> usize {
        self.cout
    }

    /// Output side.
    pub(crate) fn out_side(&self) -> usize {
        self.side / 2
    }

    /// Values per phase row: every output column plus one, rounded up to whole runs.
    fn phase_width(&self) -> usize {
        self.out_side().div_ceil(PIXELS) * PIXELS + 1
    }

    /// Length of the phase buffer ([`load`](Self::load) fills it).
    pub(crate) fn phases_len(&self) -> usize {
        2 * (self.side + 2) * self.phase_width()
    }

    /// Splits `crop` (times `scale`), with its zero border, into the even and odd columns
    /// of `phases` (zero outside the crop from allocation on).
    #[inline(always)]
    pub(crate) fn load(&self, crop: &[f32], scale: f32, phases: &mut [f32]) {
        let width = self.phase_width();
        let plane = (self.side + 2) * width;
        let (even, odd) = phases.split_at_mut(plane);
        for (r, src) in crop.chunks_exact(self.side).enumerate() {
            let at = (r + 1) * width;
            // Bordered column 2j is crop column 2j - 1, bordered column 2j + 1 crop column 2j.
            let (e, o) = (&mut even[at + 1..at + width], &mut odd[at..at + width]);
            for ((pair, e), o) in src.chunks_exact(2).zip(e).zip(o) {
                *o = pair[0] * scale;
                *e = pair[1] * scale;
            }
        }
    }

    /// Convolves the loaded `phases` into `out` at `view`.
    #[inline(always)]
    pub(crate) fn forward<L: Lanes>(&self, s: L, phases: &[f32], out: &mut [f32], view: OutView) {
        let so = self.out_side();
        for oy in 0..so {
            for ox in (0..so).step_by(PIXELS) {
                for block in 0..self.bias.len() {
                    let values = self.block(s, phases, [oy, ox], block);
                    let c0 = block * CHANNELS;
                    let at = view.offset + oy * view.row_stride + ox * self.cout + c0;
                    let lanes = (self.cout - c0).min(CHANNELS);
                    let valid = (so - ox).min(PIXELS);
                    self.store(&values, at, valid, lanes, out);
                }
            }
        }
    }

    /// Outputs (after the leaky ReLU) of channel block `block` at pixels
    /// `(oy, ox..ox + PIXELS)`, `[channel][pixel]`.
    #[inline(always)]
    fn block<L: Lanes>(
        &self,
        s: L,
        phases: &[f32],
        [oy, ox]: [usize; 2],
        block: usize,
    ) -> [[f32; PIXELS]; CHANNELS] {
        let width = self.phase_width();
        let (even, odd) = phases.split_at((self.side + 2) * width);
        let mut acc = [[s.splat(0.0); VECTORS]; CHANNELS];
        for (a, &b) in acc.iter_mut().zip(&self.bias[block]) {
            *a = [s.splat(b); VECTORS];
        }
        let taps = &self.weights[block * TAPS..(block + 1) * TAPS];
        for (t, w) in taps.iter().enumerate() {
            let (ky, kx) = (t / KERNEL, t % KERNEL);
            let phase = if kx % 2 == 0 { even } else { odd };
            let at = (2 * oy + ky) * width + ox + kx / 2;
            let (parts, _) = phase[at..at + PIXELS].as_chunks::<LANES>();
            let mut x = [s.splat(0.0); VECTORS];
            for (xv, part) in x.iter_mut().zip(parts) {
                *xv = s.load(part);
            }
            for (a, &wc) in acc.iter_mut().zip(w) {
                let wv = s.splat(wc);
                for (av, &xv) in a.iter_mut().zip(&x) {
                    *av = s.mul_add(wv, xv, *av);
                }
            }
        }
        let slope = s.splat(self.slope);
        let mut values = [[0.0; PIXELS]; CHANNELS];
        for (v, a) in values.iter_mut().zip(&acc) {
            let (parts, _) = v.as_chunks_mut::<LANES>();
            for (part, &av) in parts.iter_mut().zip(a) {
                *part = s.store(s.leaky(av, slope));
            }
        }
        values
    }

    /// Channel-last stores of `lanes` channels of the `valid` pixels of a block, pixel 0
    /// channel 0 at `out[at]`.
    #[inline(always)]
    fn store(
        &self,
        values: &[[f32; PIXELS]; CHANNELS],
        at: usize,
        valid: usize,
        lanes: usize,
        out: &mut [f32],
    ) {
        for i in 0..valid {
            let dst = &mut out[at + i * self.cout..][..lanes];
            for (d, v) in dst.iter_mut().zip(values) {
                *d = v[i];
            }
        }
    }
}
