//! Cleaning a real elevation scan: which pixels are rock field and which are mapping
//! artefacts, judged by what the data looks like, not by where it lies.
//!
//! A pixel is excluded when it holds no data, or when its neighbourhood is
//! - *unnaturally smooth*: the mean second difference of the heights (the local
//!   curvature) is a small fraction of the rock field's typical value: interpolated or
//!   smeared bands, planar fill facets, bare floor;
//! - *streaked*: height changes run along one axis only (the mean step across rows is
//!   many times the step along them, or the reverse): smears and wall streaks;
//! - *a wall*: it stands well above the mean height of its surroundings;
//! - *floor*: it lies far below the median height of the rock field's other pixels.
//!
//! What stays is opened (thin bridges and specks removed) and only its largest
//! connected part is kept; holes smaller than a threshold inside it are kept and filled.

use serde::{Deserialize, Serialize};

use crate::grid_ops::{Grid, box_mean, components, fill_small_holes, opening};

/// Parameters of the cleaning. Lengths in metres, areas in square metres. Defaults are
/// tuned on the 13 bundled testbed scans (previews in `docs/terrain/`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CleanConfig {
    /// Clean at all; `false` keeps every pixel with data. Default true.
    pub enabled: bool,
    /// Side of the window the smoothness and streak measures average over (m).
    /// Default 0.2 (about a rock's size).
    pub window: f32,
    /// Spacing of the second differences measuring curvature (m). Default 0.05.
    pub curvature_spacing: f32,
    /// A window is unnaturally smooth when its mean curvature is below this fraction of
    /// the median over the scan's rock field. Default 0.5.
    pub smooth_fraction: f32,
    /// The field's median curvature (mean absolute second difference at
    /// `curvature_spacing`, m) must reach this, or the scan holds no rock. Default 0.005
    /// (the bundled scans have 0.04-0.07).
    pub min_curvature: f32,
    /// A window is streaked when its mean height step along one axis is at least this
    /// many times the step along the other. Default 3.
    pub streak_ratio: f32,
    /// Steps below this slope (m/m) count as this slope in the streak ratio, so that
    /// flat noise-free data is not called streaked. Default 0.2.
    pub slope_floor: f32,
    /// Side of the window giving the surrounding mean height for wall detection (m).
    /// Default 0.5.
    pub wall_window: f32,
    /// A pixel this much above its surroundings' mean height is a wall (m). Default 0.2.
    pub wall_height: f32,
    /// A pixel this much below the median height of the field's rock (the pixels of the
    /// coverage-detected field that are neither wall, streak nor smooth) is floor (m).
    /// Default 0.25 (the rocks stand about 0.1-0.2 m above their base).
    pub floor_depth: f32,
    /// Radius of the morphological opening that removes thin strips and specks (m).
    /// Default 0.04.
    pub open_radius: f32,
    /// Excluded or no-data patches enclosed by the field and at most this large are kept
    /// and filled (m^2). Default 0.04 (20 cm x 20 cm: occlusion shadows behind rocks).
    pub max_hole_area: f32,
    /// Less valid area than this after cleaning is an error (m^2). Default 0.5.
    pub min_area: f32,
}

impl Default for CleanConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            window: 0.2,
            curvature_spacing: 0.05,
            smooth_fraction: 0.5,
            min_curvature: 0.005,
            streak_ratio: 3.0,
            slope_floor: 0.2,
            wall_window: 0.5,
            wall_height: 0.2,
            floor_depth: 0.25,
            open_radius: 0.04,
            max_hole_area: 0.04,
            min_area: 0.5,
        }
    }
}

impl CleanConfig {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> crate::error::Result<()> {
        let positive = [
            ("window", self.window),
            ("curvature_spacing", self.curvature_spacing),
            ("streak_ratio", self.streak_ratio),
            ("wall_window", self.wall_window),
            ("wall_height", self.wall_height),
            ("floor_depth", self.floor_depth),
        ];
        for (name, v) in positive {
            vw_range::positive(name, v)?;
        }
        let non_negative = [
            ("smooth_fraction", self.smooth_fraction),
            ("min_curvature", self.min_curvature),
            ("slope_floor", self.slope_floor),
            ("open_radius", self.open_radius),
            ("max_hole_area", self.max_hole_area),
            ("min_area", self.min_area),
        ];
        for (name, v) in non_negative {
            vw_range::non_negative(name, v)?;
        }
        Ok(())
    }
}

