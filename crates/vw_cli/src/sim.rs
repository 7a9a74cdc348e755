//! `vw sim ...`: drive the simulated V4W on a terrain.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use serde::Serialize;
use vw_record::{DriveRecorder, EpisodeMeta};
use vw_sim::{
    CommandScript, Corner, SimConfig, SimError, Simulator, TerrainShape, VehicleModel, VehicleState,
};
use vw_terrain::{Heightmap, Pose2, TerrainPreset};
use vw_viz::{Overlay, ReliefFigure};

#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Drive a command script on a terrain (until it ends, the vehicle leaves the map or
    /// the physics faults); write the trajectory (CSV, JSON summary) and a PNG of it over
    /// the terrain.
    Drive(DriveArgs),
    /// Print a vehicle model with its derived quantities (mass, CG height, tip angle).
    Model(ModelArgs),
}

/// Options shared by everything that builds a simulator.
#[derive(Debug, Args, Clone)]
pub struct SimOptions {
    /// Vehicle model TOML (default: the bundled V4W, assets/vehicles/v4w.toml).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Simulator config TOML (fields of `vw_sim::SimConfig`; missing ones default).
    #[arg(long, conflicts_with = "profile")]
    pub config: Option<PathBuf>,
    /// Simulator profile: converged (the default), reference (the old default), fast or
    /// gold (the converged model, about 7x the reference's cost).
    #[arg(long)]
    pub profile: Option<vw_sim::SimProfile>,
    /// Override the physics step (s).
    #[arg(long)]
    pub physics_dt: Option<f32>,
    /// Override the solver iterations.
    #[arg(long)]
    pub solver_iterations: Option<usize>,
    /// Override the terrain collider: heightfield, trimesh or surface.
    #[arg(long)]
    pub collider: Option<TerrainShape>,
    /// Override the terrain collider's grid spacing (m); 0 = the map's own grid.
    #[arg(long)]
    pub collider_cell: Option<f32>,
}

impl SimOptions {
    pub fn model(&self) -> Result<VehicleModel> {
        Ok(match &self.model {
            Some(p) => VehicleModel::from_file(p)?,
            None => VehicleModel::v4w()?,
        })
    }

    pub fn config(&self) -> Result<SimConfig> {
        let mut cfg = match &self.config {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("cannot read {}", p.display()))?;
                toml::from_str(&text).with_context(|| format!("cannot parse {}", p.display()))?
            }
            None => SimConfig::profile(self.profile.unwrap_or_default()),
        };
        if let Some(dt) = self.physics_dt {
            cfg.physics_dt = dt;
        }
        if let Some(n) = self.solver_iterations {
            cfg.solver_iterations = n;
        }
        if let Some(c) = self.collider {
            cfg.terrain.shape = c;
        }
        if let Some(c) = self.collider_cell {
            cfg.terrain.cell_size = (c > 0.0).then_some(c);
        }
        cfg.validate()?;
        Ok(cfg)
    }
}

#[derive(Debug, Args)]
pub struct DriveArgs {
    /// Terrain: `flat`, a built-in preset (stage1..stage4, see `vw terrain list`) or a
    /// preset TOML file.
    #[arg(long, default_value = "stage4")]
    terrain: String,
    /// Command script: a built-in (straight, slalom, circle, crawl, stop_and_go) or a file
    /// of `duration_s speed_mps steering_deg` lines.
    #[arg(long, default_value = "crawl")]
    commands: String,
    /// Start pose `X,Y,YAW_DEG` (default: 0.35 m in from the map's -x edge, facing +x).
    #[arg(long, allow_hyphen_values = true)]
    start: Option<String>,
    /// Output directory.
    #[arg(long, default_value = "runs/sim")]
    out: PathBuf,
    /// Also write the drive as a rerun recording, `--out/drive.rrd` (needs Python with the
    /// pinned rerun-sdk; see the README).
    #[arg(long)]
    record: bool,
    /// Also write an animated top-down replay, `--out/drive.gif`.
    #[arg(long)]
    gif: bool,
    #[command(flatten)]
    sim: SimOptions,
}

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Vehicle model TOML (default: the bundled V4W).
    #[arg(long)]
    model: Option<PathBuf>,
}

pub fn run(cmd: SimCommand, assets: &Path) -> Result<()> {
    match cmd {
        SimCommand::Drive(a) => drive(&a, assets),
        SimCommand::Model(a) => model(&a),
    }
}

/// A terrain by name: `flat` (3.1 x 1.3 m, 1 cm), a built-in preset, or a preset file.
pub fn load_terrain(spec: &str, assets: &Path) -> Result<Heightmap> {
    if spec == "flat" {
        return Ok(Heightmap::with_cell_size([3.1, 1.3], 0.01, 0.0)?);
    }
    let preset = if TerrainPreset::builtin_names().contains(&spec) {
        TerrainPreset::builtin(spec)?
    } else if Path::new(spec).exists() {
        TerrainPreset::from_file(spec)?
    } else {
        bail!(
            "unknown terrain {spec:?}: use flat, a built-in preset ({}) or a preset file",
            TerrainPreset::builtin_names().join(", ")
        );
    };
    Ok(preset.build(assets)?)
}

