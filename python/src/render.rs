//! `render_mode="rgb_array"`: a top-down image of the terrain with the vehicle and goal.
//!
//! Pure Rust (no Python): the hill-shaded, height-coloured terrain is drawn once per env
//! and cached; each frame copies it and draws the goal (green disc of the success
//! radius), the start (blue dot), the path driven so far (white) and the vehicle (red
//! box, yellow nose). Image row 0 is the map's +y edge, column 0 its -x edge, as in
//! `vw terrain preview`.

use vw_terrain::Heightmap;

/// Pixels per metre when the caller does not choose: a 3.1 m course is ~620 px wide.
pub const DEFAULT_PIXELS_PER_METRE: f32 = 200.0;

/// What a frame shows besides the terrain.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// Start `(x, y)`.
    pub start: Option<[f32; 2]>,
    /// Goal `(x, y)` and success radius (m).
    pub goal: Option<([f32; 2], f32)>,
    /// Vehicle `(x, y, yaw)`.
    pub vehicle: Option<[f32; 3]>,
    /// Positions driven so far.
    pub trail: Vec<[f32; 2]>,
}

/// The cached terrain image.
#[derive(Debug, Clone)]
pub struct Background {
    width: usize,
    height: usize,
    pixels_per_metre: f32,
    extent: [f32; 2],
    rgb: Vec<u8>,
}

impl Background {
    /// Draws `terrain` at `pixels_per_metre` (clamped to 10..=2000).
    pub fn new(terrain: &Heightmap, pixels_per_metre: f32) -> Self {
        let ppm = if pixels_per_metre.is_finite() {
            pixels_per_metre.clamp(10.0, 2000.0)
        } else {
            DEFAULT_PIXELS_PER_METRE
        };
        let extent = terrain.extent();
        let width = ((extent[0] * ppm).round() as usize).max(2);
        let height = ((extent[1] * ppm).round() as usize).max(2);
        let (lo, hi) = (terrain.min(), terrain.max());
        let span = (hi - lo).max(1e-6);
        let mut rgb = vec![0u8; width * height * 3];
        let light = normalise([-0.5, 0.5, 0.7]);
        for r in 0..height {
            for c in 0..width {
                let [x, y] = pixel_to_world(c as f32 + 0.5, r as f32 + 0.5, extent, ppm);
                let h = terrain.height_at_clamped(x, y);
                let t = ((h - lo) / span).clamp(0.0, 1.0);
                let n = terrain.normal_at(x, y).unwrap_or([0.0, 0.0, 1.0]);
                let shade = 0.55 + 0.45 * dot(n, light).max(0.0);
                let base = ramp(t);
                let i = (r * width + c) * 3;
                for k in 0..3 {
                    rgb[i + k] = (base[k] * shade * 255.0).clamp(0.0, 255.0) as u8;
                }
            }
        }
        Self {
            width,
            height,
            pixels_per_metre: ppm,
            extent,
            rgb,
        }
    }

    /// Pixels per metre it was drawn at.
    pub fn pixels_per_metre(&self) -> f32 {
        self.pixels_per_metre
    }

    /// `(height, width)` of the frames.
    pub fn shape(&self) -> (usize, usize) {
        (self.height, self.width)
    }

    /// One frame, `height * width * 3` bytes, row-major RGB.
    pub fn frame(&self, scene: &Scene) -> Vec<u8> {
        let mut img = Canvas {
            width: self.width,
            height: self.height,
            rgb: self.rgb.clone(),
        };
        let to_px = |p: [f32; 2]| world_to_pixel(p, self.extent, self.pixels_per_metre);
        let ppm = self.pixels_per_metre;
        if let Some((goal, radius)) = scene.goal {
            img.disc(to_px(goal), radius * ppm, [60, 200, 80], 0.45);
            img.ring(to_px(goal), radius * ppm, 2.0, [30, 150, 50]);
            img.disc(to_px(goal), 0.03 * ppm, [30, 150, 50], 1.0);
        }
        if let Some(start) = scene.start {
            img.disc(to_px(start), 0.03 * ppm, [60, 110, 230], 1.0);
        }
        for p in &scene.trail {
            img.disc(to_px(*p), (0.008 * ppm).max(1.0), [250, 250, 250], 0.9);
        }
        if let Some([x, y, yaw]) = scene.vehicle {
            // The V4W chassis footprint, roughly: 0.43 m x 0.28 m.
            img.rotated_box([x, y], yaw, [0.43, 0.28], self, [220, 40, 40]);
            let (s, c) = yaw.sin_cos();
            let nose = [x + 0.15 * c, y + 0.15 * s];
            img.disc(to_px(nose), 0.04 * ppm, [250, 220, 40], 1.0);
        }
        img.rgb
    }
}

