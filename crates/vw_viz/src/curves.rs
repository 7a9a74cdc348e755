//! Line charts: a grid of panels, each a few named curves over one x range with a
//! legend, as training logs are drawn (losses, success rates, RMSE per epoch).

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf32;
use plotters::prelude::*;

use crate::error::VizError;
use crate::font::{FAMILY, ensure_registered};
use crate::png::save_rgb_png;

/// One named curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend label.
    pub name: String,
    /// Line colour.
    pub rgb: [u8; 3],
    /// Vertices `(x, y)`, in drawing order.
    pub points: Vec<(f32, f32)>,
}

/// How a panel's y axis spans its curves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YAxis {
    /// Linear over the finite values, padded by 5 % each side; +-1 around a constant,
    /// 0..1 without values.
    Padded,
    /// Linear from 0 to 1.15 x the largest value (at least 1).
    FromZero,
    /// Logarithmic over the positive finite values, from 0.8 x the smallest (at most 0.8)
    /// to 1.25 x the largest (at least twice the bottom); lower values are drawn on the
    /// bottom.
    Log,
}

/// One panel of a chart grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the panel.
    pub title: String,
    /// X axis label.
    pub x_desc: String,
    /// Y axis label, if any.
    pub y_desc: Option<String>,
    /// X axis range.
    pub x_range: (f32, f32),
    /// Y axis range and scale.
    pub y_axis: YAxis,
    /// Width of the y tick labels' area (px); default [`ChartOptions::y_label_area`].
    pub y_label_area: Option<u32>,
    /// The curves, drawn in order.
    pub curves: Vec<Curve>,
}

/// Layout and type sizes of a chart grid; the panels fill it row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartOptions {
    /// Image size (px).
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// Panels per column.
    pub rows: usize,
    /// Panels per row.
    pub cols: usize,
    /// Caption font size (px).
    pub title_size: u32,
    /// Tick label and legend font size (px).
    pub label_size: u32,
    /// Space around each panel (px).
    pub margin: u32,
    /// Height of the x tick labels' area (px).
    pub x_label_area: u32,
    /// Width of the y tick labels' area (px), unless a panel sets its own.
    pub y_label_area: u32,
}

impl Default for ChartOptions {
    fn default() -> Self {
        Self {
            width: 1100,
            height: 420,
            rows: 1,
            cols: 2,
            title_size: 20,
            label_size: 13,
            margin: 12,
            x_label_area: 36,
            y_label_area: 50,
        }
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Renders `panels` to an RGB buffer; returns `(width, height, pixels)`.
pub fn render_chart(
    panels: &[Panel],
    opts: &ChartOptions,
) -> Result<(u32, u32, Vec<u8>), VizError> {
    ensure_registered()?;
    let (w, h) = (opts.width, opts.height);
    if w == 0 || h == 0 || opts.rows == 0 || opts.cols == 0 {
        return Err(VizError::Size(w, h));
    }
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(VizError::draw)?;
        let areas = root.split_evenly((opts.rows, opts.cols));
        for (area, panel) in areas.iter().zip(panels) {
            match y_range(panel) {
                (lo, hi, true) => {
                    let chart = builder(area, panel, opts)
                        .build_cartesian_2d(panel.x_range.0..panel.x_range.1, (lo..hi).log_scale())
                        .map_err(VizError::draw)?;
                    draw_panel(chart, panel, opts, |y| y.max(lo))?;
                }
                (lo, hi, false) => {
                    let chart = builder(area, panel, opts)
                        .build_cartesian_2d(panel.x_range.0..panel.x_range.1, lo..hi)
                        .map_err(VizError::draw)?;
                    draw_panel(chart, panel, opts, |y| y)?;
                }
            }
        }
        root.present().map_err(VizError::draw)?;
    }
    Ok((w, h, buf))
}

/// Renders `panels` and writes a PNG.
pub fn save_chart_png(
    path: impl AsRef<Path>,
    panels: &[Panel],
    opts: &ChartOptions,
) -> Result<(), VizError> {
    let (w, h, buf) = render_chart(panels, opts)?;
    save_rgb_png(path.as_ref(), w, h, buf)
}

/// `(bottom, top, logarithmic)` of a panel's y axis (see [`YAxis`]).
fn y_range(panel: &Panel) -> (f32, f32, bool) {
    let ys = || {
        panel
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.1))
    };
    match panel.y_axis {
        YAxis::Padded => {
            let finite = || ys().filter(|v| v.is_finite());
            let lo = finite().fold(f32::INFINITY, f32::min);
            let hi = finite().fold(f32::NEG_INFINITY, f32::max);
            let (lo, hi) = if lo.is_finite() && hi > lo {
                (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
            } else if lo.is_finite() {
                (lo - 1.0, lo + 1.0)
            } else {
                (0.0, 1.0)
            };
            (lo, hi, false)
        }
        YAxis::FromZero => (0.0, ys().fold(0.0f32, f32::max).max(1.0) * 1.15, false),
        YAxis::Log => {
            let positive = || ys().filter(|v| v.is_finite() && *v > 0.0);
            let lo = positive().fold(f32::INFINITY, f32::min).min(1.0) * 0.8;
            let hi = positive().fold(0.0f32, f32::max).max(lo * 2.0) * 1.25;
            (lo, hi, true)
        }
    }
}

