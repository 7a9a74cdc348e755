//! One convolution of the encoder (kernel 4, stride 2, padding 1, then leaky ReLU) on
//! channel-last activations.

use burn::nn::PaddingConfig2d;
use burn::nn::conv::Conv2d;

use super::simd::{LANES, Lanes};
use super::tile::{accumulate, tile_shape};
use crate::error::{Result, SwaeError};
use crate::eval::read_vec;

/// Kernel side.
pub(crate) const KERNEL: usize = 4;

/// Where a layer writes its output: channel `c` of output pixel `(y, x)` goes to
/// `offset + y * row_stride + x * channels + c`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OutView {
    /// Index of pixel (0, 0), channel 0.
    pub offset: usize,
    /// Distance between two output rows.
    pub row_stride: usize,
}

/// A `Conv2d` of the encoder with its weights rearranged for [`accumulate`].
///
/// The input is a zero-bordered `(side + 2) x (side + 2) x cin` array (row, column,
/// channel), so the padding needs no branches and the `4 x cin` inputs one kernel row
/// covers are contiguous. The weights are stored as `ceil(cout / LANES)` panels of
/// `16 * cin` rows of `LANES` output channels, row `(ky * 4 + kx) * cin + ci`, zero past
/// `cout`.
pub(crate) struct ConvLayer {
    cin: usize,
    cout: usize,
    side: usize,
    weights: Vec<[f32; LANES]>,
    bias: Vec<[f32; LANES]>,
    slope: f32,
}

impl std::fmt::Debug for ConvLayer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "ConvLayer({} -> {} channels, {2}x{2} -> {3}x{3})",
            self.cin,
            self.cout,
            self.side,
            self.side / 2
        )
    }
}

fn unsupported(what: &str, value: &str) -> SwaeError {
    SwaeError::InvalidInput(format!(
        "fast encoder: convolution {what} {value} is not supported (kernel 4, stride 2, \
         padding 1, dilation 1, one group)"
    ))
}

/// Errors unless `conv` is a kernel-4, stride-2, padding-1 convolution the fast kernel
/// implements, on inputs of an even side `side`.
pub(crate) fn check_conv(conv: &Conv2d, side: usize) -> Result<()> {
    if conv.kernel_size != [KERNEL, KERNEL] {
        return Err(unsupported("kernel", &format!("{:?}", conv.kernel_size)));
    }
    if conv.stride != [2, 2] {
        return Err(unsupported("stride", &format!("{:?}", conv.stride)));
    }
    if conv.dilation != [1, 1] || conv.groups != 1 {
        return Err(unsupported(
            "dilation/groups",
            &format!("{:?}/{}", conv.dilation, conv.groups),
        ));
    }
    if !matches!(conv.padding, PaddingConfig2d::Explicit(1, 1, 1, 1)) {
        return Err(unsupported("padding", &format!("{:?}", conv.padding)));
    }
    if side < 2 || !side.is_multiple_of(2) {
        return Err(unsupported("input side", &side.to_string()));
    }
    Ok(())
}

