//! The vehicle-centred, heading-aligned local elevation crop fed to the policy and the
//! naive planner. Hot code: called at every control step of every environment.

use serde::{Deserialize, Serialize};

use crate::error::{Result, TerrainError};
use crate::heightmap::Heightmap;

/// A planar pose: position in metres, heading in radians (counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x (m).
    pub x: f32,
    /// y (m).
    pub y: f32,
    /// Heading (rad).
    pub yaw: f32,
}

impl Pose2 {
    /// A pose at `(x, y)` facing `yaw`.
    pub fn new(x: f32, y: f32, yaw: f32) -> Self {
        Self { x, y, yaw }
    }
}

/// What a crop cell that falls off the map reads.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(rename_all = "snake_case")]
pub enum OffMap {
    /// The height of the nearest point on the map's edge.
    Clamp,
    /// A fixed absolute height in metres (then made relative like every cell).
    Height(f32),
}

/// Shape of the local crop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct CropConfig {
    /// Cells per side. Default 64.
    pub size: usize,
    /// Cell spacing (m). Default 0.02, so the crop covers 1.28 m x 1.28 m.
    pub cell_size: f32,
    /// Value of cells off the map. Default `Height(-0.5)`: half a metre below the
    /// generated courses' floor, so the course's edge reads as a drop, which is what it is
    /// (driving past it ends the episode), and an unmapped cell on a robot's elevation map
    /// reads as unsafe. With the floor's own height (0) the edge of the 1.3 m wide course
    /// looked like flat ground between rocks, and about 30 % of the stage 3-4 episodes
    /// ended off the map with nothing in the observation to warn of it.
    pub off_map: OffMap,
}

impl Default for CropConfig {
    fn default() -> Self {
        Self {
            size: 64,
            cell_size: 0.02,
            off_map: OffMap::Height(-0.5),
        }
    }
}

/// Samples local elevation crops.
///
/// Layout of the output, `size * size` values row-major: row 0 is the front-most row
/// (ahead of the vehicle, +x in its frame), column 0 the left-most (+y): the crop reads
/// like an image of the ground with the heading pointing up. Cell `(r, c)` is centred at
/// vehicle-frame offset `((h - r) * cell, (h - c) * cell)` with `h = (size - 1) / 2`, so
/// the pose lies at the crop's centre. Values are bilinear heights minus `reference`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropSampler {
    config: CropConfig,
}

impl CropSampler {
    /// A sampler for `config` (validated once here, not per crop).
    pub fn new(config: CropConfig) -> Result<Self> {
        if config.size < 2 {
            return Err(TerrainError::invalid(
                "size",
                config.size,
                "a crop needs at least 2 x 2 cells",
            ));
        }
        vw_range::positive("cell_size", config.cell_size)?;
        if let OffMap::Height(h) = config.off_map
            && !h.is_finite()
        {
            return Err(TerrainError::invalid("off_map", h, "must be finite"));
        }
        Ok(Self { config })
    }

    /// The configuration.
    pub fn config(&self) -> &CropConfig {
        &self.config
    }

    /// Number of values in one crop (`size * size`).
    pub fn len(&self) -> usize {
        self.config.size * self.config.size
    }

    /// Always false: a crop has at least 4 cells.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Samples a crop into a fresh vector.
    pub fn sample(&self, map: &Heightmap, pose: Pose2, reference: f32) -> Result<Vec<f32>> {
        let mut out = vec![0.0; self.len()];
        self.sample_into(map, pose, reference, &mut out)?;
        Ok(out)
    }

    /// Samples a crop into `out` (length `size * size`) without allocating.
    pub fn sample_into(
        &self,
        map: &Heightmap,
        pose: Pose2,
        reference: f32,
        out: &mut [f32],
    ) -> Result<()> {
        if out.len() != self.len() {
            return Err(TerrainError::invalid(
                "out",
                out.len(),
                "buffer length must be size * size",
            ));
        }
        if !(pose.x.is_finite()
            && pose.y.is_finite()
            && pose.yaw.is_finite()
            && reference.is_finite())
        {
            return Err(TerrainError::invalid(
                "pose",
                format!("{pose:?}, reference {reference}"),
                "must be finite",
            ));
        }
        let grid = GridFrame::new(map, pose, &self.config);
        sample_rows(
            map,
            &grid,
            self.config.size,
            reference,
            self.config.off_map,
            out,
        );
        Ok(())
    }
}

/// Crop cell `(r, c)` in the heightmap's fractional grid coordinates: an affine map
/// `g = origin + r * d_row + c * d_col`.
struct GridFrame {
    origin: [f32; 2],
    d_row: [f32; 2],
    d_col: [f32; 2],
}

impl GridFrame {
    fn new(map: &Heightmap, pose: Pose2, cfg: &CropConfig) -> Self {
        let [dx, dy] = map.cell_size();
        let [x0, y0] = map.min_corner();
        let (sin, cos) = pose.yaw.sin_cos();
        let half = (cfg.size - 1) as f32 * 0.5 * cfg.cell_size;
        // Forward (cos, sin) and left (-sin, cos); cell (0, 0) is front-left.
        let wx = pose.x + (cos - sin) * half;
        let wy = pose.y + (sin + cos) * half;
        Self {
            origin: [(wx - x0) / dx, (wy - y0) / dy],
            d_row: [-cos * cfg.cell_size / dx, -sin * cfg.cell_size / dy],
            d_col: [sin * cfg.cell_size / dx, -cos * cfg.cell_size / dy],
        }
    }

    #[inline]
    fn at(&self, r: usize, c: usize) -> [f32; 2] {
        let (r, c) = (r as f32, c as f32);
        [
            self.origin[0] + r * self.d_row[0] + c * self.d_col[0],
            self.origin[1] + r * self.d_row[1] + c * self.d_col[1],
        ]
    }
}