fn pixel_to_world(c: f32, r: f32, extent: [f32; 2], ppm: f32) -> [f32; 2] {
    [c / ppm - 0.5 * extent[0], 0.5 * extent[1] - r / ppm]
}

fn world_to_pixel(p: [f32; 2], extent: [f32; 2], ppm: f32) -> [f32; 2] {
    [
        (p[0] + 0.5 * extent[0]) * ppm,
        (0.5 * extent[1] - p[1]) * ppm,
    ]
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalise(v: [f32; 3]) -> [f32; 3] {
    let n = dot(v, v).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// Low = dark sand, high = pale rock.
fn ramp(t: f32) -> [f32; 3] {
    let stops = [
        [0.36, 0.30, 0.22],
        [0.58, 0.50, 0.38],
        [0.75, 0.70, 0.60],
        [0.95, 0.94, 0.92],
    ];
    let x = t * (stops.len() - 1) as f32;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f32;
    let (a, b) = (stops[i], stops[i + 1]);
    [
        a[0] + f * (b[0] - a[0]),
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
    ]
}

struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn blend(&mut self, c: usize, r: usize, color: [u8; 3], alpha: f32) {
        if c >= self.width || r >= self.height {
            return;
        }
        let i = (r * self.width + c) * 3;
        for (k, &v) in color.iter().enumerate() {
            let old = f32::from(self.rgb[i + k]);
            self.rgb[i + k] = (old + alpha * (f32::from(v) - old)).round() as u8;
        }
    }

    /// Pixels whose centre satisfies `inside`, within the box `[c0, c1) x [r0, r1)`.
    fn fill(
        &mut self,
        bounds: [f32; 4],
        color: [u8; 3],
        alpha: f32,
        inside: impl Fn(f32, f32) -> bool,
    ) {
        let [c0, c1, r0, r1] = bounds;
        let c0 = c0.floor().max(0.0) as usize;
        let r0 = r0.floor().max(0.0) as usize;
        let c1 = (c1.ceil().max(0.0) as usize).min(self.width);
        let r1 = (r1.ceil().max(0.0) as usize).min(self.height);
        for r in r0..r1 {
            for c in c0..c1 {
                if inside(c as f32 + 0.5, r as f32 + 0.5) {
                    self.blend(c, r, color, alpha);
                }
            }
        }
    }

    fn disc(&mut self, centre: [f32; 2], radius: f32, color: [u8; 3], alpha: f32) {
        let [cx, cy] = centre;
        let r = radius.max(0.5);
        self.fill([cx - r, cx + r, cy - r, cy + r], color, alpha, |x, y| {
            (x - cx).hypot(y - cy) <= r
        });
    }

    fn ring(&mut self, centre: [f32; 2], radius: f32, width: f32, color: [u8; 3]) {
        let [cx, cy] = centre;
        let r = radius + width;
        self.fill([cx - r, cx + r, cy - r, cy + r], color, 1.0, |x, y| {
            ((x - cx).hypot(y - cy) - radius).abs() <= 0.5 * width
        });
    }

    fn rotated_box(
        &mut self,
        centre: [f32; 2],
        yaw: f32,
        size: [f32; 2],
        bg: &Background,
        color: [u8; 3],
    ) {
        let ppm = bg.pixels_per_metre;
        let [cx, cy] = world_to_pixel(centre, bg.extent, ppm);
        // Image y points down, so the heading angle flips sign.
        let (s, c) = (-yaw).sin_cos();
        let (hl, hw) = (0.5 * size[0] * ppm, 0.5 * size[1] * ppm);
        let reach = hl.hypot(hw);
        self.fill(
            [cx - reach, cx + reach, cy - reach, cy + reach],
            color,
            0.9,
            |x, y| {
                let (dx, dy) = (x - cx, y - cy);
                let along = dx * c + dy * s;
                let across = -dx * s + dy * c;
                along.abs() <= hl && across.abs() <= hw
            },
        );
    }
}
