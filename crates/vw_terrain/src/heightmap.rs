//! The regular height grid every other part of Vertiwheel drives on.

use std::sync::Arc;

use crate::error::{Result, TerrainError};
use crate::mask::TerrainMask;
use crate::stats::HeightmapStats;

/// Terrain heights in metres on a regular grid, centred on the origin.
///
/// Layout: `nx` samples along x (columns) and `ny` along y (rows), stored row-major with
/// row 0 at the *minimum* y. Sample `(ix, iy)` sits at
/// `x = -extent_x / 2 + ix * dx`, `y = -extent_y / 2 + iy * dy`, with
/// `dx = extent_x / (nx - 1)`: the outermost samples lie on the map's edges, as Chrono
/// places one mesh vertex per image pixel. Between samples the surface is bilinear.
///
/// A map may carry a [`TerrainMask`]: its excluded samples are off the map for every
/// query that asks whether a point is on it ([`Heightmap::contains`], and so `height_at`,
/// `gradient_at`, `normal_at`), while their heights stay defined for the physics.
///
/// Invariants (checked by every constructor): `nx, ny >= 2`, the extent is finite and
/// positive, and every height is finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Heightmap {
    nx: usize,
    ny: usize,
    extent: [f32; 2],
    heights: Vec<f32>,
    mask: Option<Arc<TerrainMask>>,
}

impl Heightmap {
    /// Builds a map from row-major heights (row 0 = minimum y).
    pub fn new(nx: usize, ny: usize, extent: [f32; 2], heights: Vec<f32>) -> Result<Self> {
        validate_grid(nx, ny, extent)?;
        if heights.len() != nx * ny {
            return Err(TerrainError::SizeMismatch {
                nx,
                ny,
                expected: nx * ny,
                len: heights.len(),
            });
        }
        if let Some(i) = heights.iter().position(|h| !h.is_finite()) {
            return Err(TerrainError::NonFiniteHeight {
                ix: i % nx,
                iy: i / nx,
                value: heights[i],
            });
        }
        Ok(Self {
            nx,
            ny,
            extent,
            heights,
            mask: None,
        })
    }

    /// The map with samples whose `valid` flag is false excluded (row-major, row 0 at
    /// minimum y). Fails if the length is wrong or nothing stays valid.
    pub fn with_mask(mut self, valid: Vec<bool>) -> Result<Self> {
        let mask = TerrainMask::new(self.nx, self.ny, self.cell_size(), valid)?;
        self.mask = Some(Arc::new(mask));
        Ok(self)
    }

    /// The map without its mask: every sample valid.
    pub fn without_mask(mut self) -> Self {
        self.mask = None;
        self
    }

    /// The mask, if the map has excluded samples.
    pub fn mask(&self) -> Option<&TerrainMask> {
        self.mask.as_deref()
    }

    /// Row-major index of the sample nearest to `(x, y)` (the point clamped onto the grid).
    pub fn nearest_index(&self, x: f32, y: f32) -> usize {
        let [dx, dy] = self.cell_size();
        let [x0, y0] = self.min_corner();
        let ix = ((x - x0) / dx).round().clamp(0.0, (self.nx - 1) as f32) as usize;
        let iy = ((y - y0) / dy).round().clamp(0.0, (self.ny - 1) as f32) as usize;
        iy * self.nx + ix
    }

    /// Distance (m) from `(x, y)` to the nearest excluded sample: 0 on an excluded one,
    /// infinite on a map without exclusions. The map's outer edge is not counted.
    pub fn clearance(&self, x: f32, y: f32) -> f32 {
        let Some(mask) = self.mask() else {
            return f32::INFINITY;
        };
        let i = self.nearest_index(x, y);
        if !mask.is_valid(i) {
            return 0.0;
        }
        match mask.nearest_excluded(i) {
            None => f32::INFINITY,
            Some(s) => {
                let [sx, sy] = self.sample_position(s % self.nx, s / self.nx);
                (x - sx).hypot(y - sy)
            }
        }
    }

    /// A flat map at `height` metres.
    pub fn flat(nx: usize, ny: usize, extent: [f32; 2], height: f32) -> Result<Self> {
        Self::new(nx, ny, extent, vec![height; nx.saturating_mul(ny)])
    }

