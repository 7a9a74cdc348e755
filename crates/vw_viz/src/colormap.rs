//! Perceptual colour maps for heights and other scalar fields.

/// A piecewise-linear colour map over `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colormap {
    /// Viridis (dark blue to yellow): perceptually uniform, colour-blind safe. For heights.
    Viridis,
    /// Dark grey to white: for grayscale previews.
    Gray,
}

/// Viridis sampled at 9 evenly spaced stops.
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

impl Colormap {
    /// Colour of `t` (clamped to `[0, 1]`; NaN maps to 0).
    pub fn rgb(self, t: f32) -> [u8; 3] {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        match self {
            Self::Gray => {
                let v = (40.0 + 215.0 * t).round() as u8;
                [v, v, v]
            }
            Self::Viridis => {
                let x = t * (VIRIDIS.len() - 1) as f32;
                let i = (x as usize).min(VIRIDIS.len() - 2);
                let f = x - i as f32;
                let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
                std::array::from_fn(|k| {
                    (f32::from(a[k]) + (f32::from(b[k]) - f32::from(a[k])) * f).round() as u8
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_clamping() {
        assert_eq!(Colormap::Viridis.rgb(0.0), VIRIDIS[0]);
        assert_eq!(Colormap::Viridis.rgb(1.0), VIRIDIS[8]);
        assert_eq!(Colormap::Viridis.rgb(7.0), VIRIDIS[8]);
        assert_eq!(Colormap::Viridis.rgb(f32::NAN), VIRIDIS[0]);
        assert_eq!(Colormap::Gray.rgb(1.0), [255, 255, 255]);
    }
}
