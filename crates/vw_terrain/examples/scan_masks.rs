//! Cleans every bundled testbed scan, prints what was kept and writes a mask preview per
//! scan: `cargo run -p vw_terrain --example scan_masks -- [OUT_DIR]` (default
//! `docs/terrain`).
#![allow(clippy::print_stdout)]

use std::path::PathBuf;

use vw_terrain::{CleanConfig, CleanScan, Exclusion, ScanSet, asset_dir};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("docs/terrain"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let set = ScanSet::testbed()?;
    let clean = CleanConfig::default();
    println!(
        "scan | kept m^2 | map m x m | field kept | wall | streak | smooth | floor | fragment"
    );
    for (file, path) in set.files.iter().zip(set.paths(&asset_dir())) {
        let scan = CleanScan::load(&path, &set.config, &clean)?;
        let map = scan.rock_field()?;
        let px = |e| scan.count(e);
        println!(
            "{file} | {:.2} | {:.2} x {:.2} | {:.2} | {} | {} | {} | {} | {}",
            scan.kept_area(),
            map.extent()[0],
            map.extent()[1],
            scan.kept_fraction(scan.field()),
            px(Exclusion::Wall),
            px(Exclusion::Streak),
            px(Exclusion::Smooth),
            px(Exclusion::Floor),
            px(Exclusion::Fragment),
        );
        let stem = file.trim_end_matches(".bmp");
        scan.save_preview(out.join(format!("{stem}_mask.png")), 2)?;
    }
    Ok(())
}
