//! The 64 x 64 local crop: the per-step hot path of every environment.
//! Run: `cargo bench -p vw_terrain --bench crop`.

#![allow(clippy::expect_used)] // a benchmark without its terrain has nothing to measure

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vw_terrain::{CropConfig, CropSampler, Pose2, TerrainPreset, asset_dir};

fn crop(c: &mut Criterion) {
    let map = TerrainPreset::stage(4)
        .and_then(|p| p.build(&asset_dir()))
        .expect("stage 4 builds");
    let sampler = CropSampler::new(CropConfig::default()).expect("default crop config");
    let mut out = vec![0.0f32; sampler.len()];
    let mut group = c.benchmark_group("crop_64x64");
    // Whole crop on the map (heading along the course, centred).
    group.bench_function("interior", |b| {
        b.iter(|| sampler.sample_into(&map, black_box(Pose2::new(0.1, 0.0, 0.0)), 0.1, &mut out));
    });
    // The typical case on a 1.3 m wide course: a diagonal heading puts the corners off it.
    group.bench_function("diagonal", |b| {
        b.iter(|| sampler.sample_into(&map, black_box(Pose2::new(0.1, -0.05, 0.7)), 0.1, &mut out));
    });
    // Near the end of the course: half the crop off the map.
    group.bench_function("edge", |b| {
        b.iter(|| sampler.sample_into(&map, black_box(Pose2::new(1.4, 0.5, 2.0)), 0.1, &mut out));
    });
    group.finish();
}

criterion_group!(benches, crop);
criterion_main!(benches);
