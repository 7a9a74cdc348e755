//! Heightmaps to and from grayscale images (8-bit BMP, 8/16-bit PNG).
//!
//! Mapping (as the paper and Chrono): pixel value 0 is the bottom of the height range,
//! the full-scale value (255, or 65535 for 16-bit) is the top, linear in between. The
//! top image row is the map's maximum-y edge, the left column its minimum-x edge, so
//! the image looks like a top-down map with x to the right and y up.

use std::io::Cursor;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Result, TerrainError};
use crate::heightmap::{Heightmap, validate_grid};

/// The heights, in metres, that the darkest and lightest pixel values stand for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeightRange {
    /// Height of pixel value 0 (m).
    pub min: f32,
    /// Height of the full-scale pixel value (m).
    pub max: f32,
}

impl HeightRange {
    /// A validated range: finite, `min < max`.
    pub fn new(min: f32, max: f32) -> Result<Self> {
        let range = Self { min, max };
        range.validate()?;
        Ok(range)
    }

    /// Checks the invariants (useful after deserialising).
    pub fn validate(&self) -> Result<()> {
        if self.min.is_finite() && self.max.is_finite() && self.min < self.max {
            Ok(())
        } else {
            Err(TerrainError::InvalidHeightRange {
                min: self.min,
                max: self.max,
            })
        }
    }

    /// `max - min`, in metres.
    pub fn span(&self) -> f32 {
        self.max - self.min
    }

    /// The height at fraction `t` of the range; exactly `min` at 0 and `max` at 1.
    pub fn height_of(&self, t: f32) -> f32 {
        self.min * (1.0 - t) + self.max * t
    }
}

/// How an image is laid onto the world: horizontal extent and vertical range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImageGeometry {
    /// Size of the whole image on the ground, `[x, y]` in metres.
    pub extent: [f32; 2],
    /// Heights of the darkest and lightest pixel values.
    pub height_range: HeightRange,
}

impl ImageGeometry {
    /// Checks extent and height range.
    pub fn validate(&self) -> Result<()> {
        validate_grid(2, 2, self.extent)?;
        self.height_range.validate()
    }
}

/// Bits per grayscale sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BitDepth {
    /// 0..=255 (BMP or PNG).
    Eight,
    /// 0..=65535 (PNG only: the `image` crate cannot write 16-bit BMP).
    Sixteen,
}

impl BitDepth {
    /// The full-scale pixel value.
    pub fn max_value(self) -> u16 {
        match self {
            Self::Eight => u16::from(u8::MAX),
            Self::Sixteen => u16::MAX,
        }
    }
}

/// A decoded grayscale image with its pixel values as stored (row 0 = top row).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayImage {
    width: usize,
    height: usize,
    depth: BitDepth,
    pixels: Vec<u16>,
}

impl GrayImage {
    /// Builds an image from row-major pixels (row 0 = top). Values above the depth's
    /// full scale are rejected.
    pub fn new(width: usize, height: usize, depth: BitDepth, pixels: Vec<u16>) -> Result<Self> {
        if pixels.len() != width * height {
            return Err(TerrainError::SizeMismatch {
                nx: width,
                ny: height,
                expected: width * height,
                len: pixels.len(),
            });
        }
        if let Some(&p) = pixels.iter().find(|&&p| p > depth.max_value()) {
            return Err(TerrainError::invalid(
                "pixel",
                p,
                "exceeds the bit depth's full scale",
            ));
        }
        Ok(Self {
            width,
            height,
            depth,
            pixels,
        })
    }

