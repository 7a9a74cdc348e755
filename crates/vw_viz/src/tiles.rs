//! Pairs of square grids drawn one above the other, each pair on its own colour range
//! (a crop above its reconstruction), in a row under a title, with a caption per tile.

use std::path::Path;

use plotters::prelude::*;

use crate::colormap::Colormap;
use crate::error::VizError;
use crate::font::{FAMILY, ensure_registered};
use crate::png::save_rgb_png;

/// One column of the figure: two `size x size` grids, row-major, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct TilePair<'a> {
    /// The upper grid.
    pub top: &'a [f32],
    /// The lower grid.
    pub bottom: &'a [f32],
    /// Text above the upper grid.
    pub top_caption: String,
    /// Text above the lower grid.
    pub bottom_caption: String,
}

/// How the tiles are laid out.
#[derive(Debug, Clone, PartialEq)]
pub struct TileOptions {
    /// Cells per grid side. Default 16.
    pub size: usize,
    /// Pixels per cell. Default 3.
    pub scale: usize,
    /// Title across the top. Default empty.
    pub title: String,
    /// Labels of the upper and lower rows, left of the tiles. Default empty.
    pub row_labels: [String; 2],
    /// Colour map. Default viridis.
    pub colormap: Colormap,
}

impl Default for TileOptions {
    fn default() -> Self {
        Self {
            size: 16,
            scale: 3,
            title: String::new(),
            row_labels: [String::new(), String::new()],
            colormap: Colormap::Viridis,
        }
    }
}

/// Gap between tiles, and between the tiles and the edge (px).
const PAD: usize = 10;
/// Height of the title strip (px).
const HEAD: usize = 30;
/// Height of the caption above each tile (px).
const LABEL: usize = 20;
/// Width of the row labels' column (px).
const LEFT: usize = 110;

/// Renders the pairs side by side; returns `(width, height, pixels)`.
pub fn render_tile_pairs(
    pairs: &[TilePair<'_>],
    opts: &TileOptions,
) -> Result<(u32, u32, Vec<u8>), VizError> {
    ensure_registered()?;
    let cells = opts.size * opts.size;
    if opts.size == 0 || opts.scale == 0 {
        return Err(VizError::Size(opts.size as u32, opts.scale as u32));
    }
    if let Some(p) = pairs
        .iter()
        .find(|p| p.top.len() != cells || p.bottom.len() != cells)
    {
        return Err(VizError::Draw(format!(
            "tiles of {0} x {0} cells need {cells} values, got {1} and {2}",
            opts.size,
            p.top.len(),
            p.bottom.len()
        )));
    }
    let tile = opts.size * opts.scale;
    let w = pairs.len() * (tile + PAD) + PAD + LEFT;
    let h = HEAD + 2 * (tile + LABEL) + PAD;
    let mut buf = vec![255u8; w * h * 3];
    for (k, pair) in pairs.iter().enumerate() {
        let both = || pair.top.iter().chain(pair.bottom).copied();
        let lo = both().fold(f32::INFINITY, f32::min);
        let hi = both().fold(f32::NEG_INFINITY, f32::max);
        let span = (hi - lo).max(1e-3);
        for (row, data) in [pair.top, pair.bottom].into_iter().enumerate() {
            let x0 = LEFT + PAD + k * (tile + PAD);
            let y0 = HEAD + row * (tile + LABEL) + LABEL;
            for r in 0..opts.size {
                for c in 0..opts.size {
                    let colour = opts.colormap.rgb((data[r * opts.size + c] - lo) / span);
                    for dy in 0..opts.scale {
                        let y = y0 + r * opts.scale + dy;
                        for dx in 0..opts.scale {
                            let o = (y * w + x0 + c * opts.scale + dx) * 3;
                            buf[o..o + 3].copy_from_slice(&colour);
                        }
                    }
                }
            }
        }
    }
    draw_text(&mut buf, (w as u32, h as u32), pairs, opts, tile)?;
    Ok((w as u32, h as u32, buf))
}

/// Renders the pairs and writes a PNG.
pub fn save_tile_pairs_png(
    path: impl AsRef<Path>,
    pairs: &[TilePair<'_>],
    opts: &TileOptions,
) -> Result<(), VizError> {
    let (w, h, buf) = render_tile_pairs(pairs, opts)?;
    save_rgb_png(path.as_ref(), w, h, buf)
}

/// The title, the row labels and every tile's caption.
fn draw_text(
    buf: &mut [u8],
    (w, h): (u32, u32),
    pairs: &[TilePair<'_>],
    opts: &TileOptions,
    tile: usize,
) -> Result<(), VizError> {
    let root = BitMapBackend::with_buffer(buf, (w, h)).into_drawing_area();
    let text = |size: u32| (FAMILY, size).into_font().color(&BLACK);
    root.draw_text(&opts.title, &text(16), (PAD as i32, 6))
        .map_err(VizError::draw)?;
    let rows = [HEAD + LABEL + tile / 2, HEAD + 2 * LABEL + tile + tile / 2];
    for (label, y) in opts.row_labels.iter().zip(rows) {
        root.draw_text(label, &text(14), (PAD as i32, y as i32))
            .map_err(VizError::draw)?;
    }
    for (k, pair) in pairs.iter().enumerate() {
        let x0 = (LEFT + PAD + k * (tile + PAD)) as i32;
        root.draw_text(&pair.top_caption, &text(12), (x0, (HEAD + 3) as i32))
            .map_err(VizError::draw)?;
        let y = (HEAD + tile + LABEL + 3) as i32;
        root.draw_text(&pair.bottom_caption, &text(12), (x0, y))
            .map_err(VizError::draw)?;
    }
    root.present().map_err(VizError::draw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_lay_out_side_by_side_and_wrong_sizes_are_refused() {
        let grid: Vec<f32> = (0..16).map(|i| i as f32 * 0.01).collect();
        let pair = TilePair {
            top: &grid,
            bottom: &grid,
            top_caption: "a".into(),
            bottom_caption: "b".into(),
        };
        let opts = TileOptions {
            size: 4,
            ..TileOptions::default()
        };
        let (w, h, buf) = render_tile_pairs(&[pair.clone(), pair.clone()], &opts).expect("renders");
        let tile = 4 * 3;
        assert_eq!(w as usize, 2 * (tile + PAD) + PAD + LEFT);
        assert_eq!(h as usize, HEAD + 2 * (tile + LABEL) + PAD);
        assert_eq!(buf.len(), (w * h * 3) as usize);
        let short = TilePair {
            bottom: &grid[..15],
            ..pair
        };
        assert!(render_tile_pairs(&[short], &opts).is_err());
    }
}
