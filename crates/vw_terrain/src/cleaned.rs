//! A cleaned real scan: its artefacts excluded by a mask, the rest filled and ready to
//! drive on.

use std::path::Path;

use crate::error::{Result, TerrainError};
use crate::grid_ops::Grid;
use crate::heightmap::Heightmap;
use crate::image_io::GrayImage;
use crate::inpaint::fill_missing;
use crate::scan::{PixelRect, ScanConfig, check_format, locate_field, read_image};
use crate::scan_clean::{CleanConfig, Exclusion, classify};

/// A scan with every pixel classified as rock field or artefact.
#[derive(Debug, Clone)]
pub struct CleanScan {
    grid: Grid,
    heights: Vec<f32>,
    data: Vec<bool>,
    why: Vec<Exclusion>,
    field: PixelRect,
    bounds: PixelRect,
    pixel: f32,
    fill_iterations: usize,
}

impl CleanScan {
    /// Loads and cleans a scan file.
    pub fn load(path: impl AsRef<Path>, scan: &ScanConfig, clean: &CleanConfig) -> Result<Self> {
        let path = path.as_ref();
        let image = read_image(path, scan)?;
        Self::from_image(&image, scan, clean, &path.display().to_string())
    }

    /// Cleans an already decoded scan; `origin` names it in errors.
    pub fn from_image(
        image: &GrayImage,
        scan: &ScanConfig,
        clean: &CleanConfig,
        origin: &str,
    ) -> Result<Self> {
        scan.validate()?;
        clean.validate()?;
        check_format(image, scan, origin)?;
        let field = locate_field(image, scan, origin)?;
        let grid = Grid {
            w: image.width(),
            h: image.height(),
        };
        let range = scan.geometry.height_range;
        let full = f32::from(image.depth().max_value());
        let heights: Vec<f32> = image
            .pixels()
            .iter()
            .map(|&p| range.height_of(f32::from(p) / full))
            .collect();
        let data: Vec<bool> = image
            .pixels()
            .iter()
            .map(|&p| p != scan.no_data_value)
            .collect();
        // Square pixels spanning the extent edge to edge, as the heightmap lays them.
        let pixel = scan.geometry.extent[0] / (grid.w - 1) as f32;
        let why = classify(grid, &heights, &data, field, pixel, clean).map_err(|reason| {
            TerrainError::NoRockField {
                origin: origin.to_string(),
                reason,
            }
        })?;
        let kept = why.iter().filter(|&&e| e == Exclusion::Kept).count();
        let area = kept as f32 * pixel * pixel;
        let bounds = bounding_box(grid, &why).filter(|_| area >= clean.min_area.max(1e-9));
        let Some(bounds) = bounds else {
            return Err(TerrainError::NoRockField {
                origin: origin.to_string(),
                reason: format!(
                    "cleaning kept {area:.3} m^2 of drivable rock, at least {} m^2 needed",
                    clean.min_area
                ),
            });
        };
        Ok(Self {
            grid,
            heights,
            data,
            why,
            field,
            bounds,
            pixel,
            fill_iterations: scan.fill_iterations,
        })
    }

    /// Why each pixel is excluded (or that it is kept), image layout (row 0 on top).
    pub fn exclusions(&self) -> &[Exclusion] {
        &self.why
    }

    /// Image width and height in pixels.
    pub fn size(&self) -> [usize; 2] {
        [self.grid.w, self.grid.h]
    }

    /// The rock-field rectangle found by coverage (see [`crate::Scan::field`]).
    pub fn field(&self) -> PixelRect {
        self.field
    }

    /// Bounding box of the kept pixels.
    pub fn bounds(&self) -> PixelRect {
        self.bounds
    }

    /// Kept area (m^2).
    pub fn kept_area(&self) -> f32 {
        self.count(Exclusion::Kept) as f32 * self.pixel * self.pixel
    }

    /// Number of pixels with this classification.
    pub fn count(&self, what: Exclusion) -> usize {
        self.why.iter().filter(|&&e| e == what).count()
    }

    /// Fraction of the pixels of `rect` that are kept.
    pub fn kept_fraction(&self, rect: PixelRect) -> f32 {
        let total = rect.width * rect.height;
        let kept = (rect.row..rect.row + rect.height)
            .flat_map(|r| (rect.col..rect.col + rect.width).map(move |c| (c, r)))
            .filter(|&(c, r)| {
                c < self.grid.w
                    && r < self.grid.h
                    && self.why[r * self.grid.w + c] == Exclusion::Kept
            })
            .count();
        kept as f32 / total.max(1) as f32
    }

    /// The map over the kept pixels' bounding box: excluded samples masked, their heights
    /// and those of small filled holes interpolated from the kept data.
    pub fn rock_field(&self) -> Result<Heightmap> {
        self.map_of(self.bounds)
    }

    /// The whole scan as a map, everything outside the kept region masked.
    pub fn heightmap(&self) -> Result<Heightmap> {
        self.map_of(PixelRect {
            col: 0,
            row: 0,
            width: self.grid.w,
            height: self.grid.h,
        })
    }

