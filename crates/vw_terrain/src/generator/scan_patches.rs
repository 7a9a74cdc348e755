//! Rugged maps stitched from patches of a real scan, as the original authors built their
//! rugged terrain: random patches, random flips, tiled over the course.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::check_value;
use crate::error::{Result, TerrainError};
use crate::heightmap::Heightmap;

/// Parameters of the scan-patch generator. Lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScanPatchConfig {
    /// Output course size `[x, y]` (m). Default `[3.1, 1.3]`.
    pub extent: [f32; 2],
    /// Output grid spacing (m). Default 0.01.
    pub cell_size: f32,
    /// Side of each square patch cut from the scan (m). Default 0.6.
    pub patch_size: f32,
    /// Width of the cross-fade where neighbouring patches overlap (m), so tiles meet
    /// without artificial cliffs. Default 0.1.
    pub feather: f32,
    /// Mirror each patch in x and/or y with probability 1/2 each. Default true.
    pub random_flips: bool,
    /// Percentile (0-100) of the source heights taken as the new floor: heights are
    /// shifted so that it lies at 0 m, and clamped at 0. Default 2.
    pub floor_percentile: f32,
    /// Heights above this are clamped (m). Default 0.5.
    pub max_height: f32,
}

impl Default for ScanPatchConfig {
    fn default() -> Self {
        Self {
            extent: [3.1, 1.3],
            cell_size: 0.01,
            patch_size: 0.6,
            feather: 0.1,
            random_flips: true,
            floor_percentile: 2.0,
            max_height: 0.5,
        }
    }
}

impl ScanPatchConfig {
    /// Checks every parameter against its documented range.
    pub fn validate(&self) -> Result<()> {
        check_value("cell_size", self.cell_size, 1e-4, 1.0)?;
        check_value("patch_size", self.patch_size, 10.0 * self.cell_size, 100.0)?;
        check_value("feather", self.feather, 0.0, 0.5 * self.patch_size)?;
        check_value("floor_percentile", self.floor_percentile, 0.0, 100.0)?;
        check_value("max_height", self.max_height, 1e-3, 100.0)
    }
}

/// Tiles the output course with randomly placed, randomly flipped square patches of
/// `source` (typically a scan's rock field), cross-fading where they overlap. Pure in
/// `(cfg, source, rng)`.
pub fn generate_scan_patches(
    cfg: &ScanPatchConfig,
    source: &Heightmap,
    rng: &mut impl Rng,
) -> Result<Heightmap> {
    cfg.validate()?;
    let [sx, sy] = source.extent();
    if sx < cfg.patch_size || sy < cfg.patch_size {
        return Err(TerrainError::invalid(
            "patch_size",
            cfg.patch_size,
            "must not exceed the source map's extent",
        ));
    }
    let floor = percentile(source.heights(), cfg.floor_percentile);
    let out = Heightmap::with_cell_size(cfg.extent, cfg.cell_size, 0.0)?;
    let (nx, ny) = (out.nx(), out.ny());
    let [dx, dy] = out.cell_size();
    let [ox, oy] = out.min_corner();
    let [smx, smy] = source.min_corner();
    let (patch, feather) = (cfg.patch_size, cfg.feather);
    let stride = patch - feather;
    let tiles = |e: f32| (((e - feather) / stride).ceil() as usize).max(1);

    let mut sum = vec![0.0f32; nx * ny];
    let mut weight = vec![0.0f32; nx * ny];
    for ty in 0..tiles(cfg.extent[1]) {
        for tx in 0..tiles(cfg.extent[0]) {
            let (tile_x, tile_y) = (ox + tx as f32 * stride, oy + ty as f32 * stride);
            let src_x = smx + rng.random_range(0.0..=sx - patch);
            let src_y = smy + rng.random_range(0.0..=sy - patch);
            let (flip_x, flip_y) = if cfg.random_flips {
                (rng.random_bool(0.5), rng.random_bool(0.5))
            } else {
                (false, false)
            };
            let ix0 = ((tile_x - ox) / dx).floor().max(0.0) as usize;
            let iy0 = ((tile_y - oy) / dy).floor().max(0.0) as usize;
            let ix1 = (((tile_x + patch - ox) / dx).ceil() as usize).min(nx - 1);
            let iy1 = (((tile_y + patch - oy) / dy).ceil() as usize).min(ny - 1);
            for iy in iy0..=iy1 {
                let ly = oy + iy as f32 * dy - tile_y;
                if !(0.0..=patch).contains(&ly) {
                    continue;
                }
                let wy = ramp(ly, patch, feather, dy);
                let qy = src_y + if flip_y { patch - ly } else { ly };
                for ix in ix0..=ix1 {
                    let lx = ox + ix as f32 * dx - tile_x;
                    if !(0.0..=patch).contains(&lx) {
                        continue;
                    }
                    let w = ramp(lx, patch, feather, dx) * wy;
                    let qx = src_x + if flip_x { patch - lx } else { lx };
                    sum[iy * nx + ix] += w * source.height_at_clamped(qx, qy);
                    weight[iy * nx + ix] += w;
                }
            }
        }
    }
    let heights = sum
        .iter()
        .zip(&weight)
        .map(|(&s, &w)| {
            if w > 0.0 {
                (s / w - floor).clamp(0.0, cfg.max_height)
            } else {
                0.0
            }
        })
        .collect();
    Heightmap::new(nx, ny, cfg.extent, heights)
}

/// Cross-fade weight at position `l` inside a patch of side `patch`: rises linearly over
/// `feather` from each side, never quite 0 so a lone tile at the map edge still counts.
fn ramp(l: f32, patch: f32, feather: f32, cell: f32) -> f32 {
    if feather <= 0.0 {
        return 1.0;
    }
    ((l.min(patch - l) + cell) / feather).clamp(0.0, 1.0)
}

/// The `p`-th percentile (0-100) of `values`, nearest rank.
fn percentile(values: &[f32], p: f32) -> f32 {
    let mut v = values.to_vec();
    let k = ((v.len() - 1) as f32 * p / 100.0).round() as usize;
    *v.select_nth_unstable_by(k, f32::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn cross_fading_stays_within_the_source_range() {
        // A weighted mean of source samples can never leave the source's range: no seam
        // overshoots, and the floor shift puts the lowest percentile at 0.
        let source =
            Heightmap::from_fn(101, 101, [1.0, 1.0], |x, y| 0.3 + 0.1 * x - 0.05 * y).unwrap();
        let cfg = ScanPatchConfig {
            floor_percentile: 0.0,
            ..Default::default()
        };
        let map = generate_scan_patches(&cfg, &source, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
        assert_eq!((map.nx(), map.ny()), (311, 131));
        let span = source.max() - source.min();
        assert!(
            map.heights()
                .iter()
                .all(|&h| (0.0..=span + 1e-5).contains(&h))
        );
        assert!(
            map.stats().std_dev > 0.01,
            "patches must carry the source's relief"
        );
    }

    #[test]
    fn patch_larger_than_source_is_an_error() {
        let source = Heightmap::flat(11, 11, [0.5, 0.5], 0.0).unwrap();
        let cfg = ScanPatchConfig::default();
        assert!(generate_scan_patches(&cfg, &source, &mut ChaCha8Rng::seed_from_u64(0)).is_err());
    }
}
