//! The line colours every figure shares (matplotlib's first tab10 colours), so curves
//! of one quantity look alike across figures.

/// First series.
pub const BLUE: [u8; 3] = [31, 119, 180];
/// Second series.
pub const ORANGE: [u8; 3] = [255, 127, 14];
/// Third series.
pub const GREEN: [u8; 3] = [44, 160, 44];
/// Fourth series; also goals and held-out data.
pub const RED: [u8; 3] = [214, 39, 40];
