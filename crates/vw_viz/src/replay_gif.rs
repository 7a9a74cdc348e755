//! Animated replays of an episode: a top-down shaded relief with the vehicle's
//! footprint, heading and path so far, start and goal, over a strip of roll and pitch
//! against time, as a looping GIF.

use std::path::Path;

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbaImage};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf32;
use plotters::element::BitMapElement;
use plotters::prelude::*;
use vw_terrain::Heightmap;

use crate::error::VizError;
use crate::font::{FAMILY, ensure_registered};
use crate::relief::ReliefFigure;

/// The vehicle's motion: one entry per control step (frame 0 the start).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReplayTrack {
    /// Episode time (s).
    pub time: Vec<f32>,
    /// Chassis `[x, y, yaw]` (m, m, rad).
    pub pose: Vec<[f32; 3]>,
    /// Roll (deg).
    pub roll_deg: Vec<f32>,
    /// Pitch (deg).
    pub pitch_deg: Vec<f32>,
}

/// How the replay looks. Defaults in [`Default`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOptions {
    /// Caption above the map. Default empty.
    pub title: String,
    /// Image width (px). Default 720; the height follows the map's aspect ratio plus a
    /// 150 px strip.
    pub width: u32,
    /// Draw every `stride`-th control step as a frame. Default 1.
    pub stride: usize,
    /// Time each frame is shown (ms). Default 100 (real time at 10 Hz and stride 1).
    pub frame_ms: u32,
    /// The vehicle's footprint `[length, width]` (m). Default the V4W's 0.5 x 0.3.
    pub footprint: [f32; 2],
    /// Goal `(x, y)` (m) and radius (m), if any. Default none.
    pub goal: Option<((f32, f32), f32)>,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            title: String::new(),
            width: 720,
            stride: 1,
            frame_ms: 100,
            footprint: [0.5, 0.3],
            goal: None,
        }
    }
}

const STRIP_H: u32 = 150;
const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);

impl ReplayTrack {
    fn check(&self) -> Result<usize, VizError> {
        let n = self.time.len();
        if n == 0 || self.pose.len() != n || self.roll_deg.len() != n || self.pitch_deg.len() != n {
            return Err(VizError::Draw(format!(
                "replay track needs equal, non-empty series (time {}, pose {}, roll {}, pitch {})",
                n,
                self.pose.len(),
                self.roll_deg.len(),
                self.pitch_deg.len()
            )));
        }
        Ok(n)
    }
}

/// Renders the replay's frames as RGBA images.
pub fn replay_frames(
    map: &Heightmap,
    track: &ReplayTrack,
    opts: &ReplayOptions,
) -> Result<Vec<RgbaImage>, VizError> {
    ensure_registered()?;
    let n = track.check()?;
    if opts.width < 200 || opts.stride == 0 {
        return Err(VizError::Size(opts.width, 0));
    }
    let [ex, ey] = map.extent();
    let map_h = ((opts.width as f32 * ey / ex).round() as u32).clamp(60, 2000) + 30;
    let height = map_h + STRIP_H;
    // The relief is shaded once, at the map area's pixel size, and blitted into every
    // frame.
    let figure = ReliefFigure::new(map);
    let mut relief: Option<(u32, u32, Vec<u8>)> = None;
    let mut frames = Vec::new();
    let mut k = 0;
    loop {
        let mut buf = vec![255u8; (opts.width * height * 3) as usize];
        {
            let root =
                BitMapBackend::with_buffer(&mut buf, (opts.width, height)).into_drawing_area();
            let (top, bottom) = root.split_vertically(map_h);
            draw_map(&top, &figure, track, opts, k, &mut relief)?;
            draw_strip(&bottom, track, k)?;
            root.present().map_err(VizError::draw)?;
        }
        let rgb = image::RgbImage::from_raw(opts.width, height, buf)
            .ok_or(VizError::Size(opts.width, height))?;
        frames.push(image::DynamicImage::ImageRgb8(rgb).to_rgba8());
        if k == n - 1 {
            break;
        }
        k = (k + opts.stride).min(n - 1);
    }
    Ok(frames)
}

