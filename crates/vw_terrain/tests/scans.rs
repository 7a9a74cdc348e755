//! The real testbed scans: loading, no-data filling, rock-field cropping.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_terrain::{GrayImage, Scan, ScanSet, TerrainPreset, asset_dir};

#[test]
fn every_bundled_scan_loads_and_no_no_data_remains_in_its_field() {
    let set = ScanSet::testbed().unwrap();
    assert_eq!(set.files.len(), 13);
    for path in set.paths(&asset_dir()) {
        let raw = GrayImage::open(&path).unwrap();
        let scan = Scan::load(&path, &set.config).unwrap();
        let field = scan.field();
        // The field is a substantial part of the image (the testbed is ~1/3 of the scan).
        assert!(
            field.width >= 100 && field.height >= 100,
            "{}: {field:?}",
            path.display()
        );
        // Every pixel that held no data inside the field is reported as filled...
        let holes: Vec<(usize, usize)> = (0..field.height)
            .flat_map(|r| (0..field.width).map(move |c| (field.col + c, field.row + r)))
            .filter(|&(c, r)| raw.pixel(c, r) == Some(0))
            .collect();
        assert_eq!(scan.filled_pixels(), holes.as_slice(), "{}", path.display());
        // ...and the cropped field holds no floor-level (no-data) value any more.
        let map = scan.rock_field().unwrap();
        assert_eq!((map.nx(), map.ny()), (field.width, field.height));
        let floor = set.config.geometry.height_range.min;
        assert!(
            map.heights().iter().all(|&h| h > floor),
            "{}: a hole survived",
            path.display()
        );
        // One sample per pixel spanning 2.88 m edge to edge, as Chrono lays them (~8 mm).
        assert!((map.cell_size()[0] - 2.88 / 359.0).abs() < 1e-6);
    }
}

#[test]
fn valid_pixels_keep_their_measured_heights() {
    let set = ScanSet::testbed().unwrap();
    let path = asset_dir().join("terrain/testbed/scan_19.bmp");
    let raw = GrayImage::open(&path).unwrap();
    let scan = Scan::load(&path, &set.config).unwrap();
    let map = scan.heightmap();
    for &(c, r) in &[(10usize, 150usize), (200, 200), (300, 250)] {
        let p = raw.pixel(c, r).unwrap();
        if p == 0 {
            continue;
        }
        let h = map.get(c, map.ny() - 1 - r).unwrap();
        assert!((h - 1.33 * f32::from(p) / 255.0).abs() < 1e-6);
    }
}

#[test]
fn scan_based_presets_build() {
    let real = TerrainPreset::builtin("testbed_scan_19")
        .unwrap()
        .build(&asset_dir())
        .unwrap();
    assert!(real.stats().std_dev > 0.02);
    let tiled = TerrainPreset::builtin("scan_patches").unwrap();
    let map = tiled.build(&asset_dir()).unwrap();
    assert_eq!(map.extent(), [3.1, 1.3]);
    assert!(map.min() >= 0.0 && map.max() <= 0.5);
    assert!(
        map.stats().std_dev > 0.02,
        "patches carry the scan's relief"
    );
}