    fn map_of(&self, rect: PixelRect) -> Result<Heightmap> {
        let (w, h) = (rect.width, rect.height);
        let at = |i: usize| (rect.row + i / w) * self.grid.w + rect.col + i % w;
        // Kept pixels that held no data were small holes: they are filled like the rest.
        let missing: Vec<bool> = (0..w * h)
            .map(|i| !(self.why[at(i)] == Exclusion::Kept && self.data[at(i)]))
            .collect();
        let mut values: Vec<f32> = (0..w * h).map(|i| self.heights[at(i)]).collect();
        fill_missing(&mut values, w, h, &missing, self.fill_iterations).ok_or_else(|| {
            TerrainError::NoRockField {
                origin: "cleaned scan".into(),
                reason: "the region holds no kept data".into(),
            }
        })?;
        // Image rows top-down become heightmap rows bottom-up.
        let mut heights = Vec::with_capacity(w * h);
        let mut valid = Vec::with_capacity(w * h);
        for r in (0..h).rev() {
            heights.extend_from_slice(&values[r * w..(r + 1) * w]);
            valid.extend((0..w).map(|c| self.why[at(r * w + c)] == Exclusion::Kept));
        }
        let extent = [self.pixel * (w - 1) as f32, self.pixel * (h - 1) as f32];
        Heightmap::new(w, h, extent, heights)?.with_mask(valid)
    }
}

impl CleanScan {
    /// A colour picture of the classification, one pixel per scan pixel: kept rock in
    /// gray by height, excluded pixels tinted by reason (no data dark red, wall yellow,
    /// streak green, smooth blue, floor cyan, fragment orange), the coverage-detected field outlined
    /// in magenta.
    pub fn preview(&self) -> image::RgbImage {
        let (w, h) = (self.grid.w, self.grid.h);
        let data_heights: Vec<f32> = (0..w * h)
            .filter(|&i| self.data[i])
            .map(|i| self.heights[i])
            .collect();
        let (lo, hi) = percentile_span(data_heights);
        let mut img = image::RgbImage::new(w as u32, h as u32);
        for i in 0..w * h {
            let g = ((self.heights[i] - lo) / (hi - lo).max(1e-6)).clamp(0.0, 1.0) * 200.0 + 30.0;
            let tint = |t: [f32; 3]| t.map(|c| (0.45 * g + 0.55 * c) as u8);
            let rgb = match self.why[i] {
                Exclusion::Kept => [g as u8; 3],
                Exclusion::NoData => [60, 0, 0],
                Exclusion::Wall => tint([255.0, 220.0, 0.0]),
                Exclusion::Streak => tint([0.0, 200.0, 0.0]),
                Exclusion::Smooth => tint([40.0, 80.0, 255.0]),
                Exclusion::Floor => tint([0.0, 200.0, 220.0]),
                Exclusion::Fragment => tint([255.0, 120.0, 0.0]),
            };
            img.put_pixel((i % w) as u32, (i / w) as u32, image::Rgb(rgb));
        }
        let f = self.field;
        for c in f.col..f.col + f.width {
            for r in [f.row, f.row + f.height - 1] {
                img.put_pixel(c as u32, r as u32, image::Rgb([255, 0, 255]));
            }
        }
        for r in f.row..f.row + f.height {
            for c in [f.col, f.col + f.width - 1] {
                img.put_pixel(c as u32, r as u32, image::Rgb([255, 0, 255]));
            }
        }
        img
    }

    /// Writes [`CleanScan::preview`] as PNG, scaled up by `scale` (nearest neighbour).
    pub fn save_preview(&self, path: impl AsRef<Path>, scale: u32) -> Result<()> {
        let path = path.as_ref();
        let img = self.preview();
        let big = image::imageops::resize(
            &img,
            img.width() * scale.max(1),
            img.height() * scale.max(1),
            image::imageops::FilterType::Nearest,
        );
        big.save_with_format(path, image::ImageFormat::Png)
            .map_err(|source| TerrainError::Encode {
                path: path.to_path_buf(),
                source,
            })
    }
}

/// The 1st and 99th percentiles of `values` (`(0, 1)` when empty).
fn percentile_span(mut values: Vec<f32>) -> (f32, f32) {
    if values.is_empty() {
        return (0.0, 1.0);
    }
    values.sort_by(f32::total_cmp);
    let at = |q: f32| values[((values.len() - 1) as f32 * q) as usize];
    (at(0.01), at(0.99))
}

/// The smallest rectangle holding every kept pixel.
fn bounding_box(grid: Grid, why: &[Exclusion]) -> Option<PixelRect> {
    let mut b: Option<(usize, usize, usize, usize)> = None;
    for (i, _) in why
        .iter()
        .enumerate()
        .filter(|(_, e)| **e == Exclusion::Kept)
    {
        let (c, r) = (i % grid.w, i / grid.w);
        b = Some(match b {
            None => (c, r, c, r),
            Some((c0, r0, c1, r1)) => (c0.min(c), r0.min(r), c1.max(c), r1.max(r)),
        });
    }
    b.map(|(c0, r0, c1, r1)| PixelRect {
        col: c0,
        row: r0,
        width: c1 - c0 + 1,
        height: r1 - r0 + 1,
    })
}
