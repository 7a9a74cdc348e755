//! Shaded-relief terrain figures: hill-shading times a height colour map, axes in metres,
//! a labelled colour bar, and optional overlays (paths, markers) in world coordinates.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf32;
use plotters::element::BitMapElement;
use plotters::prelude::*;
use vw_terrain::Heightmap;

use crate::colormap::Colormap;
use crate::error::VizError;
use crate::font::{FAMILY, ensure_registered};

/// Something drawn over the terrain, in world metres.
#[derive(Debug, Clone, PartialEq)]
pub enum Overlay {
    /// A polyline (e.g. a trajectory).
    Path {
        /// Vertices `(x, y)`.
        points: Vec<(f32, f32)>,
        /// Line colour.
        rgb: [u8; 3],
        /// Legend label; empty for none.
        label: String,
    },
    /// A circle marker (e.g. start or goal), radius in metres.
    Circle {
        /// Centre `(x, y)`.
        at: (f32, f32),
        /// Radius (m).
        radius: f32,
        /// Outline colour.
        rgb: [u8; 3],
        /// Legend label; empty for none.
        label: String,
    },
}

/// A shaded-relief figure of a heightmap.
#[derive(Debug, Clone)]
#[must_use]
pub struct ReliefFigure<'a> {
    map: &'a Heightmap,
    title: String,
    width: u32,
    colormap: Colormap,
    height_range: Option<(f32, f32)>,
    sun_azimuth_deg: f32,
    sun_elevation_deg: f32,
    overlays: Vec<Overlay>,
}

impl<'a> ReliefFigure<'a> {
    /// A figure of `map` with default styling (1000 px wide, viridis, sun from the
    /// north-west at 45 deg).
    pub fn new(map: &'a Heightmap) -> Self {
        Self {
            map,
            title: String::new(),
            width: 1000,
            colormap: Colormap::Viridis,
            height_range: None,
            sun_azimuth_deg: 135.0,
            sun_elevation_deg: 45.0,
            overlays: Vec::new(),
        }
    }

    /// Caption above the map.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Figure width in pixels (height follows the map's aspect ratio). Default 1000.
    pub fn width(mut self, px: u32) -> Self {
        self.width = px;
        self
    }

    /// Colour map. Default viridis.
    pub fn colormap(mut self, colormap: Colormap) -> Self {
        self.colormap = colormap;
        self
    }

    /// Heights spanned by the colour bar; default the map's own min..max. Fix it to
    /// compare figures (e.g. all curriculum stages on one scale).
    pub fn height_range(mut self, min: f32, max: f32) -> Self {
        self.height_range = Some((min, max));
        self
    }

    /// Adds an overlay.
    pub fn overlay(mut self, overlay: Overlay) -> Self {
        self.overlays.push(overlay);
        self
    }

    /// Renders the figure to an RGB buffer; returns `(width, height, pixels)`.
    pub fn render(&self) -> Result<(u32, u32, Vec<u8>), VizError> {
        ensure_registered()?;
        let [ex, ey] = self.map.extent();
        let (bar_w, margin_w, margin_h) = (130u32, 80u32, 90u32);
        if self.width < bar_w + margin_w + 100 {
            return Err(VizError::Size(self.width, 0));
        }
        let plot_w = self.width - bar_w - margin_w;
        let plot_h = ((plot_w as f32 * ey / ex).round() as u32).clamp(60, 4000);
        let height = plot_h + margin_h;
        let mut buf = vec![255u8; (self.width * height * 3) as usize];
        {
            let root =
                BitMapBackend::with_buffer(&mut buf, (self.width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(VizError::draw)?;
            let (main, bar) = root.split_horizontally(self.width - bar_w);
            let (lo, hi) = self.range();
            self.draw_map(&main, lo, hi)?;
            self.draw_colorbar(&bar, lo, hi, plot_h)?;
            root.present().map_err(VizError::draw)?;
        }
        Ok((self.width, height, buf))
    }

    /// Renders and writes a PNG.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), VizError> {
        let path = path.as_ref();
        let (w, h, buf) = self.render()?;
        let img = image::RgbImage::from_raw(w, h, buf).ok_or(VizError::Size(w, h))?;
        img.save_with_format(path, image::ImageFormat::Png)
            .map_err(|source| VizError::Write {
                path: path.to_path_buf(),
                source,
            })
    }

    /// The map drawn.
    pub(crate) fn map(&self) -> &'a Heightmap {
        self.map
    }

    /// The hill-shaded relief alone, `pw x ph` RGB pixels (row 0 = maximum y), on the
    /// figure's height range.
    pub(crate) fn shade_pixels(&self, pw: u32, ph: u32) -> Vec<u8> {
        let (lo, hi) = self.range();
        self.shade(pw, ph, lo, hi)
    }

    fn range(&self) -> (f32, f32) {
        let (lo, hi) = self
            .height_range
            .unwrap_or((self.map.min(), self.map.max()));
        if hi > lo { (lo, hi) } else { (lo, lo + 1e-3) }
    }

    fn draw_map(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        lo: f32,
        hi: f32,
    ) -> Result<(), VizError> {
        let [x0, y0] = self.map.min_corner();
        let (x1, y1) = (-x0, -y0);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FAMILY, 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(VizError::draw)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style((FAMILY, 13))
            .draw()
            .map_err(VizError::draw)?;
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let pixels = self.shade(pw, ph, lo, hi);
        let bitmap = BitMapElement::with_owned_buffer((x0, y1), (pw, ph), pixels)
            .ok_or_else(|| VizError::Draw("relief buffer size".into()))?;
        chart
            .draw_series(std::iter::once(bitmap))
            .map_err(VizError::draw)?;
        self.draw_overlays(&mut chart)
    }