fn parse_start(spec: Option<&str>, map: &Heightmap) -> Result<Pose2> {
    let Some(s) = spec else {
        return Ok(Pose2::new(map.min_corner()[0] + 0.35, 0.0, 0.0));
    };
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--start {s:?}: expected X,Y,YAW_DEG"))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        bail!("--start {s:?}: expected three finite numbers X,Y,YAW_DEG");
    }
    Ok(Pose2::new(v[0], v[1], v[2].to_radians()))
}

#[derive(Debug, Serialize)]
struct DriveSummary {
    terrain: String,
    commands: String,
    start: [f32; 3],
    end: [f32; 3],
    distance_m: f32,
    sim_time_s: f64,
    physics_steps: u64,
    wall_s: f64,
    real_time_factor: f64,
    max_abs_roll_deg: f32,
    max_abs_pitch_deg: f32,
    flipped: bool,
    left_map: bool,
    fault: Option<String>,
}

/// What a recorded drive is (the vehicle's shape and control step come from the sim).
fn drive_meta(a: &DriveArgs, start: &VehicleState) -> EpisodeMeta {
    EpisodeMeta {
        source: "sim".into(),
        approach: a.commands.clone(),
        start: [start.position[0], start.position[1], start.yaw],
        ..vw_record::trial_meta(&vw_eval::TrialKey {
            approach: a.commands.clone(),
            stage: 0,
            index: 0,
            repeat: 0,
            seed: 0,
        })
    }
}

/// What a drive produced: every state (the settled start first), the commands that led
/// to them, the fault that ended it (if one did) and its wall time.
struct Drive {
    states: Vec<VehicleState>,
    commands: Vec<vw_sim::DriveCommand>,
    fault: Option<String>,
    wall_s: f64,
}

fn drive(a: &DriveArgs, assets: &Path) -> Result<()> {
    let map = load_terrain(&a.terrain, assets)?;
    let script = CommandScript::preset_or_file(&a.commands)?;
    let cfg = a.sim.config()?;
    let mut sim = Simulator::new(&map, a.sim.model()?, cfg)?;
    let start = sim.spawn(parse_start(a.start.as_deref(), &map)?)?;
    let mut recorder = (a.record || a.gif)
        .then(|| DriveRecorder::new(drive_meta(a, &start), &sim, &start))
        .transpose()?;
    let run = drive_script(&mut sim, &script, cfg.control_dt, start, recorder.as_mut())?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let end = run.states.last().unwrap_or(&start);
    if let Some(r) = recorder {
        let how = match (&run.fault, end.flipped, end.on_map) {
            (Some(f), _, _) => format!("fault: {f}"),
            (None, true, _) => "rolled_over".into(),
            (None, false, false) => "off_map".into(),
            (None, false, true) => "script_end".into(),
        };
        let outputs = crate::record::Outputs {
            rrd: a.record,
            gif: a.gif,
            gif_stride: 1,
            keep_episode: false,
        };
        for f in crate::record::write_outputs(&r.finish(&how), &a.out, "drive", &outputs)? {
            println!("wrote {}", f.display());
        }
    }
    let csv = a.out.join("trajectory.csv");
    write_csv(&csv, &run.states, &run.commands)?;
    let summary = summarize(a, &sim, &start, end, &run);
    let png = a.out.join("trajectory.png");
    trajectory_png(&png, &map, a, &run.states, &start, end)?;
    let json = a.out.join("summary.json");
    std::fs::write(&json, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write {}", json.display()))?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    println!(
        "wrote {}, {}, {}",
        csv.display(),
        png.display(),
        json.display()
    );
    Ok(())
}