    /// Samples `f(x, y)` (world metres) at every grid point.
    pub fn from_fn(
        nx: usize,
        ny: usize,
        extent: [f32; 2],
        mut f: impl FnMut(f32, f32) -> f32,
    ) -> Result<Self> {
        validate_grid(nx, ny, extent)?;
        let (dx, dy) = (extent[0] / (nx - 1) as f32, extent[1] / (ny - 1) as f32);
        let (x0, y0) = (-0.5 * extent[0], -0.5 * extent[1]);
        let mut heights = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                heights.push(f(x0 + ix as f32 * dx, y0 + iy as f32 * dy));
            }
        }
        Self::new(nx, ny, extent, heights)
    }

    /// A grid covering `extent` with samples about `cell_size` metres apart
    /// (rounded so the samples land exactly on both edges), all at `height`.
    pub fn with_cell_size(extent: [f32; 2], cell_size: f32, height: f32) -> Result<Self> {
        vw_range::positive("cell_size", cell_size)?;
        validate_grid(2, 2, extent)?;
        let samples = |e: f32| ((e / cell_size).round() as usize).max(1) + 1;
        Self::flat(samples(extent[0]), samples(extent[1]), extent, height)
    }

    /// Samples along x.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Samples along y.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Size of the map in metres, `[x, y]`.
    pub fn extent(&self) -> [f32; 2] {
        self.extent
    }

    /// Distance between neighbouring samples in metres, `[dx, dy]`.
    pub fn cell_size(&self) -> [f32; 2] {
        [
            self.extent[0] / (self.nx - 1) as f32,
            self.extent[1] / (self.ny - 1) as f32,
        ]
    }

    /// World coordinates of the minimum corner, `[x, y]`.
    pub fn min_corner(&self) -> [f32; 2] {
        [-0.5 * self.extent[0], -0.5 * self.extent[1]]
    }

    /// Row-major heights, row 0 at minimum y.
    pub fn heights(&self) -> &[f32] {
        &self.heights
    }

    /// Consumes the map, returning its heights.
    pub fn into_heights(self) -> Vec<f32> {
        self.heights
    }

    /// Height of sample `(ix, iy)`, or `None` outside the grid.
    pub fn get(&self, ix: usize, iy: usize) -> Option<f32> {
        (ix < self.nx && iy < self.ny).then(|| self.heights[iy * self.nx + ix])
    }

    /// World position `[x, y]` of sample `(ix, iy)`.
    pub fn sample_position(&self, ix: usize, iy: usize) -> [f32; 2] {
        let [dx, dy] = self.cell_size();
        let [x0, y0] = self.min_corner();
        [x0 + ix as f32 * dx, y0 + iy as f32 * dy]
    }

    /// Whether world point `(x, y)` lies on the map (edges included) and its nearest
    /// sample is not excluded by the mask.
    pub fn contains(&self, x: f32, y: f32) -> bool {
        self.in_bounds(x, y)
            && self
                .mask()
                .is_none_or(|m| m.is_valid(self.nearest_index(x, y)))
    }

    /// Whether world point `(x, y)` lies within the grid's extent (edges included),
    /// whatever the mask says.
    pub fn in_bounds(&self, x: f32, y: f32) -> bool {
        x.abs() <= 0.5 * self.extent[0] && y.abs() <= 0.5 * self.extent[1]
    }

    /// Applies `f` to every height, keeping the grid and the mask. Fails if `f` produces
    /// a non-finite value.
    pub fn map_heights(&self, mut f: impl FnMut(f32) -> f32) -> Result<Self> {
        let heights = self.heights.iter().map(|&h| f(h)).collect();
        let mut map = Self::new(self.nx, self.ny, self.extent, heights)?;
        map.mask = self.mask.clone();
        Ok(map)
    }

    /// Bilinear height at world point `(x, y)`, or `None` off the map.
    pub fn height_at(&self, x: f32, y: f32) -> Option<f32> {
        self.contains(x, y).then(|| self.cell_at(x, y).height())
    }

    /// Bilinear height at `(x, y)` with the point clamped onto the map first.
    pub fn height_at_clamped(&self, x: f32, y: f32) -> f32 {
        self.cell_at(x, y).height()
    }

    /// Gradient `[dh/dx, dh/dy]` of the bilinear surface at `(x, y)`, or `None` off the map.
    pub fn gradient_at(&self, x: f32, y: f32) -> Option<[f32; 2]> {
        self.contains(x, y).then(|| self.cell_at(x, y).gradient())
    }

    /// Unit upward surface normal `[nx, ny, nz]` at `(x, y)`, or `None` off the map.
    pub fn normal_at(&self, x: f32, y: f32) -> Option<[f32; 3]> {
        let [gx, gy] = self.gradient_at(x, y)?;
        let inv = 1.0 / (gx * gx + gy * gy + 1.0).sqrt();
        Some([-gx * inv, -gy * inv, inv])
    }

    /// Lowest height.
    pub fn min(&self) -> f32 {
        self.heights.iter().copied().fold(f32::INFINITY, f32::min)
    }

    /// Highest height.
    pub fn max(&self) -> f32 {
        self.heights
            .iter()
            .copied()
            .fold(f32::NEG_INFINITY, f32::max)
    }

    /// Summary statistics (heights, slopes).
    pub fn stats(&self) -> HeightmapStats {
        HeightmapStats::of(self)
    }

    /// Whether `other` has the same sample counts and extent.
    pub fn same_grid(&self, other: &Self) -> bool {
        self.nx == other.nx && self.ny == other.ny && self.extent == other.extent
    }

    /// A one-line description of the grid, for messages.
    pub fn describe_grid(&self) -> String {
        format!(
            "{} x {} samples over {} m x {} m",
            self.nx, self.ny, self.extent[0], self.extent[1]
        )
    }

    /// Sub-grid of samples `ix0..ix0 + nx`, `iy0..iy0 + ny`, re-centred on the origin.
    pub fn sub_grid(&self, ix0: usize, iy0: usize, nx: usize, ny: usize) -> Result<Self> {
        if ix0 + nx > self.nx || iy0 + ny > self.ny {
            return Err(TerrainError::invalid(
                "sub_grid",
                format!("{nx} x {ny} at ({ix0}, {iy0})"),
                "window must lie inside the grid",
            ));
        }
        let [dx, dy] = self.cell_size();
        let extent = [
            dx * nx.saturating_sub(1) as f32,
            dy * ny.saturating_sub(1) as f32,
        ];
        let heights = (iy0..iy0 + ny)
            .flat_map(|iy| {
                self.heights[iy * self.nx + ix0..iy * self.nx + ix0 + nx]
                    .iter()
                    .copied()
            })
            .collect();
        let mut map = Self::new(nx, ny, extent, heights)?;
        if let Some(mask) = self.mask() {
            let sub = mask
                .window(ix0, iy0, nx, ny, map.cell_size())
                .ok_or_else(|| {
                    TerrainError::invalid(
                        "sub_grid",
                        format!("{nx} x {ny} at ({ix0}, {iy0})"),
                        "window holds no valid sample",
                    )
                })?;
            map.mask = Some(Arc::new(sub));
        }
        Ok(map)
    }

    /// The bilinear cell containing `(x, y)` (clamped onto the map).
    fn cell_at(&self, x: f32, y: f32) -> BilinearCell {
        let [dx, dy] = self.cell_size();
        let [x0, y0] = self.min_corner();
        let gx = ((x - x0) / dx).clamp(0.0, (self.nx - 1) as f32);
        let gy = ((y - y0) / dy).clamp(0.0, (self.ny - 1) as f32);
        // The last cell owns the far edge, so indices stop one short of the end.
        let ix = (gx as usize).min(self.nx - 2);
        let iy = (gy as usize).min(self.ny - 2);
        let i = iy * self.nx + ix;
        BilinearCell {
            h00: self.heights[i],
            h10: self.heights[i + 1],
            h01: self.heights[i + self.nx],
            h11: self.heights[i + self.nx + 1],
            tx: gx - ix as f32,
            ty: gy - iy as f32,
            dx,
            dy,
        }
    }
}

