//! The paper's terrain-difficulty curriculum (eq. 1): `I_k = (1 - k/N) I_0 + (k/N) I_N`,
//! with `I_0` flat and `I_N` rugged.

use serde::{Deserialize, Serialize};

use crate::error::{Result, TerrainError};
use crate::heightmap::Heightmap;

/// Height of the flat start map `I_0` (m): pixel value 0, the datum of every generator.
pub const FLAT_HEIGHT: f32 = 0.0;

/// Interpolation weights `w = k / N` of the curriculum's stages, easiest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(deny_unknown_fields)]
pub struct Curriculum {
    /// One weight in `[0, 1]` per stage. Default `[0.25, 0.5, 0.75, 1.0]` (the paper's four).
    pub weights: Vec<f32>,
}

impl Default for Curriculum {
    fn default() -> Self {
        Self::uniform(4)
    }
}

impl Curriculum {
    /// `N` stages with `w_k = k / N`, `k = 1..=N`.
    pub fn uniform(stages: usize) -> Self {
        Self {
            weights: (1..=stages).map(|k| k as f32 / stages as f32).collect(),
        }
    }

    /// Number of stages.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// Whether there are no stages.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Weight of 1-based `stage`.
    pub fn weight(&self, stage: usize) -> Result<f32> {
        stage
            .checked_sub(1)
            .and_then(|i| self.weights.get(i))
            .copied()
            .ok_or_else(|| {
                TerrainError::invalid("stage", stage, "must be between 1 and the number of stages")
            })
    }

    /// The terrain of 1-based `stage`, blended from flat toward `rugged`.
    pub fn stage_terrain(&self, rugged: &Heightmap, stage: usize) -> Result<Heightmap> {
        interpolate(rugged, self.weight(stage)?)
    }
}

/// `(1 - w) * start + w * end`, pixel by pixel. Both maps must share a grid; `w` in `[0, 1]`.
pub fn blend(start: &Heightmap, end: &Heightmap, w: f32) -> Result<Heightmap> {
    check_weight(w)?;
    if !start.same_grid(end) {
        return Err(TerrainError::GridMismatch {
            a: start.describe_grid(),
            b: end.describe_grid(),
        });
    }
    let heights = start
        .heights()
        .iter()
        .zip(end.heights())
        .map(|(&a, &b)| (1.0 - w) * a + w * b)
        .collect();
    let map = Heightmap::new(start.nx(), start.ny(), start.extent(), heights)?;
    // A sample excluded from either map stays excluded.
    match (start.mask(), end.mask()) {
        (None, None) => Ok(map),
        (a, b) => {
            let valid = (0..map.nx() * map.ny())
                .map(|i| a.is_none_or(|m| m.is_valid(i)) && b.is_none_or(|m| m.is_valid(i)))
                .collect();
            map.with_mask(valid)
        }
    }
}

/// Eq. 1 with `I_0` flat at [`FLAT_HEIGHT`]: the stage map of weight `w`.
pub fn interpolate(rugged: &Heightmap, w: f32) -> Result<Heightmap> {
    check_weight(w)?;
    rugged.map_heights(|h| (1.0 - w) * FLAT_HEIGHT + w * h)
}

fn check_weight(w: f32) -> Result<()> {
    Ok(vw_range::unit("weight", w)?)
}
