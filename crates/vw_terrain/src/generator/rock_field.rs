//! A rock-crawling course of stacked boulders, like the paper's indoor testbed.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::{check_range, check_value};
use crate::error::Result;
use crate::heightmap::Heightmap;

/// Parameters of the boulder-field generator. Lengths in metres.
///
/// Defaults follow the paper's testbed: a 3.1 m x 1.3 m course of a few hundred rocks
/// about 0.3 m across, stacked, whose highest point reaches up to 0.5 m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RockFieldConfig {
    /// Course size `[x, y]` (m). Default `[3.1, 1.3]`.
    pub extent: [f32; 2],
    /// Grid spacing (m). Default 0.01.
    pub cell_size: f32,
    /// Number of rocks dropped onto the course. Default 300.
    pub rock_count: usize,
    /// Rock footprint diameter range (m), drawn uniformly. Default `[0.18, 0.42]`.
    pub diameter: [f32; 2],
    /// Rock height as a fraction of its diameter. Default `[0.2, 0.5]`.
    pub height_ratio: [f32; 2],
    /// Minor / major axis of the footprint ellipse. Default `[0.6, 1.0]`.
    pub elongation: [f32; 2],
    /// Super-ellipsoid exponent of the profile: 2 is an ellipsoid cap, larger is a boxier
    /// boulder with steeper sides. Default `[1.3, 2.2]`.
    pub roundness: [f32; 2],
    /// Amplitude of the low-order wobble of each rock's outline (fraction of its radius).
    /// Default 0.12.
    pub irregularity: f32,
    /// How far a rock rests on what is already there: its base sits at this fraction of
    /// the mean height under its footprint (0 = on the floor, 1 = on top). Default 0.9.
    pub settle: f32,
    /// Amplitude of small-scale surface roughness on rocks (m). Default 0.004.
    pub roughness: f32,
    /// Wavelength of that roughness (m). Default 0.04.
    pub roughness_wavelength: f32,
    /// Highest point of the course (m): rocks that would stand higher sink in. Default 0.5.
    pub max_height: f32,
    /// Rock centres keep this far from the course edge (m). Default 0.
    pub margin: f32,
}

impl Default for RockFieldConfig {
    fn default() -> Self {
        Self {
            extent: [3.1, 1.3],
            cell_size: 0.01,
            rock_count: 300,
            diameter: [0.18, 0.42],
            height_ratio: [0.2, 0.5],
            elongation: [0.6, 1.0],
            roundness: [1.3, 2.2],
            irregularity: 0.12,
            settle: 0.9,
            roughness: 0.004,
            roughness_wavelength: 0.04,
            max_height: 0.5,
            margin: 0.0,
        }
    }
}

impl RockFieldConfig {
    /// Checks every parameter against its documented range.
    pub fn validate(&self) -> Result<()> {
        check_value("cell_size", self.cell_size, 1e-4, 1.0)?;
        check_range("diameter", self.diameter, 1e-3, 10.0)?;
        check_range("height_ratio", self.height_ratio, 0.0, 10.0)?;
        check_range("elongation", self.elongation, 0.05, 1.0)?;
        check_range("roundness", self.roundness, 0.5, 16.0)?;
        check_value("irregularity", self.irregularity, 0.0, 0.5)?;
        check_value("settle", self.settle, 0.0, 1.0)?;
        check_value("roughness", self.roughness, 0.0, 1.0)?;
        check_value(
            "roughness_wavelength",
            self.roughness_wavelength,
            1e-3,
            10.0,
        )?;
        check_value("max_height", self.max_height, 1e-3, 100.0)?;
        let half_min = 0.5 * self.extent[0].min(self.extent[1]);
        check_value(
            "margin",
            self.margin,
            0.0,
            if half_min.is_finite() { half_min } else { 0.0 },
        )?;
        Ok(())
    }
}

