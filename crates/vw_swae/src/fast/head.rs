//! The encoder's linear head on the channel-last features of the last convolution.

use burn::nn::Linear;

use super::simd::{LANES, Lanes};
use super::tile::{accumulate, tile_shape};
use crate::error::{Result, SwaeError};
use crate::eval::read_vec;

/// burn's `Linear` (weight `[in, out]`) with its input rows permuted from the `[C, H, W]`
/// order of `reshape([b, c * h * w])` to the `[H, W, C]` order of the fast kernel's
/// activations, stored as `ceil(out / LANES)` panels of `in` rows of `LANES` outputs.
pub(crate) struct Head {
    din: usize,
    dout: usize,
    weights: Vec<[f32; LANES]>,
    bias: Vec<[f32; LANES]>,
}

impl std::fmt::Debug for Head {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Head({} -> {})", self.din, self.dout)
    }
}

impl Head {
    /// Copies `linear`, whose input is `channels` maps of `side x side`.
    pub(crate) fn from_burn(linear: &Linear, channels: usize, side: usize) -> Result<Self> {
        let [din, dout] = linear.weight.dims();
        let cells = side * side;
        if din != channels * cells {
            return Err(SwaeError::InvalidInput(format!(
                "fast encoder: head takes {din} inputs, the last convolution gives \
                 {channels} x {side} x {side}"
            )));
        }
        let w = read_vec(linear.weight.val())?;
        let b = match &linear.bias {
            Some(b) => read_vec(b.val())?,
            None => vec![0.0; dout],
        };
        if w.len() != din * dout || b.len() != dout {
            return Err(SwaeError::InvalidInput(format!(
                "fast encoder: head weight holds {} values, bias {}, for {din} x {dout}",
                w.len(),
                b.len()
            )));
        }
        let chunks = dout.div_ceil(LANES);
        let mut weights = vec![[0.0; LANES]; chunks * din];
        let mut bias = vec![[0.0; LANES]; chunks];
        for (o, &bv) in b.iter().enumerate() {
            bias[o / LANES][o % LANES] = bv;
        }
        for c in 0..channels {
            for cell in 0..cells {
                let src_row = c * cells + cell;
                let row = cell * channels + c;
                for o in 0..dout {
                    weights[(o / LANES) * din + row][o % LANES] = w[src_row * dout + o];
                }
            }
        }
        Ok(Self {
            din,
            dout,
            weights,
            bias,
        })
    }

    /// Inputs per crop.
    pub(crate) fn din(&self) -> usize {
        self.din
    }

    /// `out[b] = bias + feats[b] * W` for the `batch` rows of `feats`.
    #[inline(always)]
    pub(crate) fn forward<L: Lanes>(&self, s: L, feats: &[f32], batch: usize, out: &mut [f32]) {
        match tile_shape(batch, self.bias.len()) {
            (1, 1) => self.rows::<L, 1, 1>(s, feats, batch, out),
            (1, 2) => self.rows::<L, 1, 2>(s, feats, batch, out),
            (1, 4) => self.rows::<L, 1, 4>(s, feats, batch, out),
            (1, _) => self.rows::<L, 1, 8>(s, feats, batch, out),
            (2, 1) => self.rows::<L, 2, 1>(s, feats, batch, out),
            (2, 2) => self.rows::<L, 2, 2>(s, feats, batch, out),
            (2, _) => self.rows::<L, 2, 4>(s, feats, batch, out),
            (4, 1) => self.rows::<L, 4, 1>(s, feats, batch, out),
            (4, _) => self.rows::<L, 4, 2>(s, feats, batch, out),
            _ => self.rows::<L, 8, 1>(s, feats, batch, out),
        }
    }

    /// Every crop, in tiles of `P` crops by `G` panels (single ones at the ends).
    #[inline(always)]
    fn rows<L: Lanes, const P: usize, const G: usize>(
        &self,
        s: L,
        feats: &[f32],
        batch: usize,
        out: &mut [f32],
    ) {
        let panels = self.bias.len();
        let mut b = 0;
        while b + P <= batch {
            let mut c = 0;
            while c + G <= panels {
                self.tile::<L, P, G>(s, feats, [b, c], out);
                c += G;
            }
            while c < panels {
                self.tile::<L, P, 1>(s, feats, [b, c], out);
                c += 1;
            }
            b += P;
        }
        while b < batch {
            for c in 0..panels {
                self.tile::<L, 1, 1>(s, feats, [b, c], out);
            }
            b += 1;
        }
    }

    /// Outputs of panels `c..c + G` for crops `b..b + P`.
    #[inline(always)]
    fn tile<L: Lanes, const P: usize, const G: usize>(
        &self,
        s: L,
        feats: &[f32],
        [b, c]: [usize; 2],
        out: &mut [f32],
    ) {
        let mut xs: [&[f32]; P] = [&[]; P];
        for (p, x) in xs.iter_mut().enumerate() {
            let at = (b + p) * self.din;
            *x = &feats[at..at + self.din];
        }
        let mut ws: [&[[f32; LANES]]; G] = [&[]; G];
        let mut acc = [[s.splat(0.0); P]; G];
        for (g, (w, a)) in ws.iter_mut().zip(acc.iter_mut()).enumerate() {
            let at = (c + g) * self.din;
            *w = &self.weights[at..at + self.din];
            *a = [s.load(&self.bias[c + g]); P];
        }
        accumulate(s, &mut acc, ws, xs);
        for (g, a) in acc.iter().enumerate() {
            let c0 = (c + g) * LANES;
            let lanes = (self.dout - c0).min(LANES);
            for (p, &v) in a.iter().enumerate() {
                let v = s.store(v);
                let at = (b + p) * self.dout + c0;
                out[at..at + lanes].copy_from_slice(&v[..lanes]);
            }
        }
    }
}
