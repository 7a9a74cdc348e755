//! Where bundled data (presets' scans) lives on disk.

use std::path::PathBuf;

/// Environment variable overriding the asset directory.
pub const ASSET_DIR_ENV: &str = "VW_ASSET_DIR";

/// The asset directory: `$VW_ASSET_DIR` if set, else the repository's `assets/`.
pub fn asset_dir() -> PathBuf {
    std::env::var_os(ASSET_DIR_ENV)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")))
}