impl ConvLayer {
    /// Copies `conv` (burn layout: weight `[cout, cin, 4, 4]`, bias `[cout]`) for inputs
    /// of side `side`, followed by a leaky ReLU of slope `slope`.
    pub(crate) fn from_burn(conv: &Conv2d, side: usize, slope: f32) -> Result<Self> {
        check_conv(conv, side)?;
        let [cout, cin, kh, kw] = conv.weight.dims();
        let w = read_vec(conv.weight.val())?;
        let b = match &conv.bias {
            Some(b) => read_vec(b.val())?,
            None => vec![0.0; cout],
        };
        if [kh, kw] != [KERNEL, KERNEL] || w.len() != cout * cin * kh * kw || b.len() != cout {
            return Err(unsupported(
                "weight shape",
                &format!("{:?}", conv.weight.dims()),
            ));
        }
        let k = KERNEL * KERNEL * cin;
        let chunks = cout.div_ceil(LANES);
        let mut weights = vec![[0.0; LANES]; chunks * k];
        let mut bias = vec![[0.0; LANES]; chunks];
        for (co, &bv) in b.iter().enumerate() {
            bias[co / LANES][co % LANES] = bv;
            for ci in 0..cin {
                for ky in 0..KERNEL {
                    for kx in 0..KERNEL {
                        let src = ((co * cin + ci) * KERNEL + ky) * KERNEL + kx;
                        let row = (ky * KERNEL + kx) * cin + ci;
                        weights[(co / LANES) * k + row][co % LANES] = w[src];
                    }
                }
            }
        }
        Ok(Self {
            cin,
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

    /// Length of the bordered input array.
    pub(crate) fn padded_len(&self) -> usize {
        (self.side + 2) * (self.side + 2) * self.cin
    }

    /// Rows of one weight panel (inputs per output value).
    pub(crate) fn taps(&self) -> usize {
        KERNEL * KERNEL * self.cin
    }

    /// Convolves the bordered `input` into `out` at `view`.
    #[inline(always)]
    pub(crate) fn forward<L: Lanes>(&self, s: L, input: &[f32], out: &mut [f32], view: OutView) {
        let mut o = Out { out, view };
        for oy in 0..self.out_side() {
            match tile_shape(self.out_side(), self.bias.len()) {
                (1, 1) => self.row::<L, 1, 1>(s, input, oy, &mut o),
                (1, 2) => self.row::<L, 1, 2>(s, input, oy, &mut o),
                (1, 4) => self.row::<L, 1, 4>(s, input, oy, &mut o),
                (1, _) => self.row::<L, 1, 8>(s, input, oy, &mut o),
                (2, 1) => self.row::<L, 2, 1>(s, input, oy, &mut o),
                (2, 2) => self.row::<L, 2, 2>(s, input, oy, &mut o),
                (2, _) => self.row::<L, 2, 4>(s, input, oy, &mut o),
                (4, 1) => self.row::<L, 4, 1>(s, input, oy, &mut o),
                (4, _) => self.row::<L, 4, 2>(s, input, oy, &mut o),
                _ => self.row::<L, 8, 1>(s, input, oy, &mut o),
            }
        }
    }

    /// Output row `oy` in tiles of `P` pixels by `G` panels (single ones at the ends).
    #[inline(always)]
    fn row<L: Lanes, const P: usize, const G: usize>(
        &self,
        s: L,
        input: &[f32],
        oy: usize,
        o: &mut Out<'_>,
    ) {
        let (so, panels) = (self.out_side(), self.bias.len());
        let mut ox = 0;
        while ox + P <= so {
            let mut c = 0;
            while c + G <= panels {
                self.pixels::<L, P, G>(s, input, [oy, ox, c], o);
                c += G;
            }
            while c < panels {
                self.pixels::<L, P, 1>(s, input, [oy, ox, c], o);
                c += 1;
            }
            ox += P;
        }
        while ox < so {
            for c in 0..panels {
                self.pixels::<L, 1, 1>(s, input, [oy, ox, c], o);
            }
            ox += 1;
        }
    }

    /// Output pixels `(oy, ox..ox + P)`, channels of panels `c..c + G`.
    #[inline(always)]
    fn pixels<L: Lanes, const P: usize, const G: usize>(
        &self,
        s: L,
        input: &[f32],
        [oy, ox, c]: [usize; 3],
        o: &mut Out<'_>,
    ) {
        let span = KERNEL * self.cin;
        let row_stride = (self.side + 2) * self.cin;
        let k = self.taps();
        let mut acc = [[s.splat(0.0); P]; G];
        for (g, a) in acc.iter_mut().enumerate() {
            *a = [s.load(&self.bias[c + g]); P];
        }
        for ky in 0..KERNEL {
            let base = (2 * oy + ky) * row_stride + 2 * ox * self.cin;
            let mut xs: [&[f32]; P] = [&[]; P];
            for (p, x) in xs.iter_mut().enumerate() {
                let at = base + 2 * p * self.cin;
                *x = &input[at..at + span];
            }
            let mut ws: [&[[f32; LANES]]; G] = [&[]; G];
            for (g, w) in ws.iter_mut().enumerate() {
                let at = (c + g) * k + ky * span;
                *w = &self.weights[at..at + span];
            }
            accumulate(s, &mut acc, ws, xs);
        }
        let slope = s.splat(self.slope);
        for (g, a) in acc.iter().enumerate() {
            let c0 = (c + g) * LANES;
            let lanes = (self.cout - c0).min(LANES);
            let at = o.view.offset + oy * o.view.row_stride + ox * self.cout + c0;
            for (p, &v) in a.iter().enumerate() {
                let v = s.store(s.leaky(v, slope));
                let at = at + p * self.cout;
                o.out[at..at + lanes].copy_from_slice(&v[..lanes]);
            }
        }
    }
}

/// A layer's output array and where its pixels go.
pub(crate) struct Out<'a> {
    out: &'a mut [f32],
    view: OutView,
}
