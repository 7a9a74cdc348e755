//! `vw bench ...`: performance and fidelity measurements.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use rayon::prelude::*;
use serde::Serialize;
use vw_sim::scenario::{Scenario, StateDifference};
use vw_sim::{DriveCommand, SimConfig, Simulator, TerrainShape, VehicleModel};
use vw_terrain::{Heightmap, Pose2};

use crate::bench_clock::{Stopwatch, median};
use crate::sim::{SimOptions, load_terrain};

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Vehicle simulator: physics steps/s and real-time factor on flat and stage-4 terrain
    /// (one core), N vehicles on 1 vs 2 cores, and optionally the fidelity check and the
    /// speed/fidelity trade-off table.
    Sim(SimBenchArgs),
    /// RockCrawl-v0: env control steps/s (physics, control, crop, reward) for one env and
    /// for the vector env on all cores.
    Env(crate::bench_env::EnvBenchArgs),
    /// PPO: update throughput (samples/s through the optimiser), rollout and training
    /// steps/s, and one policy decision's latency (crop + encoder + MLP, one core).
    Ppo(crate::bench_ppo::PpoBenchArgs),
    /// Soak: a long vector-env run over every stage with random and learned actions,
    /// resident memory sampled per block, episode ends, faults and panics counted.
    Soak(crate::bench_soak::SoakArgs),
}

#[derive(Debug, Args)]
pub struct SimBenchArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Simulated seconds per timing run.
    #[arg(long, default_value_t = 10.0)]
    seconds: f32,
    /// Timing runs (the median is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Independent vehicles for the multi-core measurement.
    #[arg(long, default_value_t = 4)]
    vehicles: usize,
    /// Also run the fidelity check (these settings vs the gold model: 1 ms, 16 iterations).
    #[arg(long)]
    fidelity: bool,
    /// Also measure the speed/fidelity trade-off table (timestep, iterations, prediction
    /// distance, collider); implies the reference runs of --fidelity.
    #[arg(long)]
    tradeoff: bool,
    #[command(flatten)]
    sim: SimOptions,
}

pub fn run(cmd: BenchCommand, assets: &Path) -> Result<()> {
    match cmd {
        BenchCommand::Sim(a) => bench_sim(&a, assets),
        BenchCommand::Env(a) => crate::bench_env::run(&a, assets),
        BenchCommand::Ppo(a) => crate::bench_ppo::run(&a, assets),
        BenchCommand::Soak(a) => crate::bench_soak::run(&a, assets),
    }
}

#[derive(Debug, Clone, Serialize)]
struct Timing {
    terrain: String,
    physics_steps: u64,
    median_wall_s: f64,
    /// Median CPU seconds of the stepping thread (Linux), else the wall time.
    median_cpu_s: f64,
    /// Steps per CPU-second of one core (per wall second where CPU time is unavailable).
    physics_steps_per_s: f64,
    /// Steps per wall-clock second (lower than the above on a loaded machine).
    wall_physics_steps_per_s: f64,
    real_time_factor: f64,
}

#[derive(Debug, Clone, Serialize)]
struct Parallel {
    vehicles: usize,
    steps_per_vehicle: u64,
    one_core_steps_per_s: f64,
    two_core_steps_per_s: f64,
    scaling_2_cores: f64,
}

#[derive(Debug, Clone, Serialize)]
struct FidelityRow {
    scenario: String,
    position_error_m: f32,
    angle_error_deg: f32,
    pass: bool,
}

#[derive(Debug, Clone, Serialize)]
struct TradeoffRow {
    setting: String,
    physics_dt: f32,
    solver_iterations: usize,
    prediction_distance: f32,
    collider: String,
    wheel: String,
    collider_cell_m: Option<f32>,
    chassis_collider_cell_m: Option<f32>,
    stage4_steps_per_s: f64,
    real_time_factor: f64,
    max_position_error_m: f32,
    max_angle_error_deg: f32,
}

#[derive(Debug, Serialize)]
struct Report {
    /// Stage 4, one core, the config under test.
    physics_steps_per_s: f64,
    real_time_factor: f64,
    /// Stage 4, one core, the reference model (`SimConfig::reference`), same run.
    reference_real_time_factor: f64,
    /// `real_time_factor / reference_real_time_factor`.
    speedup: f64,
    scaling_2_cores: f64,
    physics_dt: f32,
    solver_iterations: usize,
    collider: String,
    flat: Timing,
    stage4: Timing,
    reference_stage4: Timing,
    parallel: Parallel,
    #[serde(skip_serializing_if = "Option::is_none")]
    fidelity: Option<Vec<FidelityRow>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tradeoff: Option<Vec<TradeoffRow>>,
}

