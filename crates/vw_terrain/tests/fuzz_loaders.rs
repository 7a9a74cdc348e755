//! Fuzzing the terrain loaders: heightmap images (BMP, PNG), scans and presets. Each
//! target runs for `VW_FUZZ_SECS` (default 10) or `VW_FUZZ_CASES` executions (see
//! `vw_fuzz`); every input must load or give an error, never panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Cursor;
use std::path::Path;

use vw_fuzz::Fuzz;
use vw_terrain::{
    BitDepth, GrayImage, HeightRange, Heightmap, HeightmapStats, ImageGeometry, Scan, ScanConfig,
    TerrainError, TerrainPreset, TerrainSource,
};

fn geometry() -> ImageGeometry {
    ImageGeometry {
        extent: [3.1, 1.3],
        height_range: HeightRange { min: 0.0, max: 0.5 },
    }
}

fn encode(img: &image::DynamicImage, format: image::ImageFormat) -> Vec<u8> {
    let mut bytes = Vec::new();
    img.write_to(&mut Cursor::new(&mut bytes), format).unwrap();
    bytes
}

/// Small images of every kind the loader reads: 8-bit BMP and PNG, 16-bit PNG, colour.
fn image_seeds() -> Vec<Vec<u8>> {
    let gray = image::GrayImage::from_fn(12, 9, |x, y| image::Luma([(x * 19 + y * 7) as u8]));
    let deep = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(7, 5, |x, y| {
        image::Luma([(x * 9000 + y * 300) as u16])
    });
    let rgb = image::RgbImage::from_fn(5, 4, |x, y| image::Rgb([x as u8 * 50, y as u8 * 60, 7]));
    vec![
        encode(&gray.clone().into(), image::ImageFormat::Bmp),
        encode(&gray.into(), image::ImageFormat::Png),
        encode(&deep.into(), image::ImageFormat::Png),
        encode(&rgb.into(), image::ImageFormat::Png),
    ]
}

/// A 40 x 30 scan: floor 0, a rock field with no-data holes and a wall row on top.
fn synthetic_scan() -> GrayImage {
    let (w, h) = (40, 30);
    let mut px = vec![0u16; w * h];
    for r in 5..25 {
        for c in 10..34 {
            px[r * w + c] = if r == 5 {
                250
            } else if (r * 7 + c * 3) % 11 == 0 {
                0
            } else {
                60 + ((r * c) % 40) as u16
            };
        }
    }
    GrayImage::new(w, h, BitDepth::Eight, px).unwrap()
}

fn scan_seeds() -> Vec<Vec<u8>> {
    let img = synthetic_scan();
    let raw: Vec<u8> = img.pixels().iter().map(|&p| p as u8).collect();
    let luma = image::GrayImage::from_raw(40, 30, raw).unwrap();
    vec![
        encode(&luma.clone().into(), image::ImageFormat::Bmp),
        encode(&luma.into(), image::ImageFormat::Png),
    ]
}

/// What a loaded map must satisfy: finite heights and statistics.
fn check_map(map: &Heightmap) -> Result<(), TerrainError> {
    assert!(map.heights().iter().all(|h| h.is_finite()));
    let stats = HeightmapStats::of(map);
    assert!(stats.max >= stats.min, "{stats:?}");
    Ok(())
}

fn load_image(bytes: &[u8]) -> Result<(), TerrainError> {
    let img = GrayImage::decode(bytes, "fuzz.img")?;
    check_map(&img.to_heightmap(&geometry())?)
}

fn load_scan(bytes: &[u8], config: &ScanConfig) -> Result<(), TerrainError> {
    let img = GrayImage::decode(bytes, "fuzz.bmp")?;
    let scan = Scan::from_image(&img, config, "fuzz.bmp")?;
    check_map(scan.heightmap())?;
    check_map(&scan.rock_field()?)
}