fn builder<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    panel: &Panel,
    opts: &ChartOptions,
) -> ChartBuilder<'a, 'b, BitMapBackend<'b>> {
    let mut b = ChartBuilder::on(area);
    b.caption(&panel.title, (FAMILY, opts.title_size))
        .margin(opts.margin)
        .x_label_area_size(opts.x_label_area)
        .y_label_area_size(panel.y_label_area.unwrap_or(opts.y_label_area));
    b
}

/// Mesh, curves (each y through `y_map`) and legend of one panel.
fn draw_panel<'a, 'b: 'a, Y>(
    mut chart: ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf32, Y>>,
    panel: &Panel,
    opts: &ChartOptions,
    y_map: impl Fn(f32) -> f32,
) -> Result<(), VizError>
where
    Y: Ranged<ValueType = f32> + ValueFormatter<f32>,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&panel.x_desc)
        .label_style((FAMILY, opts.label_size));
    if let Some(y_desc) = &panel.y_desc {
        mesh.y_desc(y_desc);
    }
    mesh.draw().map_err(VizError::draw)?;
    for curve in &panel.curves {
        let color = rgb(curve.rgb);
        chart
            .draw_series(LineSeries::new(
                curve.points.iter().map(|&(x, y)| (x, y_map(y))),
                color.stroke_width(2),
            ))
            .map_err(VizError::draw)?
            .label(&curve.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FAMILY, opts.label_size))
        .draw()
        .map_err(VizError::draw)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel(y_axis: YAxis, ys: &[f32]) -> Panel {
        Panel {
            title: "t".into(),
            x_desc: "x".into(),
            y_desc: Some("y".into()),
            x_range: (0.0, ys.len().max(2) as f32),
            y_axis,
            y_label_area: None,
            curves: vec![Curve {
                name: "c".into(),
                rgb: crate::palette::BLUE,
                points: ys.iter().enumerate().map(|(i, &y)| (i as f32, y)).collect(),
            }],
        }
    }

    #[test]
    fn y_ranges_follow_their_rules() {
        let (lo, hi, log) = y_range(&panel(YAxis::Padded, &[1.0, f32::NAN, 3.0]));
        assert!(!log && (lo - 0.9).abs() < 1e-6 && (hi - 3.1).abs() < 1e-6);
        assert_eq!(y_range(&panel(YAxis::Padded, &[2.0])), (1.0, 3.0, false));
        assert_eq!(y_range(&panel(YAxis::Padded, &[])), (0.0, 1.0, false));
        let (lo, hi, _) = y_range(&panel(YAxis::FromZero, &[0.5, 4.0]));
        assert!(lo == 0.0 && (hi - 4.6).abs() < 1e-6);
        let (lo, hi, log) = y_range(&panel(YAxis::Log, &[0.0, 0.1, 2.0, f32::NAN]));
        assert!(log && (lo - 0.08).abs() < 1e-6 && (hi - 2.5).abs() < 1e-6);
    }

    #[test]
    fn a_grid_renders_at_its_size_and_refuses_an_empty_one() {
        let opts = ChartOptions::default();
        let panels = [
            panel(YAxis::Log, &[1.0, 0.5, 0.2]),
            panel(YAxis::FromZero, &[3.0, 2.0]),
        ];
        let (w, h, buf) = render_chart(&panels, &opts).expect("renders");
        assert_eq!((w, h), (opts.width, opts.height));
        assert_eq!(buf.len(), (w * h * 3) as usize);
        assert!(buf.iter().any(|&v| v != 255), "something is drawn");
        let none = ChartOptions { rows: 0, ..opts };
        assert!(matches!(
            render_chart(&panels, &none),
            Err(VizError::Size(..))
        ));
    }
}
