//! Fault-containment soak: random-action episodes on a curriculum stage, counting faults,
//! roll-overs and map exits. Run:
//! `cargo run --release -p vw_sim --example robustness -- [STAGE] [EPISODES] [COLLIDER_CELL_M]`.

use vw_sim::{DriveCommand, SimConfig, SimError, Simulator, VehicleModel};
use vw_terrain::{Pose2, TerrainPreset};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let stage: usize = args.next().map_or(Ok(4), |s| s.parse())?;
    let episodes: usize = args.next().map_or(Ok(60), |s| s.parse())?;
    let map = TerrainPreset::stage(stage)?.build(&vw_terrain::asset_dir())?;
    let mut cfg = SimConfig::default();
    if let Some(cell) = args.next() {
        let cell: f32 = cell.parse()?;
        cfg.terrain.cell_size = (cell > 0.0).then_some(cell);
    }
    let mut sim = Simulator::new(&map, VehicleModel::v4w()?, cfg)?;
    // xorshift64: a fixed, dependency-free action sequence.
    let mut seed = 12345u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % 10_000) as f32 / 10_000.0
    };
    let (mut faults, mut flips, mut off, mut steps) = (0, 0, 0, 0u64);
    let t0 = std::time::Instant::now();
    for episode in 0..episodes {
        let start = Pose2::new(
            -1.2 + 2.4 * uniform(),
            -0.4 + 0.8 * uniform(),
            std::f32::consts::TAU * uniform(),
        );
        sim.spawn(start)?;
        for k in 0..150 {
            let cmd = DriveCommand::from_normalized(
                2.0 * uniform() - 1.0,
                2.0 * uniform() - 1.0,
                sim.model(),
            )?;
            match sim.step(cmd) {
                Ok(s) if !s.on_map => {
                    off += 1;
                    break;
                }
                Ok(s) if s.flipped => {
                    flips += 1;
                    break;
                }
                Ok(_) => {}
                Err(SimError::Fault(f)) => {
                    faults += 1;
                    println!("episode {episode}, control step {k}: {f}");
                    break;
                }
                Err(e) => return Err(e.into()),
            }
        }
        steps += sim.physics_steps();
    }
    println!(
        "stage {stage}: {episodes} episodes, {faults} faults, {flips} roll-overs, {off} left the map; \
         {steps} physics steps, {:.0} steps/s (spawns included)",
        steps as f64 / t0.elapsed().as_secs_f64()
    );
    Ok(())
}
