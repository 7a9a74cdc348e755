//! Real testbed elevation scans: no-data filling and rock-field cropping.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Result, TerrainError};
use crate::heightmap::Heightmap;
use crate::image_io::{GrayImage, HeightRange, ImageGeometry};
use crate::inpaint::fill_missing;

/// More sweeps than this would take minutes on a full scan and change nothing visible
/// (the fill converges in a few hundred).
const MAX_FILL_ITERATIONS: usize = 10_000;

/// A rectangle of pixels, row 0 = the image's top row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PixelRect {
    /// Left column.
    pub col: usize,
    /// Top row.
    pub row: usize,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

impl PixelRect {
    /// Whether pixel `(col, row)` lies inside.
    pub fn contains(&self, col: usize, row: usize) -> bool {
        (self.col..self.col + self.width).contains(&col)
            && (self.row..self.row + self.height).contains(&row)
    }
}

/// How to read an elevation scan: its geometry, its no-data convention and how to find
/// the rock field in it. Defaults describe the bundled testbed scans (360 x 360 px).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScanConfig {
    /// Extent and height range. Default 2.88 m x 2.88 m, 0..1.33 m (8 mm per pixel).
    pub geometry: ImageGeometry,
    /// Pixel value that means "no return" inside the rock field. Default 0.
    pub no_data_value: u16,
    /// A row (column) belongs to the rock field if at least this fraction of it holds
    /// data. Default 0.5.
    pub field_min_coverage: f32,
    /// Rows/columns near the field's edge whose median stands this many metres above the
    /// field's median are walls or mapping streaks and are cut off. Default 0.25 m.
    pub wall_margin: f32,
    /// Fraction of the field, from each edge, searched for wall rows/columns. Default 0.15.
    pub wall_edge_zone: f32,
    /// Gauss-Seidel sweeps smoothing the no-data fill, at most 10 000. Default 200.
    pub fill_iterations: usize,
    /// Rock field given by hand; `None` detects it. Default `None`.
    pub field: Option<PixelRect>,
    /// Required image size `[width, height]` in pixels; `None` accepts any. Default
    /// `[360, 360]` (the testbed format).
    pub size: Option<[usize; 2]>,
    /// Require an 8-bit grayscale image (a BMP of another pixel depth, or a 16-bit PNG,
    /// is an error). Default true.
    pub eight_bit: bool,
}

impl Default for ScanConfig {
    fn default() -> Self {
        Self {
            geometry: ImageGeometry {
                extent: [2.88, 2.88],
                height_range: HeightRange {
                    min: 0.0,
                    max: 1.33,
                },
            },
            no_data_value: 0,
            field_min_coverage: 0.5,
            wall_margin: 0.25,
            wall_edge_zone: 0.15,
            fill_iterations: 200,
            field: None,
            size: Some([360, 360]),
            eight_bit: true,
        }
    }
}

impl ScanConfig {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<()> {
        self.geometry.validate()?;
        if !(self.field_min_coverage > 0.0 && self.field_min_coverage <= 1.0) {
            return Err(TerrainError::invalid(
                "field_min_coverage",
                self.field_min_coverage,
                "must be in (0, 1]",
            ));
        }
        vw_range::positive("wall_margin", self.wall_margin)?;
        if self.fill_iterations > MAX_FILL_ITERATIONS {
            return Err(TerrainError::invalid(
                "fill_iterations",
                self.fill_iterations,
                "must be at most 10000",
            ));
        }
        if !(0.0..0.5).contains(&self.wall_edge_zone) {
            return Err(TerrainError::invalid(
                "wall_edge_zone",
                self.wall_edge_zone,
                "must be in [0, 0.5)",
            ));
        }
        Ok(())
    }
}

/// A loaded scan: the whole map with its no-data cells filled, and where its rock field is.
#[derive(Debug, Clone)]
pub struct Scan {
    map: Heightmap,
    field: PixelRect,
    filled: Vec<(usize, usize)>,
}

impl Scan {
    /// Loads and fills a scan file.
    pub fn load(path: impl AsRef<Path>, config: &ScanConfig) -> Result<Self> {
        let path = path.as_ref();
        Self::from_image(
            &read_image(path, config)?,
            config,
            &path.display().to_string(),
        )
    }