/// Writes the replay as a looping GIF.
pub fn save_replay_gif(
    map: &Heightmap,
    track: &ReplayTrack,
    opts: &ReplayOptions,
    path: impl AsRef<Path>,
) -> Result<(), VizError> {
    let path = path.as_ref();
    let frames = replay_frames(map, track, opts)?;
    let write_err = |source| VizError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(|e| write_err(image::ImageError::IoError(e)))?;
    // Speed 10 of 30: a good palette per frame at a few tens of ms each.
    let mut encoder = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
    encoder.set_repeat(Repeat::Infinite).map_err(write_err)?;
    let delay = Delay::from_numer_denom_ms(opts.frame_ms, 1);
    encoder
        .encode_frames(
            frames
                .into_iter()
                .map(|f| Frame::from_parts(f, 0, 0, delay)),
        )
        .map_err(write_err)
}

fn draw_map(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    figure: &ReliefFigure<'_>,
    track: &ReplayTrack,
    opts: &ReplayOptions,
    k: usize,
    relief: &mut Option<(u32, u32, Vec<u8>)>,
) -> Result<(), VizError> {
    let map = figure.map();
    let [x0, y0] = map.min_corner();
    let [ex, ey] = map.extent();
    let (x1, y1) = (x0 + ex, y0 + ey);
    let caption = format!("{}  t = {:.1} s", opts.title, track.time[k]);
    let mut chart = ChartBuilder::on(area)
        .caption(caption.trim(), (FAMILY, 16))
        .margin(8)
        .margin_top(5)
        .x_label_area_size(30)
        .y_label_area_size(45)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(VizError::draw)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&|v| format!("{v:.1}"))
        .y_label_formatter(&|v| format!("{v:.1}"))
        .label_style((FAMILY, 11))
        .draw()
        .map_err(VizError::draw)?;
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    if relief.as_ref().is_none_or(|r| (r.0, r.1) != (pw, ph)) {
        *relief = Some((pw, ph, figure.shade_pixels(pw, ph)));
    }
    if let Some((_, _, pixels)) = relief.as_ref() {
        let bitmap = BitMapElement::with_ref((x0, y1), (pw, ph), pixels.as_slice())
            .ok_or_else(|| VizError::Draw("relief buffer size".into()))?;
        chart
            .draw_series(std::iter::once(bitmap))
            .map_err(VizError::draw)?;
    }
    let px_per_m = pw as f32 / ex;
    let [sx, sy, _] = track.pose[0];
    chart
        .draw_series(std::iter::once(Circle::new((sx, sy), 5, WHITE.filled())))
        .map_err(VizError::draw)?;
    if let Some((at, r)) = opts.goal {
        let radius = ((r * px_per_m).round() as i32).max(3);
        chart
            .draw_series(std::iter::once(Circle::new(
                at,
                radius,
                WHITE.stroke_width(2),
            )))
            .map_err(VizError::draw)?;
    }
    let path = track.pose[..=k].iter().map(|p| (p[0], p[1]));
    chart
        .draw_series(LineSeries::new(path, RED.stroke_width(2)))
        .map_err(VizError::draw)?;
    draw_vehicle(&mut chart, track.pose[k], opts.footprint)
}

