//! Terrain for Vertiwheel: heightmaps on regular grids and everything that makes them.
//!
//! - [`Heightmap`]: heights in metres over an x/y extent, bilinear height/normal queries.
//! - [`image_io`]: 8-bit BMP and 8/16-bit PNG in and out, with the paper's linear
//!   darkest-to-lightest mapping.
//! - [`Scan`]: real testbed scans, with no-data filling and rock-field cropping.
//! - [`generator`]: seeded rugged-terrain generators (boulder field, scan patches).
//! - [`curriculum`]: the paper's eq. 1 stage blending.
//! - [`CropSampler`]: the vehicle-centred, heading-aligned local elevation crop.
//! - [`TerrainPreset`]: terrains as named data files.
//! - [`HELD_OUT_SCANS`]: the testbed scans kept out of training.
//!
//! Conventions: metres and radians; the map is centred on the origin; grid row 0 is the
//! minimum y (an image's *bottom* row).

mod assets;
mod cleaned;
pub mod crop;
pub mod curriculum;
mod error;
pub mod generator;
mod grid_ops;
mod heightmap;
pub mod image_io;
pub mod inpaint;
pub mod mask;
pub mod preset;
pub mod scan;
pub mod scan_clean;
mod stats;
mod testbed;

pub use assets::{ASSET_DIR_ENV, asset_dir};
pub use cleaned::CleanScan;
pub use crop::{CropConfig, CropSampler, OffMap, Pose2};
pub use curriculum::{Curriculum, blend, interpolate};
pub use error::{Result, TerrainError};
pub use generator::{RockFieldConfig, ScanPatchConfig, generate_rock_field, generate_scan_patches};
pub use heightmap::Heightmap;
pub use image_io::{
    BitDepth, GrayImage, HeightRange, ImageGeometry, load_heightmap, save_heightmap,
};
pub use mask::TerrainMask;
pub use preset::{ScanSet, TerrainPreset, TerrainSource};
pub use scan::{PixelRect, Scan, ScanConfig};
pub use scan_clean::{CleanConfig, Exclusion};
pub use stats::HeightmapStats;
pub use testbed::{HELD_OUT_SCANS, is_held_out, scan_number, testbed_scans, training_scans};
