//! Where bundled data (presets' scans, the vehicle model, the encoder) lives on disk.

use std::path::PathBuf;

/// Environment variable overriding the asset directory.
pub const ASSET_DIR_ENV: &str = "VW_ASSET_DIR";

/// The repository's `assets/`, as seen when this crate was compiled.
const COMPILED_ASSET_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

/// The asset directory: `$VW_ASSET_DIR` if set; else the repository's `assets/` this
/// crate was compiled in, if it still exists; else `./assets` if the working directory
/// holds one (a moved checkout); else the compiled-in path (so errors name it).
pub fn asset_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os(ASSET_DIR_ENV) {
        return PathBuf::from(dir);
    }
    let compiled = PathBuf::from(COMPILED_ASSET_DIR);
    if compiled.is_dir() {
        return compiled;
    }
    let local = PathBuf::from("assets");
    if local.is_dir() { local } else { compiled }
}
