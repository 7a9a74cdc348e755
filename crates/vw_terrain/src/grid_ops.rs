//! Image-processing steps on row-major grids used by scan cleaning: box means,
//! connected components, hole filling and morphological opening.

use std::collections::VecDeque;

use crate::mask::nearest_seed;

/// Size of a row-major grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Grid {
    /// Columns.
    pub w: usize,
    /// Rows.
    pub h: usize,
}

impl Grid {
    pub(crate) fn len(self) -> usize {
        self.w * self.h
    }

    /// 4-neighbours of cell `i`.
    fn neighbours(self, i: usize) -> impl Iterator<Item = usize> {
        let (c, r) = (i % self.w, i / self.w);
        [
            (c > 0).then(|| i - 1),
            (c + 1 < self.w).then(|| i + 1),
            (r > 0).then(|| i - self.w),
            (r + 1 < self.h).then(|| i + self.w),
        ]
        .into_iter()
        .flatten()
    }
}

/// Weighted mean of `values` over the `k x k` box around every cell (clipped at the
/// grid's edges): `sum(w v) / sum(w)`, 0 where the box's weights sum to 0.
pub(crate) fn box_mean(grid: Grid, values: &[f32], weights: &[f32], k: usize) -> Vec<f32> {
    let (w, h) = (grid.w, grid.h);
    // Summed-area tables with a zero row and column in front.
    let table = |f: &dyn Fn(usize) -> f64| {
        let mut t = vec![0.0f64; (w + 1) * (h + 1)];
        for r in 0..h {
            let mut row = 0.0;
            for c in 0..w {
                row += f(r * w + c);
                t[(r + 1) * (w + 1) + c + 1] = t[r * (w + 1) + c + 1] + row;
            }
        }
        t
    };
    let sv = table(&|i| f64::from(values[i]) * f64::from(weights[i]));
    let sw = table(&|i| f64::from(weights[i]));
    let half = k / 2;
    let rect = |t: &[f64], c0: usize, r0: usize, c1: usize, r1: usize| {
        t[r1 * (w + 1) + c1] - t[r0 * (w + 1) + c1] - t[r1 * (w + 1) + c0] + t[r0 * (w + 1) + c0]
    };
    (0..w * h)
        .map(|i| {
            let (c, r) = (i % w, i / w);
            let (c0, r0) = (c.saturating_sub(half), r.saturating_sub(half));
            let (c1, r1) = ((c + half + 1).min(w), (r + half + 1).min(h));
            let weight = rect(&sw, c0, r0, c1, r1);
            if weight > 0.0 {
                (rect(&sv, c0, r0, c1, r1) / weight) as f32
            } else {
                0.0
            }
        })
        .collect()
}

/// 4-connected components of the `true` cells: a label per cell (`usize::MAX` for
/// `false` cells) and the size of each component.
pub(crate) fn components(grid: Grid, on: &[bool]) -> (Vec<usize>, Vec<usize>) {
    let mut labels = vec![usize::MAX; grid.len()];
    let mut sizes = Vec::new();
    let mut queue = VecDeque::new();
    for seed in 0..grid.len() {
        if !on[seed] || labels[seed] != usize::MAX {
            continue;
        }
        let label = sizes.len();
        labels[seed] = label;
        queue.push_back(seed);
        let mut size = 0;
        while let Some(i) = queue.pop_front() {
            size += 1;
            for j in grid.neighbours(i) {
                if on[j] && labels[j] == usize::MAX {
                    labels[j] = label;
                    queue.push_back(j);
                }
            }
        }
        sizes.push(size);
    }
    (labels, sizes)
}

/// Sets every component of `false` cells that does not touch the grid's border and has
/// at most `max_cells` cells to `true`.
pub(crate) fn fill_small_holes(grid: Grid, keep: &mut [bool], max_cells: usize) {
    let off: Vec<bool> = keep.iter().map(|&k| !k).collect();
    let (labels, sizes) = components(grid, &off);
    let mut touches = vec![false; sizes.len()];
    for i in 0..grid.len() {
        let (c, r) = (i % grid.w, i / grid.w);
        let border = c == 0 || r == 0 || c + 1 == grid.w || r + 1 == grid.h;
        if border && labels[i] != usize::MAX {
            touches[labels[i]] = true;
        }
    }
    for i in 0..grid.len() {
        let l = labels[i];
        if l != usize::MAX && !touches[l] && sizes[l] <= max_cells {
            keep[i] = true;
        }
    }
}

/// Morphological opening of `on` by a disc of `radius` cells: the union of the discs
/// that fit inside it (erosion, then dilation, each by a Euclidean distance transform).
pub(crate) fn opening(grid: Grid, on: &[bool], radius: f32) -> Vec<bool> {
    if radius <= 0.0 {
        return on.to_vec();
    }
    let dist = |i: usize, s: u32| {
        if s == u32::MAX {
            return f32::INFINITY;
        }
        let s = s as usize;
        ((i % grid.w) as f32 - (s % grid.w) as f32).hypot((i / grid.w) as f32 - (s / grid.w) as f32)
    };
    let off: Vec<bool> = on.iter().map(|&o| !o).collect();
    let to_off = nearest_seed(grid.w, grid.h, [1.0, 1.0], &off);
    let eroded: Vec<bool> = (0..grid.len())
        .map(|i| dist(i, to_off[i]) > radius)
        .collect();
    let to_core = nearest_seed(grid.w, grid.h, [1.0, 1.0], &eroded);
    (0..grid.len())
        .map(|i| on[i] && dist(i, to_core[i]) <= radius)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_mean_of_a_constant_is_the_constant_and_weights_mask_cells() {
        let grid = Grid { w: 9, h: 7 };
        let v = vec![2.5; 63];
        let mut wts = vec![1.0; 63];
        assert!(
            box_mean(grid, &v, &wts, 3)
                .iter()
                .all(|&m| (m - 2.5).abs() < 1e-6)
        );
        let mut v2 = v.clone();
        v2[30] = 100.0;
        wts[30] = 0.0;
        assert!(
            box_mean(grid, &v2, &wts, 5)
                .iter()
                .all(|&m| (m - 2.5).abs() < 1e-6)
        );
    }

    #[test]
    fn opening_removes_a_thin_strip_but_keeps_a_block() {
        let grid = Grid { w: 40, h: 20 };
        // A 12 x 12 block and a 2-cell-wide strip leaving it.
        let on: Vec<bool> = (0..grid.len())
            .map(|i| {
                let (c, r) = (i % 40, i / 40);
                (4..16).contains(&c) && (4..16).contains(&r) || (9..11).contains(&r) && c < 38
            })
            .collect();
        let open = opening(grid, &on, 3.0);
        assert!(open[10 * 40 + 10]);
        assert!(!open[10 * 40 + 30]);
        let (_, sizes) = components(grid, &on);
        assert_eq!(sizes.len(), 1);
    }

    #[test]
    fn only_small_enclosed_holes_are_filled() {
        let grid = Grid { w: 10, h: 10 };
        let mut keep = vec![true; 100];
        keep[55] = false; // enclosed, 1 cell
        keep[0] = false; // on the border
        for i in 20..24 {
            keep[i + 10] = false; // enclosed, 4 cells
        }
        fill_small_holes(grid, &mut keep, 2);
        assert!(keep[55] && !keep[0] && !keep[30]);
    }
}