/// Generates a boulder field: rocks dropped one by one, each resting partly on the ones
/// below, the surface being the upper envelope of all of them. Pure in `(cfg, rng)`.
pub fn generate_rock_field(cfg: &RockFieldConfig, rng: &mut impl Rng) -> Result<Heightmap> {
    cfg.validate()?;
    let map = Heightmap::with_cell_size(cfg.extent, cfg.cell_size, 0.0)?;
    let (nx, ny) = (map.nx(), map.ny());
    let [dx, dy] = map.cell_size();
    let [x0, y0] = map.min_corner();
    let mut h = map.into_heights();

    for _ in 0..cfg.rock_count {
        let rock = Rock::sample(cfg, rng);
        let cx = rng.random_range(x0 + cfg.margin..=-x0 - cfg.margin);
        let cy = rng.random_range(y0 + cfg.margin..=-y0 - cfg.margin);
        // Footprint window in grid indices.
        let r = rock.reach;
        let ix0 = (((cx - r - x0) / dx).floor().max(0.0)) as usize;
        let ix1 = (((cx + r - x0) / dx).ceil() as usize).min(nx - 1);
        let iy0 = (((cy - r - y0) / dy).floor().max(0.0)) as usize;
        let iy1 = (((cy + r - y0) / dy).ceil() as usize).min(ny - 1);

        let mut profile = Vec::with_capacity((ix1 - ix0 + 1) * (iy1 - iy0 + 1));
        let (mut support, mut count) = (0.0f64, 0usize);
        for iy in iy0..=iy1 {
            for ix in ix0..=ix1 {
                let (x, y) = (x0 + ix as f32 * dx - cx, y0 + iy as f32 * dy - cy);
                if let Some(p) = rock.profile(x, y) {
                    support += f64::from(h[iy * nx + ix]);
                    count += 1;
                    profile.push((iy * nx + ix, p));
                }
            }
        }
        if count == 0 {
            continue;
        }
        let base = (cfg.settle * (support / count as f64) as f32)
            .min((cfg.max_height - rock.height).max(0.0));
        for (i, p) in profile {
            h[i] = h[i].max(base + p);
        }
    }

    if cfg.roughness > 0.0 {
        add_roughness(&mut h, nx, [dx, dy], cfg, rng);
    }
    for v in &mut h {
        *v = v.clamp(0.0, cfg.max_height);
    }
    Heightmap::new(nx, ny, cfg.extent, h)
}

/// One rock: a super-ellipsoid cap with a wobbly outline.
struct Rock {
    /// Radius of the window that surely holds the whole footprint (m).
    reach: f32,
    /// Semi-axes of the footprint ellipse (m).
    semi_major: f32,
    semi_minor: f32,
    height: f32,
    exponent: f32,
    cos: f32,
    sin: f32,
    /// Outline harmonics k = 2, 3, 4: (cos, sin) amplitudes.
    wobble: [(f32, f32); 3],
}

impl Rock {
    fn sample(cfg: &RockFieldConfig, rng: &mut impl Rng) -> Self {
        let d = rng.random_range(cfg.diameter[0]..=cfg.diameter[1]);
        let elong = rng.random_range(cfg.elongation[0]..=cfg.elongation[1]);
        let ratio = rng.random_range(cfg.height_ratio[0]..=cfg.height_ratio[1]);
        let exponent = rng.random_range(cfg.roundness[0]..=cfg.roundness[1]);
        let angle = rng.random_range(0.0..std::f32::consts::TAU);
        let mut wobble = [(0.0, 0.0); 3];
        for w in &mut wobble {
            let c = rng.random_range(-1.0..=1.0) * cfg.irregularity;
            let s = rng.random_range(-1.0..=1.0) * cfg.irregularity;
            *w = (c, s);
        }
        Self {
            // The outline bulges by at most 6 * irregularity (3 harmonics, 2 terms each).
            reach: 0.5 * d * (1.0 + 6.0 * cfg.irregularity),
            semi_major: 0.5 * d,
            semi_minor: 0.5 * d * elong,
            height: (d * ratio).min(cfg.max_height),
            exponent,
            cos: angle.cos(),
            sin: angle.sin(),
            wobble,
        }
    }