/// Why a pixel is excluded (or that it is kept).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Exclusion {
    /// Rock field.
    Kept,
    /// No return, outside any small enclosed hole.
    NoData,
    /// Unnaturally smooth neighbourhood.
    Smooth,
    /// Streaked neighbourhood.
    Streak,
    /// Far above its surroundings.
    Wall,
    /// Far below the rock field.
    Floor,
    /// Data cut off by the opening or not connected to the largest valid region.
    Fragment,
}

/// Classifies every pixel of a scan. `heights` (m) and `data` are in image layout
/// (`w x h`, row 0 on top); `field` is the detected rock-field rectangle, whose median
/// curvature sets the smoothness scale; `pixel` is the pixel size (m). Fails, saying
/// why, when the field is too flat to hold rock.
pub(crate) fn classify(
    grid: Grid,
    heights: &[f32],
    data: &[bool],
    field: crate::scan::PixelRect,
    pixel: f32,
    cfg: &CleanConfig,
) -> Result<Vec<Exclusion>, String> {
    let n = grid.len();
    let mut why = vec![Exclusion::Kept; n];
    for i in 0..n {
        if !data[i] {
            why[i] = Exclusion::NoData;
        }
    }
    if !cfg.enabled {
        return Ok(why);
    }
    let px = |m: f32| ((m / pixel).round() as usize).max(1);
    let window = px(cfg.window) | 1;
    let curv = curvature(grid, heights, data, px(cfg.curvature_spacing), window);
    let mut in_field: Vec<f32> = (0..n)
        .filter(|&i| field.contains(i % grid.w, i / grid.w) && data[i] && curv[i].is_finite())
        .map(|i| curv[i])
        .collect();
    let typical = median(&mut in_field).unwrap_or(0.0);
    if typical < cfg.min_curvature {
        return Err(format!(
            "the field is too flat for rock: median curvature {typical:.4} m, at least {} m \
             needed (min_curvature)",
            cfg.min_curvature
        ));
    }
    let ratio = streak_ratio(grid, heights, data, window, cfg.slope_floor * pixel);
    let weights: Vec<f32> = data.iter().map(|&d| f32::from(u8::from(d))).collect();
    let surround = box_mean(grid, heights, &weights, px(cfg.wall_window) | 1);
    for i in (0..n).filter(|&i| data[i]) {
        why[i] = if heights[i] > surround[i] + cfg.wall_height {
            Exclusion::Wall
        } else if ratio[i] >= cfg.streak_ratio {
            Exclusion::Streak
        } else if curv[i] < cfg.smooth_fraction * typical {
            Exclusion::Smooth
        } else {
            Exclusion::Kept
        };
    }
    let mut rock: Vec<f32> = (0..n)
        .filter(|&i| why[i] == Exclusion::Kept && field.contains(i % grid.w, i / grid.w))
        .map(|i| heights[i])
        .collect();
    if let Some(level) = median(&mut rock) {
        for i in 0..n {
            if why[i] == Exclusion::Kept && heights[i] < level - cfg.floor_depth {
                why[i] = Exclusion::Floor;
            }
        }
    }
    let max_hole = (cfg.max_hole_area / (pixel * pixel)) as usize;
    let mut keep: Vec<bool> = why.iter().map(|&e| e == Exclusion::Kept).collect();
    fill_small_holes(grid, &mut keep, max_hole);
    let opened = opening(grid, &keep, cfg.open_radius / pixel);
    let (labels, sizes) = components(grid, &opened);
    let largest = (0..sizes.len()).max_by_key(|&k| sizes[k]);
    let mut kept: Vec<bool> = labels
        .iter()
        .map(|&l| l != usize::MAX && Some(l) == largest)
        .collect();
    fill_small_holes(grid, &mut kept, max_hole);
    for i in 0..n {
        why[i] = match (kept[i], why[i]) {
            (true, _) => Exclusion::Kept,
            (false, Exclusion::Kept) => Exclusion::Fragment,
            (false, other) => other,
        };
    }
    Ok(why)
}

