//! Bad input gives a clear error, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Cursor;

use vw_terrain::{
    BitDepth, GrayImage, HeightRange, Heightmap, ImageGeometry, TerrainError, TerrainPreset,
    asset_dir, load_heightmap, save_heightmap,
};

fn geometry() -> ImageGeometry {
    ImageGeometry {
        extent: [3.1, 1.3],
        height_range: HeightRange { min: 0.0, max: 0.5 },
    }
}

fn write_bytes(name: &str, bytes: &[u8]) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    (dir, path)
}

fn valid_bmp() -> Vec<u8> {
    let img = image::GrayImage::from_fn(40, 30, |x, y| image::Luma([(x * 5 + y) as u8]));
    let mut bytes = Vec::new();
    img.write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Bmp)
        .unwrap();
    bytes
}

#[test]
fn missing_file_names_the_path() {
    let err = load_heightmap("/nonexistent/terrain.bmp", &geometry()).unwrap_err();
    assert!(matches!(err, TerrainError::Io { .. }));
    assert!(
        err.to_string().contains("/nonexistent/terrain.bmp"),
        "{err}"
    );
}

#[test]
fn truncated_bmp_is_a_decode_error() {
    let bytes = valid_bmp();
    for cut in [10, 54, bytes.len() / 2, bytes.len() - 1] {
        let (_d, path) = write_bytes("cut.bmp", &bytes[..cut]);
        let err = load_heightmap(&path, &geometry()).unwrap_err();
        assert!(
            matches!(err, TerrainError::Decode { .. }),
            "cut at {cut}: {err}"
        );
        assert!(err.to_string().contains("cut.bmp"));
    }
}

#[test]
fn zero_size_image_is_rejected() {
    // A BMP header that claims a 0 x 0 image.
    let mut bytes = valid_bmp();
    bytes[18..22].copy_from_slice(&0i32.to_le_bytes());
    bytes[22..26].copy_from_slice(&0i32.to_le_bytes());
    let (_d, path) = write_bytes("empty.bmp", &bytes);
    let err = load_heightmap(&path, &geometry()).unwrap_err();
    assert!(
        matches!(
            err,
            TerrainError::Decode { .. } | TerrainError::GridTooSmall { .. }
        ),
        "{err}"
    );
    assert!(
        GrayImage::new(0, 0, BitDepth::Eight, vec![])
            .and_then(|i| i.to_heightmap(&geometry()))
            .is_err()
    );
}

#[test]
fn non_image_bytes_are_a_decode_error() {
    let (_d, path) = write_bytes(
        "notes.bmp",
        b"this is not an image, just some text pretending to be one",
    );
    assert!(matches!(
        load_heightmap(&path, &geometry()).unwrap_err(),
        TerrainError::Decode { .. }
    ));
    let (_d, path) = write_bytes("empty_file.png", b"");
    assert!(matches!(
        load_heightmap(&path, &geometry()).unwrap_err(),
        TerrainError::Decode { .. }
    ));
}

#[test]
fn one_pixel_image_is_too_small() {
    let img = image::GrayImage::from_pixel(1, 1, image::Luma([7]));
    let mut bytes = Vec::new();
    img.write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png)
        .unwrap();
    let (_d, path) = write_bytes("dot.png", &bytes);
    let err = load_heightmap(&path, &geometry()).unwrap_err();
    assert!(
        matches!(err, TerrainError::GridTooSmall { nx: 1, ny: 1 }),
        "{err}"
    );
}

#[test]
fn nan_or_negative_extent_is_rejected() {
    let (_d, path) = write_bytes("ok.bmp", &valid_bmp());
    for extent in [
        [f32::NAN, 1.3],
        [3.1, -1.0],
        [0.0, 1.0],
        [f32::INFINITY, 1.0],
    ] {
        let g = ImageGeometry {
            extent,
            ..geometry()
        };
        let err = load_heightmap(&path, &g).unwrap_err();
        assert!(
            matches!(err, TerrainError::InvalidExtent { .. }),
            "{extent:?}: {err}"
        );
    }
}

#[test]
fn inverted_or_nan_height_range_is_rejected() {
    let (_d, path) = write_bytes("ok.bmp", &valid_bmp());
    for (min, max) in [(0.5, 0.0), (0.2, 0.2), (f32::NAN, 1.0)] {
        let g = ImageGeometry {
            height_range: HeightRange { min, max },
            ..geometry()
        };
        assert!(matches!(
            load_heightmap(&path, &g).unwrap_err(),
            TerrainError::InvalidHeightRange { .. }
        ));
    }
    let map = Heightmap::flat(4, 4, [1.0, 1.0], 0.0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    assert!(
        save_heightmap(
            &map,
            dir.path().join("x.png"),
            HeightRange { min: 1.0, max: 0.0 },
            None
        )
        .is_err()
    );
}

#[test]
fn sixteen_bit_bmp_and_unknown_extensions_are_refused_on_save() {
    let map = Heightmap::flat(4, 4, [1.0, 1.0], 0.0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let range = HeightRange { min: 0.0, max: 1.0 };
    let err = save_heightmap(
        &map,
        dir.path().join("x.bmp"),
        range,
        Some(BitDepth::Sixteen),
    )
    .unwrap_err();
    assert!(matches!(err, TerrainError::UnsupportedFormat { .. }));
    assert!(save_heightmap(&map, dir.path().join("x.tiff"), range, None).is_err());
    assert!(save_heightmap(&map, dir.path().join("no/such/dir/x.png"), range, None).is_err());
}

#[test]
fn malformed_presets_are_clear_errors() {
    let err = TerrainPreset::from_toml("name = \"x\"\n[source]\nkind = \"volcano\"\n", "inline")
        .unwrap_err();
    assert!(
        matches!(err, TerrainError::PresetParse { .. }) && err.to_string().contains("inline"),
        "{err}"
    );
    let nan = "name = \"x\"\n[source]\nkind = \"rock_field\"\n[source.config]\nmax_height = nan\n";
    assert!(matches!(
        TerrainPreset::from_toml(nan, "nan").unwrap_err(),
        TerrainError::InvalidParameter { .. }
    ));
    let typo = "name = \"x\"\n[source]\nkind = \"rock_field\"\n[source.config]\nrock_cuont = 3\n";
    assert!(
        TerrainPreset::from_toml(typo, "typo")
            .unwrap_err()
            .to_string()
            .contains("rock_cuont")
    );
    let weight = "name = \"x\"\nweight = 2.0\n[source]\nkind = \"rock_field\"\n";
    assert!(TerrainPreset::from_toml(weight, "w").is_err());
    assert!(matches!(
        TerrainPreset::builtin("stage9").unwrap_err(),
        TerrainError::UnknownPreset { .. }
    ));
    let missing = "name = \"x\"\n[source]\nkind = \"scan\"\npath = \"nowhere/scan.bmp\"\n";
    let p = TerrainPreset::from_toml(missing, "m").unwrap();
    assert!(matches!(
        p.build(&asset_dir()).unwrap_err(),
        TerrainError::Io { .. }
    ));
}