    /// Fills and locates the rock field of an already decoded scan; `origin` names it in errors.
    pub fn from_image(image: &GrayImage, config: &ScanConfig, origin: &str) -> Result<Self> {
        config.validate()?;
        check_format(image, config, origin)?;
        let field = locate_field(image, config, origin)?;
        // Work in image layout (row 0 = top), then hand over to the heightmap.
        let (w, h) = (image.width(), image.height());
        let range = config.geometry.height_range;
        let full = f32::from(image.depth().max_value());
        let mut values: Vec<f32> = image
            .pixels()
            .iter()
            .map(|&p| range.height_of(f32::from(p) / full))
            .collect();
        // Fill inside the field only, from field data only: the floor around the field
        // (also pixel 0) must not bleed into it.
        let (fw, fh) = (field.width, field.height);
        let at = |i: usize| (field.row + i / fw) * w + field.col + i % fw;
        let missing: Vec<bool> = (0..fw * fh)
            .map(|i| image.pixels()[at(i)] == config.no_data_value)
            .collect();
        let mut inner: Vec<f32> = (0..fw * fh).map(|i| values[at(i)]).collect();
        fill_missing(&mut inner, fw, fh, &missing, config.fill_iterations).ok_or_else(|| {
            TerrainError::NoRockField {
                origin: origin.to_string(),
                reason: "the field holds no data".into(),
            }
        })?;
        let mut filled = Vec::new();
        for (i, v) in inner.into_iter().enumerate() {
            values[at(i)] = v;
            if missing[i] {
                filled.push((field.col + i % fw, field.row + i / fw));
            }
        }
        let mut heights = Vec::with_capacity(w * h);
        for row in (0..h).rev() {
            heights.extend_from_slice(&values[row * w..(row + 1) * w]);
        }
        let map = Heightmap::new(w, h, config.geometry.extent, heights)?;
        Ok(Self { map, field, filled })
    }

    /// The whole scan, no-data cells inside the rock field filled.
    pub fn heightmap(&self) -> &Heightmap {
        &self.map
    }

    /// The rock field, in image pixels.
    pub fn field(&self) -> PixelRect {
        self.field
    }

    /// Pixels `(col, row)` that held no data and were filled.
    pub fn filled_pixels(&self) -> &[(usize, usize)] {
        &self.filled
    }

    /// The map cropped to the rock field (re-centred on the origin).
    pub fn rock_field(&self) -> Result<Heightmap> {
        let f = self.field;
        self.map
            .sub_grid(f.col, self.map.ny() - (f.row + f.height), f.width, f.height)
    }
}

/// Reads a scan file, refusing a BMP whose pixels are not 8 bits deep when the config
/// asks for 8-bit scans (the decoder would silently turn a 16- or 24-bit BMP into gray).
pub(crate) fn read_image(path: &Path, config: &ScanConfig) -> Result<GrayImage> {
    let bytes = std::fs::read(path).map_err(|e| TerrainError::io(path, e))?;
    let origin = path.display().to_string();
    if config.eight_bit && bytes.starts_with(b"BM") && bytes.len() >= 30 {
        let bits = u16::from_le_bytes([bytes[28], bytes[29]]);
        if bits != 8 {
            return Err(TerrainError::ScanFormat {
                origin,
                reason: format!("a {bits}-bit BMP; scans are 8-bit grayscale"),
            });
        }
    }
    GrayImage::decode(&bytes, &origin)
}

/// Checks a decoded scan against the format the config describes.
pub(crate) fn check_format(image: &GrayImage, config: &ScanConfig, origin: &str) -> Result<()> {
    let fail = |reason: String| {
        Err(TerrainError::ScanFormat {
            origin: origin.to_string(),
            reason,
        })
    };
    if let Some([w, h]) = config.size
        && (image.width(), image.height()) != (w, h)
    {
        return fail(format!(
            "{} x {} px, expected {w} x {h} px",
            image.width(),
            image.height()
        ));
    }
    if config.eight_bit && image.depth() != crate::image_io::BitDepth::Eight {
        return fail("16-bit pixels; scans are 8-bit grayscale".into());
    }
    if image.pixels().iter().all(|&p| p == config.no_data_value) {
        return fail(format!(
            "every pixel is the no-data value {}",
            config.no_data_value
        ));
    }
    Ok(())
}

/// The configured rock field, checked against the image, or the detected one.
pub(crate) fn locate_field(
    image: &GrayImage,
    config: &ScanConfig,
    origin: &str,
) -> Result<PixelRect> {
    let no_field = |reason: String| TerrainError::NoRockField {
        origin: origin.to_string(),
        reason,
    };
    match config.field {
        Some(rect)
            if rect
                .col
                .checked_add(rect.width)
                .is_some_and(|e| e <= image.width())
                && rect
                    .row
                    .checked_add(rect.height)
                    .is_some_and(|e| e <= image.height()) =>
        {
            Ok(rect)
        }
        Some(rect) => Err(no_field(format!(
            "the configured field {rect:?} does not fit the image"
        ))),
        None => detect_field(image, config).map_err(no_field),
    }
}

