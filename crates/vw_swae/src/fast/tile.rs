//! The register tile the fast encoder's windowed layers and head are built on: `P` input
//! vectors times one panel of [`LANES`] output channels.

use super::simd::{LANES, Lanes};

/// Independent accumulators a tile aims for: enough to cover the multiply-add latency
/// (4 cycles at 2 per cycle), few enough to stay in 16 registers with the operands.
pub(crate) const ACCUMULATORS: usize = 8;

/// `acc[g][p] += sum_j xs[p][j] * ws[g][j]`: `P` input vectors against `G` weight panels.
///
/// Every `xs[p]` and `ws[g]` must hold the same number of rows (the shortest is used).
/// Each weight row is loaded once for the `P` inputs and each input broadcast once for
/// the `G` panels: `P * G` independent multiply-adds per row, accumulators in registers.
#[inline(always)]
pub(crate) fn accumulate<L: Lanes, const P: usize, const G: usize>(
    s: L,
    acc: &mut [[L::V; P]; G],
    ws: [&[[f32; LANES]]; G],
    xs: [&[f32]; P],
) {
    let n = ws
        .iter()
        .map(|w| w.len())
        .chain(xs.iter().map(|x| x.len()))
        .min()
        .unwrap_or(0);
    let mut ws = ws;
    for w in &mut ws {
        *w = &w[..n];
    }
    let mut xs = xs;
    for x in &mut xs {
        *x = &x[..n];
    }
    for j in 0..n {
        let mut w = [s.splat(0.0); G];
        for (wg, panel) in w.iter_mut().zip(&ws) {
            *wg = s.load(&panel[j]);
        }
        for (p, x) in xs.iter().enumerate() {
            let xb = s.splat(x[j]);
            for (ag, &wg) in acc.iter_mut().zip(&w) {
                ag[p] = s.mul_add(xb, wg, ag[p]);
            }
        }
    }
}

/// The tile `(P, G)` for `pixels` inputs along a row and `panels` weight panels, powers
/// of two with `P * G <= ACCUMULATORS`: two panels where there are (six loads per eight
/// multiply-adds instead of nine with one), as many pixels as fit, then more panels if
/// the pixels run out.
pub(crate) fn tile_shape(pixels: usize, panels: usize) -> (usize, usize) {
    let pow2_at_most = |n: usize| if n == 0 { 1 } else { 1 << n.ilog2() };
    let g = pow2_at_most(panels.min(2));
    let p = pow2_at_most(pixels.min(ACCUMULATORS / g));
    (p, pow2_at_most(panels.min(ACCUMULATORS / p)))
}

#[cfg(test)]
mod tests {
    use super::super::simd::{Isa, Kernel};
    use super::*;

    struct Tile {
        w: Vec<[f32; LANES]>,
        x: Vec<Vec<f32>>,
        bias: [f32; LANES],
    }

    impl Kernel for &Tile {
        type Output = [[f32; LANES]; 3];
        fn run<L: Lanes>(self, s: L) -> Self::Output {
            let mut acc = [[s.load(&self.bias); 3]];
            accumulate(s, &mut acc, [&self.w], [&self.x[0], &self.x[1], &self.x[2]]);
            let mut out = [[0.0; LANES]; 3];
            for (o, &a) in out.iter_mut().zip(&acc[0]) {
                *o = s.store(a);
            }
            out
        }
    }

    #[test]
    fn accumulate_matches_a_scalar_sum() {
        let k = 5;
        let t = Tile {
            w: (0..k)
                .map(|i| std::array::from_fn(|l| (i * LANES + l) as f32 * 0.1 - 1.0))
                .collect(),
            x: (0..3)
                .map(|p| (0..k + p).map(|i| (i + 2 * p) as f32 * 0.3 - 0.5).collect())
                .collect(),
            bias: std::array::from_fn(|l| l as f32),
        };
        for isa in [Isa::Portable, Isa::detect()] {
            let acc = isa.run(&t);
            for (x, got) in t.x.iter().zip(&acc) {
                for (l, (&g, &b)) in got.iter().zip(&t.bias).enumerate() {
                    let want = b + (0..k).map(|i| x[i] * t.w[i][l]).sum::<f32>();
                    assert!((g - want).abs() < 1e-5);
                }
            }
        }
    }

    #[test]
    fn tiles_fill_the_accumulators() {
        assert_eq!(tile_shape(32, 1), (8, 1));
        assert_eq!(tile_shape(16, 1), (8, 1));
        assert_eq!(tile_shape(8, 2), (4, 2));
        assert_eq!(tile_shape(16, 8), (4, 2));
        assert_eq!(tile_shape(4, 4), (4, 2));
        assert_eq!(tile_shape(2, 4), (2, 4));
        assert_eq!(tile_shape(4, 1), (4, 1));
        assert_eq!(tile_shape(3, 3), (2, 2));
        assert_eq!(tile_shape(1, 8), (1, 8));
        assert_eq!(tile_shape(1, 5), (1, 4));
        assert_eq!(tile_shape(1, 1), (1, 1));
    }
}
