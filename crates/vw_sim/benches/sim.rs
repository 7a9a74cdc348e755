//! Physics throughput of one simulated V4W: a control step (20 physics steps of 5 ms) on
//! flat ground and on the stage-4 boulder course, with each terrain collider.
//! Run: `cargo bench -p vw_sim --bench sim` (steps/s = 20 / time per iteration).

#![allow(clippy::expect_used)] // a benchmark without its terrain has nothing to measure

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use vw_sim::{DriveCommand, SimConfig, Simulator, TerrainShape, VehicleModel};
use vw_terrain::{Heightmap, Pose2, TerrainPreset, asset_dir};

fn control_step(c: &mut Criterion) {
    let stage4 = TerrainPreset::stage(4)
        .and_then(|p| p.build(&asset_dir()))
        .expect("stage 4 builds");
    let flat = Heightmap::with_cell_size([3.1, 1.3], 0.01, 0.0).expect("flat map");
    let model = VehicleModel::v4w().expect("bundled model");
    let mut group = c.benchmark_group("sim_control_step");
    let cfg = SimConfig::default();
    group.throughput(Throughput::Elements(cfg.substeps() as u64));
    for (name, map) in [("flat", &flat), ("stage4", &stage4)] {
        for shape in [TerrainShape::TriMesh, TerrainShape::HeightField] {
            let mut cfg = SimConfig::default();
            cfg.terrain.shape = shape;
            let mut sim = Simulator::new(map, model.clone(), cfg).expect("simulator");
            let start = Pose2::new(0.0, -0.45, 0.0);
            sim.spawn(start).expect("spawn");
            group.bench_function(format!("{name}/{shape:?}"), |b| {
                b.iter(|| {
                    // Circle on the course; start over when off it (rarely, untimed cost).
                    match sim.step(black_box(DriveCommand::new(0.6, 0.45))) {
                        Ok(s) if s.on_map => {}
                        _ => {
                            sim.spawn(start).expect("respawn");
                        }
                    }
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, control_step);
criterion_main!(benches);