/// A preset parses and validates or is refused; a scan source's reading config is then
/// applied to a small synthetic scan (the file it names is not read).
fn load_preset(bytes: &[u8]) -> Result<(), TerrainError> {
    let text = String::from_utf8_lossy(bytes);
    let preset = TerrainPreset::from_toml(&text, "fuzz.toml")?;
    let config = match &preset.source {
        TerrainSource::Scan { config, .. } => config,
        TerrainSource::ScanPatches { scan_config, .. } => scan_config,
        TerrainSource::RockField { .. } | TerrainSource::Image { .. } => return Ok(()),
    };
    // The synthetic scan is smaller than the testbed format the config may ask for.
    let config = ScanConfig {
        size: None,
        ..config.clone()
    };
    let scan = Scan::from_image(&synthetic_scan(), &config, "fuzz.toml")?;
    check_map(&scan.rock_field()?)
}

fn preset_seeds() -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets");
    let mut seeds: Vec<Vec<u8>> = TerrainPreset::builtin_names()
        .iter()
        .map(|n| std::fs::read(dir.join(format!("{n}.toml"))).unwrap())
        .collect();
    seeds.push(
        br#"name = "hand"
weight = 0.5
[source]
kind = "scan"
path = "terrain/testbed/scan_19.bmp"
crop_to_field = false
[source.config]
no_data_value = 0
field_min_coverage = 0.5
wall_margin = 0.25
wall_edge_zone = 0.15
fill_iterations = 20
field = { col = 10, row = 6, width = 24, height = 19 }
[source.config.geometry]
extent = [2.88, 2.88]
height_range = { min = 0.0, max = 1.33 }
"#
        .to_vec(),
    );
    seeds.push(
        br#"name = "img"
[source]
kind = "image"
path = "a.png"
geometry = { extent = [3.1, 1.3], height_range = { min = 0.0, max = 0.5 } }
"#
        .to_vec(),
    );
    seeds
}

#[test]
fn fuzz_heightmap_images() {
    Fuzz::single("terrain_image", image_seeds())
        .dict(&[
            "BM",
            "\u{89}PNG\r\n\u{1a}\n",
            "IHDR",
            "IDAT",
            "IEND",
            "PLTE",
            "tRNS",
        ])
        .run_bytes(load_image);
}

#[test]
fn fuzz_scans() {
    let config = ScanConfig {
        fill_iterations: 20,
        size: None,
        ..ScanConfig::default()
    };
    Fuzz::single("terrain_scan", scan_seeds())
        .dict(&["BM", "IHDR", "IDAT"])
        .run_bytes(|b| load_scan(b, &config));
}

#[test]
fn fuzz_presets() {
    Fuzz::single("terrain_preset", preset_seeds())
        .seed_words()
        .run_bytes(load_preset);
}

/// Found by `fuzz_presets` (a hang): a scan config asking for 10^18 fill sweeps ran for
/// ever; the count is now bounded.
#[test]
fn regression_a_huge_fill_iteration_count_is_an_error() {
    let text = "name = \"s\"\n[source]\nkind = \"scan\"\npath = \"s.bmp\"\n\
                [source.config]\nfill_iterations = 1000000000000000000\n";
    let err = load_preset(text.as_bytes()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid parameter `fill_iterations` = 1000000000000000000: must be at most 10000"
    );
}

/// Found by `fuzz_presets` (a panic, integer overflow): a wall margin of 9.2e18 m
/// overflowed the wall test's pixel threshold while detecting the rock field.
#[test]
fn regression_a_huge_wall_margin_detects_no_wall() {
    let text = "name = \"s\"\n[source]\nkind = \"scan\"\npath = \"s.bmp\"\n\
                [source.config]\nwall_margin = 9223372036854775807\n";
    load_preset(text.as_bytes()).unwrap();
}

/// Found by `fuzz_presets` (a panic, integer overflow): a configured rock field whose row
/// plus height overflows was checked against the image with a plain addition.
#[test]
fn regression_a_field_rectangle_past_usize_max_does_not_fit() {
    let text = "name = \"s\"\n[source]\nkind = \"scan\"\npath = \"s.bmp\"\n[source.config]\n\
                field = { col = 10, row = 18446744073709551615, width = 24, height = 19 }\n";
    let err = load_preset(text.as_bytes()).unwrap_err();
    assert!(err.to_string().contains("does not fit the image"), "{err}");
}