    fn draw_overlays<'b>(
        &self,
        chart: &mut ChartContext<
            'b,
            BitMapBackend<'b>,
            Cartesian2d<RangedCoordf32, RangedCoordf32>,
        >,
    ) -> Result<(), VizError> {
        let px_per_m = chart.plotting_area().dim_in_pixel().0 as f32 / self.map.extent()[0];
        let mut has_legend = false;
        for overlay in &self.overlays {
            match overlay {
                Overlay::Path { points, rgb, label } => {
                    let color = RGBColor(rgb[0], rgb[1], rgb[2]);
                    let line = LineSeries::new(points.iter().copied(), color.stroke_width(2));
                    let series = chart.draw_series(line).map_err(VizError::draw)?;
                    if !label.is_empty() {
                        has_legend = true;
                        series.label(label.as_str()).legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                        });
                    }
                }
                Overlay::Circle {
                    at,
                    radius,
                    rgb,
                    label,
                } => {
                    let color = RGBColor(rgb[0], rgb[1], rgb[2]);
                    let r = ((radius * px_per_m).round() as i32).max(3);
                    let marker = Circle::new(*at, r, color.stroke_width(2));
                    let series = chart
                        .draw_series(std::iter::once(marker))
                        .map_err(VizError::draw)?;
                    if !label.is_empty() {
                        has_legend = true;
                        series.label(label.as_str()).legend(move |(x, y)| {
                            Circle::new((x + 8, y), 5, color.stroke_width(2))
                        });
                    }
                }
            }
        }
        if !has_legend {
            return Ok(());
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FAMILY, 13))
            .draw()
            .map_err(VizError::draw)
    }

    fn draw_colorbar(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        lo: f32,
        hi: f32,
        plot_h: u32,
    ) -> Result<(), VizError> {
        let mut chart = ChartBuilder::on(area)
            .margin_top(40)
            .margin_bottom(45)
            .margin_right(10)
            .y_label_area_size(75)
            .build_cartesian_2d(0f32..1f32, lo..hi)
            .map_err(VizError::draw)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("height (m)")
            .y_labels(6)
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style((FAMILY, 13))
            .draw()
            .map_err(VizError::draw)?;
        let steps = plot_h.max(2) as usize;
        let cmap = self.colormap;
        chart
            .draw_series((0..steps).map(|i| {
                let (a, b) = (i as f32 / steps as f32, (i + 1) as f32 / steps as f32);
                let c = cmap.rgb(a);
                Rectangle::new(
                    [(0.0, lo + a * (hi - lo)), (1.0, lo + b * (hi - lo))],
                    RGBColor(c[0], c[1], c[2]).filled(),
                )
            }))
            .map_err(VizError::draw)?;
        Ok(())
    }

    /// Hill-shaded colour pixels for a `pw x ph` plot area (row 0 = maximum y).
    fn shade(&self, pw: u32, ph: u32, lo: f32, hi: f32) -> Vec<u8> {
        let [x0, y0] = self.map.min_corner();
        let [ex, ey] = self.map.extent();
        let (az, el) = (
            self.sun_azimuth_deg.to_radians(),
            self.sun_elevation_deg.to_radians(),
        );
        let sun = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let mut out = Vec::with_capacity((pw * ph * 3) as usize);
        for row in 0..ph {
            let y = y0 + ey * (1.0 - (row as f32 + 0.5) / ph as f32);
            for col in 0..pw {
                let x = x0 + ex * (col as f32 + 0.5) / pw as f32;
                let h = self.map.height_at_clamped(x, y);
                let n = self.map.normal_at(x, y).unwrap_or([0.0, 0.0, 1.0]);
                let light = (n[0] * sun[0] + n[1] * sun[1] + n[2] * sun[2]).max(0.0);
                // Normalise so flat ground is fully lit; slopes away from the sun darken.
                let shade = 0.45 + 0.55 * (light / sun[2]).min(1.15) / 1.15;
                let c = self.colormap.rgb((h - lo) / (hi - lo));
                out.extend(
                    c.iter()
                        .map(|&v| (f32::from(v) * shade).round().min(255.0) as u8),
                );
            }
        }
        out
    }
}

/// Axis tick text in metres, without the "-0.0" that rounding produces near zero.
fn tick(v: f32) -> String {
    let v = if v.abs() < 1e-6 { 0.0 } else { v };
    format!("{v:.1}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_a_png_with_the_maps_aspect_ratio() {
        let map = Heightmap::from_fn(62, 27, [3.1, 1.3], |x, y| (x * 3.0).sin() * 0.1 + y * 0.05)
            .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("relief.png");
        ReliefFigure::new(&map)
            .title("test")
            .overlay(Overlay::Path {
                points: vec![(-1.0, 0.0), (1.0, 0.2)],
                rgb: [255, 0, 0],
                label: "path".into(),
            })
            .overlay(Overlay::Circle {
                at: (1.0, 0.2),
                radius: 0.3,
                rgb: [255, 255, 255],
                label: "goal".into(),
            })
            .save_png(&path)
            .unwrap();
        let img = image::open(&path).unwrap();
        assert_eq!(img.width(), 1000);
        // Plot area 790 px wide at aspect 1.3 / 3.1, plus margins.
        assert_eq!(img.height(), (790.0f32 * 1.3 / 3.1).round() as u32 + 90);
        // The relief is coloured, not blank.
        let rgb = img.to_rgb8();
        let distinct: std::collections::HashSet<_> = rgb.pixels().map(|p| p.0).collect();
        assert!(distinct.len() > 200);
    }
}