/// The benchmark drive: from just below the map centre, 0.6 m/s at 0.45 rad of left
/// steering (a circle of about 0.65 m radius that stays on the 1.3 m wide course).
fn start_on(map: &Heightmap) -> Pose2 {
    let _ = map;
    Pose2::new(0.0, -0.45, 0.0)
}

const BENCH_SPEED: f32 = 0.6;
const BENCH_STEER: f32 = 0.45;

/// Drives `seconds` of the benchmark circle and times the physics (a vehicle stuck on
/// rocks keeps the solver just as busy).
fn time_drive(
    map: &Heightmap,
    model: &VehicleModel,
    cfg: &SimConfig,
    seconds: f32,
    repeats: usize,
    name: &str,
) -> Result<Timing> {
    let mut walls = Vec::new();
    let mut cpus = Vec::new();
    let n = (seconds / cfg.control_dt).round() as u64;
    let per_control = cfg.substeps() as u64;
    for _ in 0..repeats.max(1) {
        let mut sim = Simulator::new(map, model.clone(), *cfg)?;
        sim.spawn(start_on(map))?;
        let mut watch = Stopwatch::new();
        watch.resume();
        for _ in 0..n {
            let r = sim.step(DriveCommand::new(BENCH_SPEED, BENCH_STEER));
            // Off the course or faulted: start over (untimed), as an episode would.
            if !r.is_ok_and(|s| s.on_map) {
                watch.pause();
                sim.spawn(start_on(map))?;
                watch.resume();
            }
        }
        watch.pause();
        walls.push(watch.wall_s());
        cpus.push(watch.cpu_s().unwrap_or(watch.wall_s()));
    }
    let steps = n * per_control;
    let wall = median(&mut walls);
    let cpu = median(&mut cpus);
    let sps = steps as f64 / cpu.max(1e-9);
    Ok(Timing {
        terrain: name.to_string(),
        physics_steps: steps,
        median_wall_s: wall,
        median_cpu_s: cpu,
        physics_steps_per_s: sps,
        wall_physics_steps_per_s: steps as f64 / wall.max(1e-9),
        real_time_factor: sps * f64::from(cfg.physics_dt),
    })
}

fn time_parallel(
    map: &Heightmap,
    model: &VehicleModel,
    cfg: &SimConfig,
    vehicles: usize,
    seconds: f32,
) -> Result<Parallel> {
    let n_steps = (seconds / cfg.physics_dt).round() as u64;
    let run_on = |threads: usize| -> Result<f64> {
        let mut sims = (0..vehicles)
            .map(|i| {
                let mut sim = Simulator::new(map, model.clone(), *cfg)?;
                // Different starts along x so the vehicles do different work.
                let x = -1.0 + 2.0 * (i as f32 + 0.5) / vehicles as f32;
                sim.spawn(Pose2::new(x, -0.45, 0.0))?;
                sim.set_command(DriveCommand::new(BENCH_SPEED, BENCH_STEER))?;
                Ok(sim)
            })
            .collect::<Result<Vec<_>>>()?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .context("cannot build thread pool")?;
        let t0 = Instant::now();
        pool.install(|| {
            sims.par_iter_mut().for_each(|s| {
                // A fault ends that vehicle's run; the others go on.
                let _ = s.run_physics_steps(n_steps);
            });
        });
        let wall = t0.elapsed().as_secs_f64();
        let steps: u64 = sims.iter().map(Simulator::physics_steps).sum();
        Ok(steps as f64 / wall.max(1e-9))
    };
    let one = run_on(1)?;
    let two = run_on(2)?;
    Ok(Parallel {
        vehicles,
        steps_per_vehicle: n_steps,
        one_core_steps_per_s: one,
        two_core_steps_per_s: two,
        scaling_2_cores: two / one,
    })
}

/// The fidelity scenarios: straight on flat ground, a climbable step, a slope.
fn fidelity_scenarios(model: &VehicleModel) -> Result<Vec<Scenario>> {
    Ok(vec![
        Scenario::straight()?,
        Scenario::step(0.8 * model.wheel.radius)?,
        Scenario::slope(20.0)?,
    ])
}

/// The fidelity reference: the gold model (`SimConfig::gold`, the reference colliders at a
/// 1 ms step and 16 solver iterations), with `base`'s controller, fault and spawn settings.
fn reference_config(base: &SimConfig) -> SimConfig {
    let gold = SimConfig::gold();
    SimConfig {
        controller: base.controller,
        fault: base.fault,
        settle_time: base.settle_time,
        spawn_clearance: base.spawn_clearance,
        flip_tilt_deg: base.flip_tilt_deg,
        gravity: base.gravity,
        ..gold
    }
}

