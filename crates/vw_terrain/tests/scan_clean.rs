//! Cleaning the real testbed scans: what is kept, what is excluded, and what bad scan
//! files do.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_terrain::{
    CleanConfig, CleanScan, Exclusion, PixelRect, ScanConfig, ScanSet, TerrainError, TerrainPreset,
    asset_dir,
};

/// The rocky interior of each bundled scan, marked by hand on the raw images
/// (`col0, row0, col1, row1`, image pixels, row 0 on top): where rocks are plainly
/// visible, walls, floor and smeared edges left out. The cleaning never sees these.
const ROCK: [(&str, [usize; 4]); 13] = [
    ("scan_01.bmp", [140, 115, 345, 250]),
    ("scan_02.bmp", [80, 115, 330, 265]),
    ("scan_03.bmp", [20, 95, 255, 235]),
    ("scan_04.bmp", [80, 165, 345, 305]),
    ("scan_05.bmp", [120, 110, 345, 255]),
    ("scan_06.bmp", [100, 115, 345, 265]),
    ("scan_07.bmp", [70, 130, 345, 275]),
    ("scan_08.bmp", [60, 135, 345, 280]),
    ("scan_09.bmp", [60, 130, 345, 275]),
    ("scan_10.bmp", [60, 140, 345, 305]),
    ("scan_11.bmp", [40, 145, 325, 305]),
    ("scan_12.bmp", [100, 75, 345, 230]),
    ("scan_19.bmp", [70, 145, 340, 280]),
];

fn rect([c0, r0, c1, r1]: [usize; 4]) -> PixelRect {
    PixelRect {
        col: c0,
        row: r0,
        width: c1 - c0,
        height: r1 - r0,
    }
}

#[test]
fn every_scan_keeps_most_of_its_rock_and_a_drivable_area() {
    let set = ScanSet::testbed().unwrap();
    for (file, path) in set.files.iter().zip(set.paths(&asset_dir())) {
        let (_, rock) = ROCK.iter().find(|(f, _)| f == file).unwrap();
        let scan = CleanScan::load(&path, &set.config, &set.clean).unwrap();
        let kept = scan.kept_fraction(rect(*rock));
        assert!(kept >= 0.7, "{file}: only {kept:.2} of the rock field kept");
        assert!(scan.kept_area() >= 1.5, "{file}: {} m^2", scan.kept_area());
        // The cropped map's mask is the classification, and only kept pixels are valid.
        let map = scan.rock_field().unwrap();
        let mask = map.mask().unwrap();
        assert_eq!(mask.valid_count(), scan.count(Exclusion::Kept), "{file}");
        assert!(map.heights().iter().all(|h| h.is_finite()));
    }
}

#[test]
fn scan_19s_walls_and_smooth_bands_are_excluded() {
    let path = asset_dir().join("terrain/testbed/scan_19.bmp");
    let scan = CleanScan::load(&path, &ScanConfig::default(), &CleanConfig::default()).unwrap();
    let why = scan.exclusions();
    let at = |c: usize, r: usize| why[r * 360 + c];
    // The wall streak along the top, the interpolated band below the field and the
    // smooth ramp on its left: none of it is kept.
    for (c, r) in [(150, 118), (150, 330), (8, 200), (300, 320)] {
        assert_ne!(at(c, r), Exclusion::Kept, "({c}, {r})");
    }
    // The middle of the rock field is.
    assert_eq!(at(200, 200), Exclusion::Kept);
}

#[test]
fn masked_scan_preset_is_off_the_map_where_excluded() {
    let map = TerrainPreset::builtin("testbed_scan_19")
        .unwrap()
        .build(&asset_dir())
        .unwrap();
    let mask = map.mask().expect("the real-scan preset is cleaned");
    let excluded = map.nx() * map.ny() - mask.valid_count();
    assert!(excluded > 0);
    let i = (0..map.nx() * map.ny())
        .find(|&i| !mask.is_valid(i))
        .unwrap();
    let [x, y] = map.sample_position(i % map.nx(), i / map.nx());
    assert!(!map.contains(x, y) && map.in_bounds(x, y));
}