/// Steps `script` from `start` until it ends, the vehicle leaves the map or the physics
/// faults, feeding `recorder` on the way.
fn drive_script(
    sim: &mut Simulator,
    script: &CommandScript,
    control_dt: f32,
    start: VehicleState,
    mut recorder: Option<&mut DriveRecorder>,
) -> Result<Drive> {
    let mut states = vec![start];
    let t0 = std::time::Instant::now();
    let mut fault = None;
    let mut commands = Vec::new();
    for cmd in script.control_steps(control_dt) {
        match sim.step(cmd) {
            Ok(s) => {
                commands.push(cmd);
                states.push(s);
                if let Some(r) = recorder.as_mut() {
                    r.step(sim, [cmd.speed, cmd.steering], &s)?;
                }
                // Off the course the vehicle only falls: end the drive there.
                if !s.on_map {
                    break;
                }
            }
            Err(SimError::Fault(f)) => {
                fault = Some(f.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(Drive {
        states,
        commands,
        fault,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The drive's `summary.json`.
fn summarize(
    a: &DriveArgs,
    sim: &Simulator,
    start: &VehicleState,
    end: &VehicleState,
    run: &Drive,
) -> DriveSummary {
    let states = &run.states;
    let distance: f32 = states
        .windows(2)
        .map(|w| {
            ((w[1].position[0] - w[0].position[0]).powi(2)
                + (w[1].position[1] - w[0].position[1]).powi(2))
            .sqrt()
        })
        .sum();
    let max_abs_deg = |f: fn(&VehicleState) -> f32| {
        states
            .iter()
            .map(|s| f(s).abs())
            .fold(0.0, f32::max)
            .to_degrees()
    };
    DriveSummary {
        terrain: a.terrain.clone(),
        commands: a.commands.clone(),
        start: [start.position[0], start.position[1], start.yaw.to_degrees()],
        end: [end.position[0], end.position[1], end.yaw.to_degrees()],
        distance_m: distance,
        sim_time_s: sim.time(),
        physics_steps: sim.physics_steps(),
        wall_s: run.wall_s,
        real_time_factor: sim.time() / run.wall_s.max(1e-9),
        max_abs_roll_deg: max_abs_deg(|s| s.roll),
        max_abs_pitch_deg: max_abs_deg(|s| s.pitch),
        flipped: states.iter().any(|s| s.flipped),
        left_map: states.iter().any(|s| !s.on_map),
        fault: run.fault.clone(),
    }
}

/// The chassis path over the terrain's relief, start and end marked.
fn trajectory_png(
    path: &Path,
    map: &Heightmap,
    a: &DriveArgs,
    states: &[VehicleState],
    start: &VehicleState,
    end: &VehicleState,
) -> Result<()> {
    let points: Vec<(f32, f32)> = states
        .iter()
        .map(|s| (s.position[0], s.position[1]))
        .collect();
    ReliefFigure::new(map)
        .title(format!("vw sim drive: {} on {}", a.commands, a.terrain))
        .overlay(Overlay::Path {
            points,
            rgb: [230, 30, 30],
            label: "chassis path".into(),
        })
        .overlay(Overlay::Circle {
            at: (start.position[0], start.position[1]),
            radius: 0.05,
            rgb: [255, 255, 255],
            label: "start".into(),
        })
        .overlay(Overlay::Circle {
            at: (end.position[0], end.position[1]),
            radius: 0.05,
            rgb: [20, 20, 20],
            label: "end".into(),
        })
        .save_png(path)?;
    Ok(())
}

fn write_csv(
    path: &Path,
    states: &[VehicleState],
    commands: &[vw_sim::DriveCommand],
) -> Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    let mut header = String::from(
        "t,x,y,z,qx,qy,qz,qw,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,speed,steering,cmd_speed,cmd_steering",
    );
    for c in Corner::ALL {
        header.push_str(&format!(",contact_{}", c.short_name()));
    }
    for c in Corner::ALL {
        header.push_str(&format!(",wheel_speed_{}", c.short_name()));
    }
    header.push_str(",tilt,flipped");
    writeln!(f, "{header}")?;
    for (i, s) in states.iter().enumerate() {
        // Row i is the state after command i-1 (row 0: the settled start).
        let cmd = if i == 0 { None } else { commands.get(i - 1) };
        let mut row = format!("{:.3}", s.time);
        for v in s
            .position
            .iter()
            .chain(&s.orientation)
            .chain(&[s.roll, s.pitch, s.yaw])
            .chain(&s.linear_velocity)
            .chain(&s.angular_velocity)
            .chain(&[s.speed, s.steering])
        {
            row.push_str(&format!(",{v:.6}"));
        }
        let (cs, ct) = cmd.map_or((0.0, 0.0), |c| (c.speed, c.steering));
        row.push_str(&format!(",{cs:.4},{ct:.4}"));
        for c in s.wheel_contacts {
            row.push_str(if c { ",1" } else { ",0" });
        }
        for w in s.wheel_speeds {
            row.push_str(&format!(",{w:.4}"));
        }
        row.push_str(&format!(",{:.6},{}", s.tilt, u8::from(s.flipped)));
        writeln!(f, "{row}")?;
    }
    f.flush()?;
    Ok(())
}

fn model(a: &ModelArgs) -> Result<()> {
    let m = match &a.model {
        Some(p) => VehicleModel::from_file(p)?,
        None => VehicleModel::v4w()?,
    };
    print!("{}", m.to_toml()?);
    let [sag_f, sag_r] = m.static_sag();
    println!();
    println!("# derived");
    println!("# total mass        {:.3} kg", m.total_mass());
    println!("# CG height at rest {:.4} m", m.cg_height());
    println!(
        "# static sag        front {:.4} m, rear {:.4} m",
        sag_f, sag_r
    );
    println!(
        "# side tip angle    {:.2} deg (atan((track/2)/cg))",
        m.static_side_tip_angle().to_degrees()
    );
    Ok(())
}
