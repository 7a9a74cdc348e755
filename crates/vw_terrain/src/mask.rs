//! Which samples of a heightmap are terrain and which are excluded (mapping artefacts,
//! walls, floor outside a scan's rock field), with the distance lookups the task sampler
//! and the crop need.
//!
//! An excluded sample is off the map for everything: [`crate::Heightmap::contains`] is
//! false there (so the simulator reports the vehicle off the map and refuses to spawn it
//! there), the crop reads its off-map value there, and the task sampler keeps starts and
//! goals out of it.

use crate::error::{Result, TerrainError};

/// Index meaning "no such sample".
const NONE: u32 = u32::MAX;

/// A validity flag per grid sample (same layout as the heightmap's heights: row-major,
/// row 0 at minimum y), plus for every sample the nearest valid and the nearest
/// excluded sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainMask {
    nx: usize,
    ny: usize,
    valid: Vec<bool>,
    nearest_valid: Vec<u32>,
    nearest_excluded: Vec<u32>,
}

impl TerrainMask {
    /// A mask over an `nx x ny` grid with cells `cell` metres apart (`[dx, dy]`).
    /// Fails if the length is wrong or no sample is valid.
    pub fn new(nx: usize, ny: usize, cell: [f32; 2], valid: Vec<bool>) -> Result<Self> {
        if valid.len() != nx.saturating_mul(ny) || nx * ny > NONE as usize {
            return Err(TerrainError::SizeMismatch {
                nx,
                ny,
                expected: nx.saturating_mul(ny),
                len: valid.len(),
            });
        }
        if !valid.iter().any(|&v| v) {
            return Err(TerrainError::invalid(
                "mask",
                "all samples excluded",
                "at least one sample must be valid",
            ));
        }
        let nearest_valid = nearest_seed(nx, ny, cell, &valid);
        let excluded: Vec<bool> = valid.iter().map(|&v| !v).collect();
        let nearest_excluded = nearest_seed(nx, ny, cell, &excluded);
        Ok(Self {
            nx,
            ny,
            valid,
            nearest_valid,
            nearest_excluded,
        })
    }

    /// Samples along x.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Samples along y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Validity per sample, row-major, row 0 at minimum y.
    pub fn valid(&self) -> &[bool] {
        &self.valid
    }

    /// Whether sample `i` (row-major index) is valid.
    pub fn is_valid(&self, i: usize) -> bool {
        self.valid[i]
    }

    /// Number of valid samples.
    pub fn valid_count(&self) -> usize {
        self.valid.iter().filter(|&&v| v).count()
    }

    /// The valid sample nearest to sample `i` (`i` itself when it is valid).
    pub fn nearest_valid(&self, i: usize) -> usize {
        self.nearest_valid[i] as usize
    }

    /// The excluded sample nearest to sample `i`, if any sample is excluded.
    pub fn nearest_excluded(&self, i: usize) -> Option<usize> {
        let s = self.nearest_excluded[i];
        (s != NONE).then_some(s as usize)
    }

    /// The sub-mask of samples `ix0..ix0 + nx`, `iy0..iy0 + ny` (window checked by the
    /// caller); `None` when no sample of the window is valid.
    pub(crate) fn window(
        &self,
        ix0: usize,
        iy0: usize,
        nx: usize,
        ny: usize,
        cell: [f32; 2],
    ) -> Option<Self> {
        let valid: Vec<bool> = (iy0..iy0 + ny)
            .flat_map(|iy| self.valid[iy * self.nx + ix0..iy * self.nx + ix0 + nx].to_vec())
            .collect();
        Self::new(nx, ny, cell, valid).ok()
    }
}

/// For every sample the nearest sample with `seed` set (or [`NONE`] if there is none),
/// by two raster passes propagating nearest seeds between 8-neighbours (Danielsson's
/// sequential Euclidean distance transform: exact up to rare sub-cell errors).
pub(crate) fn nearest_seed(nx: usize, ny: usize, cell: [f32; 2], seed: &[bool]) -> Vec<u32> {
    let mut near: Vec<u32> = (0..nx * ny)
        .map(|i| if seed[i] { i as u32 } else { NONE })
        .collect();
    if near.iter().all(|&s| s == NONE) {
        return near;
    }
    let d2 = |i: usize, s: u32| {
        if s == NONE {
            return f32::INFINITY;
        }
        let s = s as usize;
        let ddx = ((i % nx) as f32 - (s % nx) as f32) * cell[0];
        let ddy = ((i / nx) as f32 - (s / nx) as f32) * cell[1];
        ddx * ddx + ddy * ddy
    };
    let relax = |i: usize, nbs: &[(isize, isize)], near: &mut Vec<u32>| {
        let (ix, iy) = ((i % nx) as isize, (i / nx) as isize);
        for &(ox, oy) in nbs {
            let (jx, jy) = (ix + ox, iy + oy);
            if jx < 0 || jy < 0 || jx >= nx as isize || jy >= ny as isize {
                continue;
            }
            let cand = near[jy as usize * nx + jx as usize];
            if d2(i, cand) < d2(i, near[i]) {
                near[i] = cand;
            }
        }
    };
    const FORWARD: [(isize, isize); 4] = [(-1, 0), (-1, -1), (0, -1), (1, -1)];
    const BACKWARD: [(isize, isize); 4] = [(1, 0), (1, 1), (0, 1), (-1, 1)];
    for i in 0..nx * ny {
        relax(i, &FORWARD, &mut near);
    }
    for i in (0..nx * ny).rev() {
        relax(i, &BACKWARD, &mut near);
    }
    near
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_seed_is_the_closest_one() {
        let (nx, ny) = (23, 17);
        let seeds = [(3usize, 4usize), (19, 2), (11, 15)];
        let mut seed = vec![false; nx * ny];
        for &(x, y) in &seeds {
            seed[y * nx + x] = true;
        }
        let near = nearest_seed(nx, ny, [1.0, 1.0], &seed);
        for (i, &s) in near.iter().enumerate() {
            let (x, y) = ((i % nx) as f32, (i / nx) as f32);
            let best = seeds
                .iter()
                .map(|&(sx, sy)| (x - sx as f32).hypot(y - sy as f32))
                .fold(f32::INFINITY, f32::min);
            let s = s as usize;
            let got = (x - (s % nx) as f32).hypot(y - (s / nx) as f32);
            assert!((got - best).abs() < 1e-4, "sample {i}: {got} vs {best}");
        }
    }

    #[test]
    fn masks_need_a_valid_sample_and_the_right_length() {
        assert!(TerrainMask::new(3, 3, [1.0; 2], vec![false; 9]).is_err());
        assert!(TerrainMask::new(3, 3, [1.0; 2], vec![true; 8]).is_err());
        let m = TerrainMask::new(3, 1, [1.0; 2], vec![true, false, true]).unwrap();
        assert_eq!(m.nearest_valid(1) % 2, 0);
        assert_eq!(m.nearest_excluded(0), Some(1));
        assert_eq!(m.valid_count(), 2);
    }
}