    /// Reads and decodes a BMP or PNG file (format from its content, not its name).
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| TerrainError::io(path, e))?;
        Self::decode(&bytes, &path.display().to_string())
    }

    /// Decodes image bytes; `origin` names them in errors. Colour images are converted
    /// to luma; 8-bit images stay 8-bit, deeper ones become 16-bit.
    pub fn decode(bytes: &[u8], origin: &str) -> Result<Self> {
        let decode_err = |source| TerrainError::Decode {
            origin: origin.to_string(),
            source,
        };
        let reader = image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| decode_err(image::ImageError::IoError(e)))?;
        let img = reader.decode().map_err(decode_err)?;
        let (width, height) = (img.width() as usize, img.height() as usize);
        if width < 2 || height < 2 {
            return Err(TerrainError::GridTooSmall {
                nx: width,
                ny: height,
            });
        }
        let eight_bit = matches!(
            img.color(),
            image::ColorType::L8
                | image::ColorType::La8
                | image::ColorType::Rgb8
                | image::ColorType::Rgba8
        );
        if eight_bit {
            let pixels = img
                .to_luma8()
                .into_raw()
                .into_iter()
                .map(u16::from)
                .collect();
            Self::new(width, height, BitDepth::Eight, pixels)
        } else {
            Self::new(width, height, BitDepth::Sixteen, img.to_luma16().into_raw())
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Bits per sample.
    pub fn depth(&self) -> BitDepth {
        self.depth
    }

    /// Row-major pixel values, row 0 = top.
    pub fn pixels(&self) -> &[u16] {
        &self.pixels
    }

    /// Pixel at column `col`, row `row` (0 = top), if inside.
    pub fn pixel(&self, col: usize, row: usize) -> Option<u16> {
        (col < self.width && row < self.height).then(|| self.pixels[row * self.width + col])
    }

    /// Lays the image onto the world with `geometry` (linear full-scale mapping).
    pub fn to_heightmap(&self, geometry: &ImageGeometry) -> Result<Heightmap> {
        geometry.validate()?;
        let range = geometry.height_range;
        let full = f32::from(self.depth.max_value());
        let mut heights = Vec::with_capacity(self.pixels.len());
        // Heightmap row 0 is minimum y = the image's bottom row.
        for row in (0..self.height).rev() {
            let line = &self.pixels[row * self.width..(row + 1) * self.width];
            heights.extend(line.iter().map(|&p| range.height_of(f32::from(p) / full)));
        }
        Heightmap::new(self.width, self.height, geometry.extent, heights)
    }

    /// Quantises `map` into pixels over `range` (heights outside it are clamped).
    pub fn from_heightmap(map: &Heightmap, range: HeightRange, depth: BitDepth) -> Result<Self> {
        range.validate()?;
        let full = f32::from(depth.max_value());
        let (nx, ny) = (map.nx(), map.ny());
        let mut pixels = Vec::with_capacity(nx * ny);
        for iy in (0..ny).rev() {
            let line = &map.heights()[iy * nx..(iy + 1) * nx];
            pixels.extend(line.iter().map(|&h| {
                ((h - range.min) / range.span() * full)
                    .round()
                    .clamp(0.0, full) as u16
            }));
        }
        Self::new(nx, ny, depth, pixels)
    }

    /// Writes the image; the format follows the extension (`.bmp`: 8-bit only, `.png`).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let format = match (ext.as_deref(), self.depth) {
            (Some("png"), _) => image::ImageFormat::Png,
            (Some("bmp"), BitDepth::Eight) => image::ImageFormat::Bmp,
            _ => {
                return Err(TerrainError::UnsupportedFormat {
                    path: path.to_path_buf(),
                });
            }
        };
        let (w, h) = (self.width as u32, self.height as u32);
        let encode_err = |source| TerrainError::Encode {
            path: path.to_path_buf(),
            source,
        };
        let dynamic = match self.depth {
            BitDepth::Eight => {
                let raw = self.pixels.iter().map(|&p| p as u8).collect();
                image::GrayImage::from_raw(w, h, raw).map(image::DynamicImage::ImageLuma8)
            }
            BitDepth::Sixteen => image::ImageBuffer::from_raw(w, h, self.pixels.clone())
                .map(image::DynamicImage::ImageLuma16),
        };
        let dynamic =
            dynamic.ok_or_else(|| TerrainError::invalid("image", "buffer", "size mismatch"))?;
        // Write to a sibling temp file and rename, so a crash never leaves half an image.
        let tmp = path.with_extension(format!("{}.tmp", ext.as_deref().unwrap_or("img")));
        dynamic.save_with_format(&tmp, format).map_err(encode_err)?;
        std::fs::rename(&tmp, path).map_err(|e| TerrainError::io(path, e))
    }
}

/// Loads a heightmap from a BMP/PNG file laid out with `geometry`.
pub fn load_heightmap(path: impl AsRef<Path>, geometry: &ImageGeometry) -> Result<Heightmap> {
    geometry.validate()?;
    GrayImage::open(path)?.to_heightmap(geometry)
}

/// Saves `map` as an image over `range`. `.bmp` is written 8-bit; `.png` 16-bit unless
/// `depth` says otherwise.
pub fn save_heightmap(
    map: &Heightmap,
    path: impl AsRef<Path>,
    range: HeightRange,
    depth: Option<BitDepth>,
) -> Result<()> {
    let path = path.as_ref();
    let is_bmp = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bmp"));
    let depth = depth.unwrap_or(if is_bmp {
        BitDepth::Eight
    } else {
        BitDepth::Sixteen
    });
    GrayImage::from_heightmap(map, range, depth)?.save(path)
}
