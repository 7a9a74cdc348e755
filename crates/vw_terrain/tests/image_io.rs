//! BMP / PNG16 round trips and the pixel-to-height mapping.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_terrain::{
    BitDepth, GrayImage, HeightRange, Heightmap, ImageGeometry, load_heightmap, save_heightmap,
};

fn geometry(min: f32, max: f32) -> ImageGeometry {
    ImageGeometry {
        extent: [3.1, 1.3],
        height_range: HeightRange { min, max },
    }
}

/// A smooth test surface spanning exactly `[lo, hi]`.
fn surface(lo: f32, hi: f32) -> Heightmap {
    Heightmap::from_fn(97, 41, [3.1, 1.3], |x, y| {
        let t = 0.5 + 0.5 * ((x * 2.3).sin() * (y * 4.1).cos());
        lo + (hi - lo) * t
    })
    .unwrap()
}

/// Saves `surface(lo, hi)` as `file`, loads it back, and returns the worst height error
/// and the bit depth the file was read with.
fn round_trip(file: &str, lo: f32, hi: f32) -> (f32, BitDepth) {
    let map = surface(lo, hi);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(file);
    save_heightmap(&map, &path, HeightRange { min: lo, max: hi }, None).unwrap();
    let back = load_heightmap(&path, &geometry(lo, hi)).unwrap();
    assert!(map.same_grid(&back));
    let worst = map
        .heights()
        .iter()
        .zip(back.heights())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    (worst, GrayImage::open(&path).unwrap().depth())
}

#[test]
fn bmp_round_trip_is_within_8_bit_quantisation() {
    let (worst, depth) = round_trip("map.bmp", -0.1, 0.5);
    let half_step = 0.5 * 0.6 / 255.0;
    assert!(
        worst <= half_step + 1e-6,
        "worst error {worst} > half a quantisation step {half_step}"
    );
    // The image crate reads 8-bit BMP as paletted RGB: we must still see 8-bit gray.
    assert_eq!(depth, BitDepth::Eight);
}

#[test]
fn png16_round_trip_is_within_16_bit_quantisation() {
    let (worst, depth) = round_trip("map.png", 0.0, 1.33);
    let half_step = 0.5 * 1.33 / 65535.0;
    assert!(
        worst <= half_step + 1e-6,
        "worst error {worst} > half a quantisation step {half_step}"
    );
    assert_eq!(depth, BitDepth::Sixteen);
}

#[test]
fn darkest_and_lightest_pixels_map_exactly_to_the_range_ends() {
    // 3 x 2 image: black, mid, white / white, mid, black (top row first).
    let img = GrayImage::new(3, 2, BitDepth::Eight, vec![0, 128, 255, 255, 128, 0]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ends.bmp");
    img.save(&path).unwrap();
    let map = load_heightmap(
        &path,
        &ImageGeometry {
            extent: [2.0, 1.0],
            height_range: HeightRange {
                min: -0.2,
                max: 1.33,
            },
        },
    )
    .unwrap();
    // Top image row is the map's maximum-y row; left column its minimum x.
    assert_eq!(map.height_at(-1.0, 0.5), Some(-0.2));
    assert_eq!(map.height_at(1.0, 0.5), Some(1.33));
    assert_eq!(map.height_at(-1.0, -0.5), Some(1.33));
    assert_eq!(map.height_at(1.0, -0.5), Some(-0.2));
    let mid = map.height_at(0.0, 0.5).unwrap();
    assert!((mid - (-0.2 + 1.53 * 128.0 / 255.0)).abs() < 1e-6);
    assert_eq!(map.extent(), [2.0, 1.0]);
}

#[test]
fn bundled_bmp_pixels_survive_decoding_unchanged() {
    // Gray-palette BMP -> RGB -> luma must give back the stored byte values exactly.
    let path = vw_terrain::asset_dir().join("terrain/testbed/scan_19.bmp");
    let img = GrayImage::open(&path).unwrap();
    assert_eq!((img.width(), img.height()), (360, 360));
    let raw = std::fs::read(&path).unwrap();
    let offset = u32::from_le_bytes(raw[10..14].try_into().unwrap()) as usize;
    // BMP rows are stored bottom-up: file row 0 is the image's last row.
    for row in [0usize, 100, 359] {
        let file_row = &raw[offset + (359 - row) * 360..offset + (360 - row) * 360];
        let decoded: Vec<u16> = (0..360).map(|c| img.pixel(c, row).unwrap()).collect();
        assert!(file_row.iter().map(|&b| u16::from(b)).eq(decoded));
    }
}
