//! Rugged terrain generators. Each is a pure function of its config and an RNG: the same
//! config and seed give the same map, bit for bit.

mod rock_field;
mod scan_patches;

pub use rock_field::{RockFieldConfig, generate_rock_field};
pub use scan_patches::{ScanPatchConfig, generate_scan_patches};

use crate::error::{Result, TerrainError};

/// Checks that a `[lo, hi]` range parameter is finite, ordered and within `[min, max]`.
pub(crate) fn check_range(name: &'static str, r: [f32; 2], min: f32, max: f32) -> Result<()> {
    if r.iter().all(|v| v.is_finite() && (min..=max).contains(v)) && r[0] <= r[1] {
        Ok(())
    } else {
        Err(TerrainError::invalid(
            name,
            format!("{r:?}"),
            "must be an ordered, finite [lo, hi] within limits",
        ))
    }
}

/// Checks that a scalar parameter is finite and within `[min, max]`.
pub(crate) fn check_value(name: &'static str, v: f32, min: f32, max: f32) -> Result<()> {
    if v.is_finite() && (min..=max).contains(&v) {
        Ok(())
    } else {
        Err(TerrainError::invalid(
            name,
            v,
            "must be finite and within its documented limits",
        ))
    }
}