fn fidelity(
    model: &VehicleModel,
    cfg: &SimConfig,
    scenarios: &[Scenario],
    reference: &[vw_sim::VehicleState],
) -> Result<Vec<FidelityRow>> {
    scenarios
        .iter()
        .zip(reference)
        .map(|(sc, r)| {
            let out = sc.run(model, cfg)?;
            let d = StateDifference::between(out.end(), r);
            Ok(FidelityRow {
                scenario: sc.name.clone(),
                position_error_m: d.position,
                angle_error_deg: d.angle.to_degrees(),
                pass: d.position <= 0.02 && d.angle.to_degrees() <= 2.0,
            })
        })
        .collect()
}

fn bench_sim(a: &SimBenchArgs, assets: &Path) -> Result<()> {
    let model = a.sim.model()?;
    let cfg = a.sim.config()?;
    let flat = load_terrain("flat", assets)?;
    let stage4 = load_terrain("stage4", assets)?;
    let log = |s: &str| {
        if !a.json {
            eprintln!("{s}");
        }
    };
    log("timing flat ...");
    let t_flat = time_drive(&flat, &model, &cfg, a.seconds, a.repeats, "flat")?;
    log("timing stage4 ...");
    let t_s4 = time_drive(&stage4, &model, &cfg, a.seconds, a.repeats, "stage4")?;
    log("timing stage4, reference model ...");
    let t_ref = time_drive(
        &stage4,
        &model,
        &SimConfig::reference(),
        a.seconds,
        a.repeats,
        "stage4 (reference model)",
    )?;
    log("timing parallel ...");
    let par = time_parallel(&stage4, &model, &cfg, a.vehicles, a.seconds.min(5.0))?;
    let (fid, trade) = if a.fidelity || a.tradeoff {
        let (fid, trade) = fidelity_and_tradeoff(a, &model, &cfg, &stage4, &log)?;
        (Some(fid), trade)
    } else {
        (None, None)
    };
    let report = Report {
        physics_steps_per_s: t_s4.physics_steps_per_s,
        real_time_factor: t_s4.real_time_factor,
        reference_real_time_factor: t_ref.real_time_factor,
        speedup: t_s4.real_time_factor / t_ref.real_time_factor,
        scaling_2_cores: par.scaling_2_cores,
        physics_dt: cfg.physics_dt,
        solver_iterations: cfg.solver_iterations,
        collider: format!("{:?}", cfg.terrain.shape),
        flat: t_flat,
        stage4: t_s4,
        reference_stage4: t_ref,
        parallel: par,
        fidelity: fid,
        tradeoff: trade,
    };
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    print_report(a, &cfg, &report);
    Ok(())
}

/// The fidelity rows of `cfg` against the gold model (1 ms, 16 iterations), and with
/// `--tradeoff` the speed/fidelity table.
fn fidelity_and_tradeoff(
    a: &SimBenchArgs,
    model: &VehicleModel,
    cfg: &SimConfig,
    stage4: &Heightmap,
    log: &dyn Fn(&str),
) -> Result<(Vec<FidelityRow>, Option<Vec<TradeoffRow>>)> {
    log("fidelity: gold runs ...");
    let scenarios = fidelity_scenarios(model)?;
    let refc = reference_config(cfg);
    let reference = scenarios
        .iter()
        .map(|s| Ok(*s.run(model, &refc)?.end()))
        .collect::<Result<Vec<_>>>()?;
    let fid = fidelity(model, cfg, &scenarios, &reference)?;
    let trade = if a.tradeoff {
        Some(tradeoff(
            a, model, cfg, stage4, &scenarios, &reference, log,
        )?)
    } else {
        None
    };
    Ok((fid, trade))
}