/// Bilinear sample at fractional grid coordinates clamped onto the map.
fn bilinear_clamped(map: &Heightmap, gx: f32, gy: f32) -> f32 {
    let (h, nx) = (map.heights(), map.nx());
    let gx = gx.clamp(0.0, (nx - 1) as f32);
    let gy = gy.clamp(0.0, (map.ny() - 1) as f32);
    let ix = (gx as usize).min(nx - 2);
    let iy = (gy as usize).min(map.ny() - 2);
    let (tx, ty) = (gx - ix as f32, gy - iy as f32);
    let i = iy * nx + ix;
    let bottom = h[i] + (h[i + 1] - h[i]) * tx;
    let top = h[i + nx] + (h[i + nx + 1] - h[i + nx]) * tx;
    bottom + (top - bottom) * ty
}

/// The half-open range of columns `c` in `0..n` for which `start + c * step` lies in
/// `[0, last]`, for one axis.
fn on_map_columns(start: f32, step: f32, last: f32, n: usize) -> (f32, f32) {
    if step == 0.0 {
        return if (0.0..=last).contains(&start) {
            (0.0, n as f32)
        } else {
            (0.0, 0.0)
        };
    }
    let (a, b) = ((0.0 - start) / step, (last - start) / step);
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    (lo.ceil().max(0.0), (hi.floor() + 1.0).min(n as f32))
}

/// Fractional bits of the fixed-point grid coordinates of the inner loop.
const FRAC_BITS: u32 = 16;
const ONE: f32 = (1u32 << FRAC_BITS) as f32;

/// Samples every row: each row is a straight segment across the grid, so the cells on
/// the map form one run of columns, found analytically. Cells before and after it follow
/// the [`OffMap`] policy; the run itself steps in 16.16 fixed point (integer adds and
/// shifts instead of float-to-int conversions; drift over a 64-cell row < 1e-3 cells)
/// with indices clamped, so rounding at the run's ends can never index out of bounds.
fn sample_rows(
    map: &Heightmap,
    grid: &GridFrame,
    n: usize,
    reference: f32,
    off: OffMap,
    out: &mut [f32],
) {
    let (h, nx) = (map.heights(), map.nx());
    let last = [(nx - 1) as f32, (map.ny() - 1) as f32];
    let (max_ix, max_iy) = ((nx - 2) as i64, (map.ny() - 2) as i64);
    let step = [
        (grid.d_col[0] * ONE).round() as i64,
        (grid.d_col[1] * ONE).round() as i64,
    ];
    for (r, row) in out.chunks_exact_mut(n).enumerate() {
        let [gx, gy] = grid.at(r, 0);
        let (x_lo, x_hi) = on_map_columns(gx, grid.d_col[0], last[0], n);
        let (y_lo, y_hi) = on_map_columns(gy, grid.d_col[1], last[1], n);
        // Both bounds clamped into 0..=n: a run may start past the row's end.
        let lo = (x_lo.max(y_lo) as usize).min(n);
        let hi = (x_hi.min(y_hi) as usize).clamp(lo, n);
        for c in (0..lo).chain(hi..n) {
            row[c] = match off {
                OffMap::Height(value) => value,
                OffMap::Clamp => {
                    let [cx, cy] = grid.at(r, c);
                    bilinear_clamped(map, cx, cy)
                }
            } - reference;
        }
        let [sx, sy] = grid.at(r, lo);
        let (mut fx, mut fy) = ((sx * ONE).round() as i64, (sy * ONE).round() as i64);
        for v in &mut row[lo..hi] {
            let ix = (fx >> FRAC_BITS).clamp(0, max_ix);
            let iy = (fy >> FRAC_BITS).clamp(0, max_iy);
            let tx = (fx - (ix << FRAC_BITS)) as f32 / ONE;
            let ty = (fy - (iy << FRAC_BITS)) as f32 / ONE;
            let i = iy as usize * nx + ix as usize;
            // One bounds check for the 2 x 2 neighbourhood instead of four.
            let quad = &h[i..i + nx + 2];
            let (a, b, c, d) = (quad[0], quad[1], quad[nx], quad[nx + 1]);
            let bottom = a + (b - a) * tx;
            let top = c + (d - c) * tx;
            *v = bottom + (top - bottom) * ty - reference;
            fx += step[0];
            fy += step[1];
        }
        if let Some(mask) = map.mask() {
            mask_row(map, mask, grid, r, (lo, hi), reference, off, row);
        }
    }
}

/// Cells of run `lo..hi` of row `r` whose nearest sample is excluded read the off-map
/// value: the fixed height, or with [`OffMap::Clamp`] the height of the valid sample
/// nearest to it (the mask's counterpart of clamping onto the map's edge).
#[allow(clippy::too_many_arguments)]
fn mask_row(
    map: &Heightmap,
    mask: &crate::mask::TerrainMask,
    grid: &GridFrame,
    r: usize,
    (lo, hi): (usize, usize),
    reference: f32,
    off: OffMap,
    row: &mut [f32],
) {
    let (nx, ny) = (map.nx(), map.ny());
    for (c, v) in row.iter_mut().enumerate().take(hi).skip(lo) {
        let [gx, gy] = grid.at(r, c);
        let ix = (gx.round().max(0.0) as usize).min(nx - 1);
        let iy = (gy.round().max(0.0) as usize).min(ny - 1);
        let i = iy * nx + ix;
        if !mask.is_valid(i) {
            *v = match off {
                OffMap::Height(value) => value,
                OffMap::Clamp => map.heights()[mask.nearest_valid(i)],
            } - reference;
        }
    }
}