/// Mean absolute second difference at `spacing` pixels over both axes, averaged over a
/// `window` box; infinite where the box holds no measurable pixel.
fn curvature(grid: Grid, h: &[f32], data: &[bool], spacing: usize, window: usize) -> Vec<f32> {
    let (w, n) = (grid.w, grid.len());
    let mut sum = vec![0.0; n];
    let mut has = vec![0.0; n];
    for i in 0..n {
        let (c, r) = (i % w, i / w);
        let mut acc = (0.0, 0u8);
        if c >= spacing && c + spacing < w && data[i - spacing] && data[i] && data[i + spacing] {
            acc = (
                acc.0 + (h[i - spacing] + h[i + spacing] - 2.0 * h[i]).abs(),
                acc.1 + 1,
            );
        }
        let s = spacing * w;
        if r >= spacing && r + spacing < grid.h && data[i - s] && data[i] && data[i + s] {
            acc = (acc.0 + (h[i - s] + h[i + s] - 2.0 * h[i]).abs(), acc.1 + 1);
        }
        if acc.1 > 0 {
            sum[i] = acc.0 / f32::from(acc.1);
            has[i] = 1.0;
        }
    }
    let mean = box_mean(grid, &sum, &has, window);
    let cover = box_mean(grid, &has, &vec![1.0; n], window);
    mean.into_iter()
        .zip(cover)
        .map(|(m, c)| if c > 0.0 { m } else { f32::INFINITY })
        .collect()
}

/// Ratio of the larger to the smaller mean absolute neighbour step (rows vs columns)
/// over a `window` box, steps below `floor` (m per pixel) raised to it.
fn streak_ratio(grid: Grid, h: &[f32], data: &[bool], window: usize, floor: f32) -> Vec<f32> {
    let (w, n) = (grid.w, grid.len());
    let mut gx = vec![0.0; n];
    let mut vx = vec![0.0; n];
    let mut gy = vec![0.0; n];
    let mut vy = vec![0.0; n];
    for i in 0..n {
        if i % w + 1 < w && data[i] && data[i + 1] {
            gx[i] = (h[i + 1] - h[i]).abs();
            vx[i] = 1.0;
        }
        if i + w < n && data[i] && data[i + w] {
            gy[i] = (h[i + w] - h[i]).abs();
            vy[i] = 1.0;
        }
    }
    let mx = box_mean(grid, &gx, &vx, window);
    let my = box_mean(grid, &gy, &vy, window);
    mx.into_iter()
        .zip(my)
        .map(|(a, b)| {
            let (a, b) = (a.max(floor), b.max(floor));
            a.max(b) / a.min(b)
        })
        .collect()
}

fn median(values: &mut [f32]) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    Some(*values.select_nth_unstable_by(mid, f32::total_cmp).1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::PixelRect;

    /// A 120 x 80 scan at 1 cm per pixel: bumpy "rock" on the left two thirds, a smooth
    /// ramp on the right third, a wall strip along the top rows.
    fn synthetic() -> (Grid, Vec<f32>, Vec<bool>) {
        let grid = Grid { w: 120, h: 80 };
        let heights = (0..grid.len())
            .map(|i| {
                let (c, r) = ((i % 120) as f32, (i / 120) as f32);
                if r < 6.0 {
                    1.0
                } else if c < 80.0 {
                    0.3 + 0.04 * ((c * 0.6).sin() * (r * 0.5).cos())
                } else {
                    0.3 + 0.002 * (c - 80.0)
                }
            })
            .collect();
        (grid, heights, vec![true; grid.len()])
    }

    #[test]
    fn smooth_ramps_and_walls_are_excluded_and_rock_is_kept() {
        let (grid, h, data) = synthetic();
        let field = PixelRect {
            col: 0,
            row: 0,
            width: 120,
            height: 80,
        };
        let cfg = CleanConfig {
            min_area: 0.0,
            ..CleanConfig::default()
        };
        let why = classify(grid, &h, &data, field, 0.01, &cfg).unwrap();
        let at = |c: usize, r: usize| why[r * 120 + c];
        assert_eq!(at(40, 40), Exclusion::Kept);
        assert_eq!(at(110, 40), Exclusion::Smooth);
        assert_eq!(at(40, 2), Exclusion::Wall);
        let rock_kept = (20..70)
            .flat_map(|c| (25..75).map(move |r| (c, r)))
            .filter(|&(c, r)| at(c, r) == Exclusion::Kept)
            .count();
        assert!(rock_kept as f32 >= 0.95 * 2500.0, "{rock_kept}");
    }

    #[test]
    fn disabled_cleaning_keeps_all_data() {
        let (grid, h, mut data) = synthetic();
        data[5] = false;
        let field = PixelRect {
            col: 0,
            row: 0,
            width: 120,
            height: 80,
        };
        let cfg = CleanConfig {
            enabled: false,
            ..CleanConfig::default()
        };
        let why = classify(grid, &h, &data, field, 0.01, &cfg).unwrap();
        assert_eq!(why[5], Exclusion::NoData);
        assert_eq!(why.iter().filter(|&&e| e == Exclusion::Kept).count(), 9599);
    }
}