/// The four corner heights around a query point and its fractional position.
struct BilinearCell {
    h00: f32,
    h10: f32,
    h01: f32,
    h11: f32,
    tx: f32,
    ty: f32,
    dx: f32,
    dy: f32,
}

impl BilinearCell {
    /// Weighted form, so grid samples come back exactly (no `a + (b - a)` rounding).
    fn height(&self) -> f32 {
        let (tx, ty) = (self.tx, self.ty);
        let bottom = self.h00 * (1.0 - tx) + self.h10 * tx;
        let top = self.h01 * (1.0 - tx) + self.h11 * tx;
        bottom * (1.0 - ty) + top * ty
    }

    fn gradient(&self) -> [f32; 2] {
        let ddx =
            ((self.h10 - self.h00) * (1.0 - self.ty) + (self.h11 - self.h01) * self.ty) / self.dx;
        let ddy =
            ((self.h01 - self.h00) * (1.0 - self.tx) + (self.h11 - self.h10) * self.tx) / self.dy;
        [ddx, ddy]
    }
}

pub(crate) fn validate_grid(nx: usize, ny: usize, extent: [f32; 2]) -> Result<()> {
    if nx < 2 || ny < 2 {
        return Err(TerrainError::GridTooSmall { nx, ny });
    }
    if !extent.iter().all(|e| e.is_finite() && *e > 0.0) {
        return Err(TerrainError::InvalidExtent {
            x: extent[0],
            y: extent[1],
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(a: f32, b: f32, c: f32) -> Heightmap {
        Heightmap::from_fn(21, 11, [2.0, 1.0], |x, y| a * x + b * y + c).unwrap()
    }

    #[test]
    fn bilinear_is_exact_on_planes() {
        let map = plane(0.3, -0.2, 0.1);
        for &(x, y) in &[(0.0, 0.0), (0.33, -0.41), (-0.99, 0.49), (1.0, 0.5)] {
            let h = map.height_at(x, y).unwrap();
            assert!(
                (h - (0.3 * x - 0.2 * y + 0.1)).abs() < 1e-5,
                "({x},{y}) -> {h}"
            );
            let [gx, gy] = map.gradient_at(x, y).unwrap();
            assert!((gx - 0.3).abs() < 1e-4 && (gy + 0.2).abs() < 1e-4);
        }
    }

    #[test]
    fn normal_is_unit_and_tilts_downhill() {
        let map = plane(1.0, 0.0, 0.0); // 45 degrees rising along +x
        let n = map.normal_at(0.1, 0.2).unwrap();
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-6);
        assert!((n[0] + std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5 && n[1].abs() < 1e-6);
    }

    #[test]
    fn queries_off_the_map_are_none() {
        let map = plane(0.0, 0.0, 1.0);
        assert_eq!(map.height_at(1.01, 0.0), None);
        assert_eq!(map.normal_at(0.0, -0.51), None);
        assert_eq!(map.height_at_clamped(5.0, 5.0), 1.0);
    }

    #[test]
    fn constructors_reject_bad_grids() {
        assert!(matches!(
            Heightmap::flat(1, 5, [1.0, 1.0], 0.0),
            Err(TerrainError::GridTooSmall { .. })
        ));
        assert!(matches!(
            Heightmap::flat(2, 2, [f32::NAN, 1.0], 0.0),
            Err(TerrainError::InvalidExtent { .. })
        ));
        assert!(matches!(
            Heightmap::new(2, 2, [1.0, 1.0], vec![0.0, 1.0, f32::NAN, 0.0]),
            Err(TerrainError::NonFiniteHeight { ix: 0, iy: 1, .. })
        ));
        assert!(matches!(
            Heightmap::new(3, 2, [1.0, 1.0], vec![0.0; 5]),
            Err(TerrainError::SizeMismatch { expected: 6, .. })
        ));
    }

    #[test]
    fn sub_grid_keeps_spacing() {
        let map = plane(1.0, 0.0, 0.0);
        let sub = map.sub_grid(5, 2, 11, 5).unwrap();
        assert_eq!(sub.cell_size(), map.cell_size());
        assert_eq!(sub.get(0, 0), map.get(5, 2));
        assert!(map.sub_grid(15, 0, 11, 5).is_err());
    }

    #[test]
    fn excluded_samples_are_off_the_map() {
        // Exclude the right third of a 2 m x 1 m map.
        let map = plane(0.0, 0.0, 0.2);
        let valid: Vec<bool> = (0..map.nx() * map.ny())
            .map(|i| i % map.nx() < 14)
            .collect();
        let map = map.with_mask(valid).unwrap();
        assert!(map.contains(0.0, 0.0) && map.in_bounds(0.9, 0.0));
        assert!(!map.contains(0.9, 0.0) && map.height_at(0.9, 0.0).is_none());
        // Column 14 sits at x = 0.4; (0.0, 0.0) is 0.4 m from it.
        assert!((map.clearance(0.0, 0.0) - 0.4).abs() < 1e-5);
        assert_eq!(map.clearance(0.9, 0.3), 0.0);
        // Blending and cropping keep the mask.
        let half = crate::interpolate(&map, 0.5).unwrap();
        assert!(!half.contains(0.9, 0.0));
        let sub = map.sub_grid(10, 0, 8, 11).unwrap();
        assert!(sub.mask().is_some_and(|m| m.valid_count() == 4 * 11));
        assert!(map.sub_grid(15, 0, 5, 5).is_err());
    }
}