fn bmp_bytes(w: u32, h: u32, pixel: impl Fn(u32, u32) -> u8) -> Vec<u8> {
    let img = image::GrayImage::from_fn(w, h, |c, r| image::Luma([pixel(c, r)]));
    let mut out = std::io::Cursor::new(Vec::new());
    image::DynamicImage::ImageLuma8(img)
        .write_to(&mut out, image::ImageFormat::Bmp)
        .unwrap();
    out.into_inner()
}

fn load(bytes: &[u8]) -> Result<CleanScan, TerrainError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scan.bmp");
    std::fs::write(&path, bytes).unwrap();
    CleanScan::load(&path, &ScanConfig::default(), &CleanConfig::default())
}

#[test]
fn bad_scans_are_clear_errors() {
    let wrong_size = load(&bmp_bytes(200, 360, |_, _| 80)).unwrap_err();
    assert!(
        wrong_size
            .to_string()
            .contains("200 x 360 px, expected 360 x 360"),
        "{wrong_size}"
    );
    let blank = load(&bmp_bytes(360, 360, |_, _| 0)).unwrap_err();
    assert!(
        blank
            .to_string()
            .contains("every pixel is the no-data value"),
        "{blank}"
    );
    // Data only in scattered specks: no covered rows, so no field.
    let specks = load(&bmp_bytes(360, 360, |c, r| {
        if c % 7 == 0 && r % 5 == 0 { 90 } else { 0 }
    }))
    .unwrap_err();
    assert!(
        matches!(specks, TerrainError::NoRockField { .. }),
        "{specks}"
    );
    // A field of perfectly flat data: no rock in it.
    let flat = load(&bmp_bytes(360, 360, |_, r| {
        if (100..260).contains(&r) { 90 } else { 0 }
    }))
    .unwrap_err();
    assert!(flat.to_string().contains("too flat for rock"), "{flat}");
    let mut truncated = std::fs::read(asset_dir().join("terrain/testbed/scan_19.bmp")).unwrap();
    truncated.truncate(truncated.len() / 2);
    let cut = load(&truncated).unwrap_err();
    assert!(matches!(cut, TerrainError::Decode { .. }), "{cut}");
}

#[test]
fn a_sixteen_bit_bmp_is_refused() {
    // A 360 x 360 BMP with 16-bit (RGB555) pixels: header by hand, pixel data zero.
    let (w, h) = (360u32, 360u32);
    let row = (w * 2).div_ceil(4) * 4;
    let data = row * h;
    let mut b = Vec::new();
    b.extend_from_slice(b"BM");
    b.extend_from_slice(&(54 + data).to_le_bytes());
    b.extend_from_slice(&[0; 4]);
    b.extend_from_slice(&54u32.to_le_bytes());
    b.extend_from_slice(&40u32.to_le_bytes());
    b.extend_from_slice(&w.to_le_bytes());
    b.extend_from_slice(&h.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&16u16.to_le_bytes());
    b.extend_from_slice(&[0; 24]);
    b.resize((54 + data) as usize, 0x42);
    let err = load(&b).unwrap_err();
    assert!(
        err.to_string()
            .contains("a 16-bit BMP; scans are 8-bit grayscale"),
        "{err}"
    );
}

#[test]
fn any_scan_file_works_through_a_scan_preset() {
    let dir = tempfile::tempdir().unwrap();
    let scan = dir.path().join("copy.bmp");
    std::fs::copy(asset_dir().join("terrain/testbed/scan_07.bmp"), &scan).unwrap();
    let text = format!(
        "name = \"mine\"\n[source]\nkind = \"scan\"\npath = \"{}\"\n",
        scan.display()
    );
    let map = TerrainPreset::from_toml(&text, "mine.toml")
        .unwrap()
        .build(&asset_dir())
        .unwrap();
    assert!(map.mask().is_some() && map.extent()[0] > 1.5);
}
