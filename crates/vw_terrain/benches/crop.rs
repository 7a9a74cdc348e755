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
    // Inside the map (fast path), at a heading that is not grid-aligned.
    group.bench_function("inside", |b| {
        b.iter(|| sampler.sample_into(&map, black_box(Pose2::new(0.1, -0.05, 0.7)), 0.1, &mut out));
    });
    // Straddling the edge (per-cell checks).
    group.bench_function("edge", |b| {
        b.iter(|| sampler.sample_into(&map, black_box(Pose2::new(1.4, 0.5, 2.0)), 0.1, &mut out));
    });
    group.finish();
}

criterion_group!(benches, crop);
criterion_main!(benches);
