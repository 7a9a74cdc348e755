//! Summary statistics of a heightmap: what a person wants to know about a terrain at a glance.

use serde::Serialize;

use crate::heightmap::Heightmap;

/// Height and slope statistics of a [`Heightmap`]. Heights in metres, slopes in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeightmapStats {
    /// Lowest height (m).
    pub min: f32,
    /// Highest height (m).
    pub max: f32,
    /// Mean height (m).
    pub mean: f32,
    /// Standard deviation of height (m): the terrain's vertical roughness.
    pub std_dev: f32,
    /// Mean slope of the surface (deg), from central differences at each sample.
    pub mean_slope_deg: f32,
    /// 95th percentile of the slope (deg): how steep the steep parts are.
    pub p95_slope_deg: f32,
    /// Steepest slope (deg).
    pub max_slope_deg: f32,
}

impl HeightmapStats {
    /// Computes the statistics of `map` (sums in f64 so large maps stay accurate).
    pub fn of(map: &Heightmap) -> Self {
        let h = map.heights();
        let n = h.len() as f64;
        let mean = h.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let var = h
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        let mut slopes = slopes_deg(map);
        let mean_slope = slopes.iter().map(|&s| f64::from(s)).sum::<f64>() / n;
        slopes.sort_unstable_by(f32::total_cmp);
        let p95 = slopes[((slopes.len() - 1) as f64 * 0.95).round() as usize];
        Self {
            min: map.min(),
            max: map.max(),
            mean: mean as f32,
            std_dev: var.sqrt() as f32,
            mean_slope_deg: mean_slope as f32,
            p95_slope_deg: p95,
            max_slope_deg: slopes.last().copied().unwrap_or(0.0),
        }
    }
}

impl std::fmt::Display for HeightmapStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "height {:.3}..{:.3} m (mean {:.3}, std {:.3}); slope mean {:.1} deg, p95 {:.1} deg, max {:.1} deg",
            self.min,
            self.max,
            self.mean,
            self.std_dev,
            self.mean_slope_deg,
            self.p95_slope_deg,
            self.max_slope_deg
        )
    }
}

/// Slope angle at every sample, from central differences (one-sided on the edges).
fn slopes_deg(map: &Heightmap) -> Vec<f32> {
    let (nx, ny) = (map.nx(), map.ny());
    let [dx, dy] = map.cell_size();
    let h = map.heights();
    let mut out = Vec::with_capacity(h.len());
    for iy in 0..ny {
        let (ya, yb) = (iy.saturating_sub(1), (iy + 1).min(ny - 1));
        for ix in 0..nx {
            let (xa, xb) = (ix.saturating_sub(1), (ix + 1).min(nx - 1));
            let gx = (h[iy * nx + xb] - h[iy * nx + xa]) / ((xb - xa) as f32 * dx);
            let gy = (h[yb * nx + ix] - h[ya * nx + ix]) / ((yb - ya) as f32 * dy);
            out.push((gx * gx + gy * gy).sqrt().atan().to_degrees());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_statistics_are_analytic() {
        // z = x over [-1, 1]: uniform heights, 45-degree slope everywhere.
        let map = Heightmap::from_fn(201, 3, [2.0, 1.0], |x, _| x).unwrap();
        let s = map.stats();
        assert!((s.min + 1.0).abs() < 1e-6 && (s.max - 1.0).abs() < 1e-6);
        assert!(s.mean.abs() < 1e-5);
        // Std of a uniform grid on [-1, 1] tends to 1/sqrt(3).
        assert!((s.std_dev - 1.0 / 3f32.sqrt()).abs() < 0.01);
        assert!((s.max_slope_deg - 45.0).abs() < 1e-3 && (s.mean_slope_deg - 45.0).abs() < 1e-3);
    }
}