/// Finds the rock field: the longest run of well-covered rows, then of well-covered
/// columns within them, with wall streaks along the edges cut off.
fn detect_field(image: &GrayImage, config: &ScanConfig) -> std::result::Result<PixelRect, String> {
    let (w, h) = (image.width(), image.height());
    let px = |c: usize, r: usize| image.pixels()[r * w + c];
    let valid = |c: usize, r: usize| px(c, r) != config.no_data_value;
    let min_cov = config.field_min_coverage;

    let row_ok: Vec<bool> = (0..h)
        .map(|r| (0..w).filter(|&c| valid(c, r)).count() as f32 >= min_cov * w as f32)
        .collect();
    let (row0, rows) = longest_run(&row_ok).ok_or("no row is covered well enough")?;
    let col_ok: Vec<bool> = (0..w)
        .map(|c| {
            (row0..row0 + rows).filter(|&r| valid(c, r)).count() as f32 >= min_cov * rows as f32
        })
        .collect();
    let (col0, cols) = longest_run(&col_ok).ok_or("no column is covered well enough")?;
    if rows < 4 || cols < 4 {
        return Err(format!("the covered area is only {cols} x {rows} px"));
    }

    // Wall trimming works on medians of valid pixels, in pixel units.
    let per_metre = f32::from(image.depth().max_value()) / config.geometry.height_range.span();
    let margin = (config.wall_margin * per_metre) as u32;
    let mut all: Vec<u16> = (row0..row0 + rows)
        .flat_map(|r| (col0..col0 + cols).map(move |c| (c, r)))
        .filter(|&(c, r)| valid(c, r))
        .map(|(c, r)| px(c, r))
        .collect();
    let field_median = u32::from(median(&mut all));
    let is_wall = |mut line: Vec<u16>| {
        line.retain(|&p| p != config.no_data_value);
        !line.is_empty() && u32::from(median(&mut line)) > field_median.saturating_add(margin)
    };
    let row_wall: Vec<bool> = (row0..row0 + rows)
        .map(|r| is_wall((col0..col0 + cols).map(|c| px(c, r)).collect()))
        .collect();
    let col_wall: Vec<bool> = (col0..col0 + cols)
        .map(|c| is_wall((row0..row0 + rows).map(|r| px(c, r)).collect()))
        .collect();
    let (cut_r0, cut_r1) = edge_cuts(&row_wall, config.wall_edge_zone);
    let (cut_c0, cut_c1) = edge_cuts(&col_wall, config.wall_edge_zone);
    let rect = PixelRect {
        col: col0 + cut_c0,
        row: row0 + cut_r0,
        width: cols - cut_c0 - cut_c1,
        height: rows - cut_r0 - cut_r1,
    };
    if rect.width < 4 || rect.height < 4 {
        return Err(format!(
            "after cutting walls only {} x {} px remain",
            rect.width, rect.height
        ));
    }
    Ok(rect)
}

/// Start and length of the longest run of `true`.
fn longest_run(flags: &[bool]) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = 0;
    for (i, &f) in flags.iter().chain(std::iter::once(&false)).enumerate() {
        if !f {
            if i > start && best.is_none_or(|(_, len)| i - start > len) {
                best = Some((start, i - start));
            }
            start = i + 1;
        }
    }
    best
}

/// How many lines to cut at each end: up to and including the innermost wall line
/// within the edge zone.
fn edge_cuts(wall: &[bool], zone: f32) -> (usize, usize) {
    let n = wall.len();
    let zone = (n as f32 * zone) as usize;
    let front = (0..zone).rev().find(|&i| wall[i]).map_or(0, |i| i + 1);
    let back = (n - zone..n).find(|&i| wall[i]).map_or(0, |i| n - i);
    (front, back)
}

fn median(values: &mut [u16]) -> u16 {
    let mid = values.len() / 2;
    *values.select_nth_unstable(mid).1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image_io::BitDepth;

    /// A 40 x 30 synthetic scan: floor 0, a field at cols 10..34, rows 5..25 of value 60
    /// with holes of 0, and a wall row of 250 at its top.
    fn synthetic() -> GrayImage {
        let (w, h) = (40, 30);
        let mut px = vec![0u16; w * h];
        for r in 5..25 {
            for c in 10..34 {
                px[r * w + c] = if r == 5 {
                    250
                } else if (r * 7 + c * 3) % 11 == 0 {
                    0
                } else {
                    60
                };
            }
        }
        GrayImage::new(w, h, BitDepth::Eight, px).unwrap()
    }

    #[test]
    fn detects_field_and_cuts_the_wall() {
        let config = ScanConfig {
            size: None,
            ..ScanConfig::default()
        };
        let scan = Scan::from_image(&synthetic(), &config, "synthetic").unwrap();
        assert_eq!(
            scan.field(),
            PixelRect {
                col: 10,
                row: 6,
                width: 24,
                height: 19
            }
        );
        // Every hole inside the field is filled with the surrounding rock height.
        let field = scan.rock_field().unwrap();
        let rock = 60.0 * 1.33 / 255.0;
        assert!(field.heights().iter().all(|&v| (v - rock).abs() < 1e-4));
        assert!(!scan.filled_pixels().is_empty());
    }

    #[test]
    fn empty_scan_has_no_field() {
        let config = ScanConfig {
            size: None,
            ..ScanConfig::default()
        };
        let img = GrayImage::new(8, 8, BitDepth::Eight, vec![0; 64]).unwrap();
        assert!(matches!(
            Scan::from_image(&img, &config, "blank"),
            Err(TerrainError::ScanFormat { .. })
        ));
        // Data, but too little of it to make a field.
        let mut px = vec![0; 64];
        px[9] = 40;
        let img = GrayImage::new(8, 8, BitDepth::Eight, px).unwrap();
        assert!(matches!(
            Scan::from_image(&img, &config, "speck"),
            Err(TerrainError::NoRockField { .. })
        ));
    }
}