fn print_report(a: &SimBenchArgs, cfg: &SimConfig, report: &Report) {
    println!(
        "simulator: dt {} ms, {} solver iterations, {:?} terrain collider",
        cfg.physics_dt * 1000.0,
        cfg.solver_iterations,
        cfg.terrain.shape
    );
    for t in [&report.flat, &report.stage4, &report.reference_stage4] {
        println!(
            "  {:<7} one core: {:>8.0} physics steps/s per CPU-second, {:>6.1}x real time \
             ({:.0} steps/s wall; {} steps, median of {})",
            t.terrain,
            t.physics_steps_per_s,
            t.real_time_factor,
            t.wall_physics_steps_per_s,
            t.physics_steps,
            a.repeats
        );
    }
    println!(
        "  stage4 real time, defaults / reference model: {:.2}x",
        report.speedup
    );
    let p = &report.parallel;
    println!(
        "  {} vehicles on stage4: 1 core {:.0} steps/s, 2 cores {:.0} steps/s, scaling {:.2}x",
        p.vehicles, p.one_core_steps_per_s, p.two_core_steps_per_s, p.scaling_2_cores
    );
    if let Some(f) = &report.fidelity {
        println!("fidelity vs gold (1 ms, 16 iterations, meshes), final state:");
        for r in f {
            println!(
                "  {:<10} {:>7.4} m  {:>6.3} deg  {}",
                r.scenario,
                r.position_error_m,
                r.angle_error_deg,
                if r.pass { "ok" } else { "OUTSIDE 2 cm / 2 deg" }
            );
        }
    }
    if let Some(rows) = &report.tradeoff {
        println!();
        println!(
            "| setting | dt (ms) | iterations | prediction (m) | collider | stage-4 steps/s | real time x | max pos. error (m) | max angle error (deg) |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        for r in rows {
            let grid = |c: Option<f32>| {
                c.map_or_else(|| "map".to_string(), |c| format!("{:.0} cm", c * 100.0))
            };
            let cell = format!(
                "(wheels {}, chassis {}), {} wheels",
                grid(r.collider_cell_m),
                grid(r.chassis_collider_cell_m.or(r.collider_cell_m)),
                r.wheel
            );
            println!(
                "| {} | {} | {} | {} | {} {} | {:.0} | {:.0} | {:.4} | {:.2} |",
                r.setting,
                r.physics_dt * 1000.0,
                r.solver_iterations,
                r.prediction_distance,
                r.collider,
                cell,
                r.stage4_steps_per_s,
                r.real_time_factor,
                r.max_position_error_m,
                r.max_angle_error_deg
            );
        }
    }
}

/// Variants of `cfg`, one setting changed each, timed on stage 4 and checked against the
/// reference runs.
fn tradeoff(
    a: &SimBenchArgs,
    model: &VehicleModel,
    cfg: &SimConfig,
    stage4: &Heightmap,
    scenarios: &[Scenario],
    reference: &[vw_sim::VehicleState],
    log: &dyn Fn(&str),
) -> Result<Vec<TradeoffRow>> {
    let with = |f: &dyn Fn(&mut SimConfig)| {
        let mut c = *cfg;
        f(&mut c);
        c
    };
    let variants: Vec<(&str, SimConfig)> = vec![
        ("default", *cfg),
        ("reference model", SimConfig::reference()),
        ("dt 5 ms", cfg.with_physics_dt(0.005)),
        ("dt 20 ms", cfg.with_physics_dt(0.02)),
        ("2 iterations", cfg.with_solver_iterations(2)),
        ("8 iterations", cfg.with_solver_iterations(8)),
        (
            "prediction 0.02 (rapier default)",
            cfg.with_prediction_distance(0.02),
        ),
        (
            "wheels on a triangle mesh",
            with(&|c| c.terrain.shape = TerrainShape::TriMesh),
        ),
        (
            "chassis on an 8 cm grid",
            with(&|c| c.terrain.chassis_cell_size = Some(0.08)),
        ),
        (
            "wheels on the map's 1 cm grid",
            with(&|c| c.terrain.cell_size = None),
        ),
        (
            "wheels on a 3 cm grid",
            with(&|c| c.terrain.cell_size = Some(0.03)),
        ),
    ];
    let mut cylinder = model.clone();
    cylinder.wheel.shape = vw_sim::WheelShape::Cylinder;
    let cylinder_cfg = with(&|c| c.terrain.shape = TerrainShape::TriMesh);
    let refc = reference_config(cfg);
    let cylinder_ref = scenarios
        .iter()
        .map(|s| Ok(*s.run(&cylinder, &refc)?.end()))
        .collect::<Result<Vec<_>>>()?;
    let variants = variants
        .into_iter()
        .map(|(n, c)| (n, c, model, reference, "ball"))
        .chain([(
            "cylinder wheels on a mesh (vs a cylinder reference)",
            cylinder_cfg,
            &cylinder,
            cylinder_ref.as_slice(),
            "cylinder",
        )]);
    let mut rows = Vec::new();
    for (name, c, m, r, wheel) in variants {
        log(&format!("trade-off: {name} ..."));
        let t = time_drive(stage4, m, &c, a.seconds, a.repeats, "stage4")?;
        let f = fidelity(m, &c, scenarios, r)?;
        rows.push(TradeoffRow {
            wheel: wheel.to_string(),
            setting: name.to_string(),
            physics_dt: c.physics_dt,
            solver_iterations: c.solver_iterations,
            prediction_distance: c.prediction_distance,
            collider: format!("{:?}", c.terrain.shape),
            collider_cell_m: c.terrain.cell_size,
            chassis_collider_cell_m: c.terrain.chassis_cell_size,
            stage4_steps_per_s: t.physics_steps_per_s,
            real_time_factor: t.real_time_factor,
            max_position_error_m: f.iter().map(|r| r.position_error_m).fold(0.0, f32::max),
            max_angle_error_deg: f.iter().map(|r| r.angle_error_deg).fold(0.0, f32::max),
        });
    }
    Ok(rows)
}