    /// Height of the rock's own surface above its base at offset `(x, y)` from its
    /// centre, or `None` outside its outline.
    fn profile(&self, x: f32, y: f32) -> Option<f32> {
        let u = (self.cos * x + self.sin * y) / self.semi_major;
        let v = (-self.sin * x + self.cos * y) / self.semi_minor;
        let theta = v.atan2(u);
        let mut scale = 1.0;
        for (k, &(c, s)) in self.wobble.iter().enumerate() {
            let kt = (k + 2) as f32 * theta;
            scale += c * kt.cos() + s * kt.sin();
        }
        let r = (u * u + v * v).sqrt() / scale.max(0.2);
        (r < 1.0).then(|| self.height * (1.0 - r.powf(self.exponent)).powf(1.0 / self.exponent))
    }
}

/// Adds bilinear value noise to the rock surfaces, fading out toward the bare floor so
/// the floor stays flat.
fn add_roughness(
    h: &mut [f32],
    nx: usize,
    cell: [f32; 2],
    cfg: &RockFieldConfig,
    rng: &mut impl Rng,
) {
    let ny = h.len() / nx;
    let lattice = cfg.roughness_wavelength;
    let (lx, ly) = (
        ((nx - 1) as f32 * cell[0] / lattice).ceil() as usize + 2,
        ((ny - 1) as f32 * cell[1] / lattice).ceil() as usize + 2,
    );
    let noise: Vec<f32> = (0..lx * ly)
        .map(|_| rng.random_range(-1.0..=1.0f32))
        .collect();
    let fade_height = 0.02;
    for iy in 0..ny {
        let gy = iy as f32 * cell[1] / lattice;
        let (jy, ty) = (gy as usize, gy.fract());
        for ix in 0..nx {
            let i = iy * nx + ix;
            if h[i] <= 0.0 {
                continue;
            }
            let gx = ix as f32 * cell[0] / lattice;
            let (jx, tx) = (gx as usize, gx.fract());
            let n = |a: usize, b: usize| noise[b * lx + a];
            let bottom = n(jx, jy) + (n(jx + 1, jy) - n(jx, jy)) * tx;
            let top = n(jx, jy + 1) + (n(jx + 1, jy + 1) - n(jx, jy + 1)) * tx;
            let fade = (h[i] / fade_height).min(1.0);
            h[i] += cfg.roughness * fade * (bottom + (top - bottom) * ty);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn default_course_matches_the_testbed_description() {
        let cfg = RockFieldConfig::default();
        let map = generate_rock_field(&cfg, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!((map.nx(), map.ny()), (311, 131));
        let s = map.stats();
        assert!(s.max <= cfg.max_height, "{s}");
        // Stacked: the top of the pile stands above the tallest possible single rock.
        let tallest_rock = cfg.diameter[1] * cfg.height_ratio[1];
        assert!(s.max > 1.3 * tallest_rock, "{s}");
        assert!(s.min >= 0.0);
    }

    #[test]
    fn invalid_configs_are_rejected() {
        let bad = RockFieldConfig {
            diameter: [0.4, 0.2],
            ..Default::default()
        };
        assert!(generate_rock_field(&bad, &mut ChaCha8Rng::seed_from_u64(0)).is_err());
        let nan = RockFieldConfig {
            max_height: f32::NAN,
            ..Default::default()
        };
        assert!(generate_rock_field(&nan, &mut ChaCha8Rng::seed_from_u64(0)).is_err());
        let neg = RockFieldConfig {
            extent: [-1.0, 1.0],
            ..Default::default()
        };
        assert!(generate_rock_field(&neg, &mut ChaCha8Rng::seed_from_u64(0)).is_err());
    }
}