/// The vehicle's footprint outline at `[x, y, yaw]`, with a nose line along its heading.
fn draw_vehicle(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<RangedCoordf32, RangedCoordf32>>,
    [x, y, yaw]: [f32; 3],
    footprint: [f32; 2],
) -> Result<(), VizError> {
    let (c, s) = (yaw.cos(), yaw.sin());
    let [hl, hw] = [footprint[0] / 2.0, footprint[1] / 2.0];
    let corner = |a: f32, b: f32| (x + a * c - b * s, y + a * s + b * c);
    let outline = vec![
        corner(hl, hw),
        corner(-hl, hw),
        corner(-hl, -hw),
        corner(hl, -hw),
        corner(hl, hw),
    ];
    chart
        .draw_series(std::iter::once(PathElement::new(
            outline,
            WHITE.stroke_width(2),
        )))
        .map_err(VizError::draw)?;
    let nose = vec![(x, y), corner(hl * 1.6, 0.0)];
    chart
        .draw_series(std::iter::once(PathElement::new(
            nose,
            ORANGE.stroke_width(3),
        )))
        .map_err(VizError::draw)?;
    Ok(())
}

fn draw_strip(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    track: &ReplayTrack,
    k: usize,
) -> Result<(), VizError> {
    let t_end = track.time.last().copied().unwrap_or(1.0).max(0.1);
    let peak = track
        .roll_deg
        .iter()
        .chain(&track.pitch_deg)
        .fold(5.0f32, |m, v| m.max(v.abs()));
    let lim = (peak / 5.0).ceil() * 5.0;
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_top(4)
        .x_label_area_size(28)
        .y_label_area_size(45)
        .build_cartesian_2d(0f32..t_end, -lim..lim)
        .map_err(VizError::draw)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .x_desc("time (s)")
        .y_desc("deg")
        .label_style((FAMILY, 11))
        .draw()
        .map_err(VizError::draw)?;
    let upto = |series: &[f32]| -> Vec<(f32, f32)> {
        track.time[..=k]
            .iter()
            .zip(&series[..=k])
            .map(|(&t, &v)| (t, v))
            .collect()
    };
    chart
        .draw_series(LineSeries::new(upto(&track.roll_deg), BLUE.stroke_width(2)))
        .map_err(VizError::draw)?
        .label("roll")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            upto(&track.pitch_deg),
            ORANGE.stroke_width(2),
        ))
        .map_err(VizError::draw)?
        .label("pitch")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], ORANGE.stroke_width(2)));
    let t = track.time[k];
    chart
        .draw_series(std::iter::once(PathElement::new(
            [(t, -lim), (t, lim)],
            BLACK.mix(0.5),
        )))
        .map_err(VizError::draw)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FAMILY, 11))
        .draw()
        .map_err(VizError::draw)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(n: usize) -> ReplayTrack {
        ReplayTrack {
            time: (0..n).map(|i| i as f32 * 0.1).collect(),
            pose: (0..n).map(|i| [-1.0 + i as f32 * 0.1, 0.0, 0.2]).collect(),
            roll_deg: (0..n).map(|i| (i as f32).sin() * 10.0).collect(),
            pitch_deg: (0..n).map(|i| (i as f32).cos() * 5.0).collect(),
        }
    }

    #[test]
    fn writes_one_frame_per_stride_and_the_vehicle_moves() {
        let map = Heightmap::from_fn(62, 27, [3.1, 1.3], |x, _| (x * 3.0).sin() * 0.1).unwrap();
        let opts = ReplayOptions {
            stride: 3,
            goal: Some(((1.2, 0.0), 0.3)),
            ..ReplayOptions::default()
        };
        let frames = replay_frames(&map, &track(10), &opts).unwrap();
        // Frames at steps 0, 3, 6, 9.
        assert_eq!(frames.len(), 4);
        assert_eq!(frames[0].width(), 720);
        assert_ne!(frames[0], frames[3], "the footprint and the strip change");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("replay.gif");
        save_replay_gif(&map, &track(10), &opts, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..6], b"GIF89a");
    }

    #[test]
    fn mismatched_series_are_an_error() {
        let map = Heightmap::flat(10, 10, [1.0, 1.0], 0.0).unwrap();
        let mut t = track(5);
        t.roll_deg.pop();
        let err = replay_frames(&map, &t, &ReplayOptions::default()).unwrap_err();
        assert!(err.to_string().contains("equal"), "{err}");
    }
}
