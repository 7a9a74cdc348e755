//! The rule for cells the elevation map has not observed (NaN), and the height grid the
//! crop sampler reads.
//!
//! elevation_mapping_cupy leaves cells NaN where no return fell, the footprint under the
//! robot among them. The rule: a NaN cell within `fill_radius_m` of an observed cell takes
//! the height of the nearest observed cell (8-connected grid distance, so the footprint
//! reads as the ground around it); a NaN cell farther from any observation reads as the
//! ground under the vehicle plus the policy's off-map height (a drop of 0.5 m for the
//! bundled policies), so a large unmapped area looks unsafe, as the map's edge does in
//! training.

use std::collections::VecDeque;

use vw_terrain::Heightmap;

use crate::error::{Result, RosError};
use crate::gridmap::GridCells;

/// How NaN cells are filled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FillConfig {
    /// Largest distance (m) from an observed cell at which a NaN cell copies it.
    /// Default 0.3: the V4W's half diagonal (0.23 m) plus a margin, so the footprint
    /// hole fills from the ground around it.
    pub fill_radius_m: f32,
}

impl Default for FillConfig {
    fn default() -> Self {
        Self { fill_radius_m: 0.3 }
    }
}

/// Copies the nearest observed value into each NaN cell within `radius` cells (multi-
/// source breadth-first search over the 8 neighbours); farther cells stay NaN.
pub fn fill_nearest(cells: &mut GridCells, radius: usize) {
    let (rows, cols) = (cells.rows, cells.cols);
    let mut dist = vec![usize::MAX; rows * cols];
    let mut queue = VecDeque::new();
    for (k, v) in cells.values.iter().enumerate() {
        if v.is_finite() {
            dist[k] = 0;
            queue.push_back(k);
        }
    }
    while let Some(k) = queue.pop_front() {
        if dist[k] >= radius {
            continue;
        }
        let (i, j) = (k / cols, k % cols);
        for di in -1i64..=1 {
            for dj in -1i64..=1 {
                let (ni, nj) = (i as i64 + di, j as i64 + dj);
                if ni < 0 || nj < 0 || ni >= rows as i64 || nj >= cols as i64 {
                    continue;
                }
                let n = ni as usize * cols + nj as usize;
                if dist[n] == usize::MAX {
                    dist[n] = dist[k] + 1;
                    cells.values[n] = cells.values[k];
                    queue.push_back(n);
                }
            }
        }
    }
}

/// The grid as a [`Heightmap`] centred on the map centre (x along grid_map's rows
/// reversed, y along its columns reversed), with NaN cells replaced by `fallback`.
pub fn to_heightmap(cells: &GridCells, fallback: f32) -> Result<Heightmap> {
    let (rows, cols) = (cells.rows, cells.cols);
    let res = cells.resolution;
    let mut heights = vec![0.0f32; rows * cols];
    for i in 0..rows {
        for j in 0..cols {
            let v = cells.values[i * cols + j];
            let (ix, iy) = (rows - 1 - i, cols - 1 - j);
            heights[iy * rows + ix] = if v.is_finite() { v } else { fallback };
        }
    }
    let extent = [(rows - 1) as f32 * res, (cols - 1) as f32 * res];
    Heightmap::new(rows, cols, extent, heights)
        .map_err(|e| RosError::BadGridMap(format!("cannot build the height grid: {e}")))
}
