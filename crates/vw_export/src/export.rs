//! `export_policy`: a trained end-to-end policy directory -> `policy.onnx` + `policy.toml`,
//! checked against the Rust policy before anything is written.

use std::f32::consts::PI;
use std::path::{Path, PathBuf};

use burn::tensor::Device;
use prost::Message;
use serde::Deserialize;
use vw_env::{EnvConfig, Observation};
use vw_policy::{ActionPrior, Agent, load_policy_checkpoint};
use vw_terrain::OffMap;

use crate::error::{ExportError, Result};
use crate::graph::{ACTION, PolicyGraph};
use crate::params::{ActionParams, CropParams, DeployParams, FORMAT, SourceParams, VERSION};
use crate::runtime::OnnxPolicy;
use crate::weights::{EncoderWeights, NormWeights, actor};

/// The graph file written into the output directory.
pub const ONNX_FILE: &str = "policy.onnx";
/// The deployment parameters written beside it.
pub const PARAMS_FILE: &str = "policy.toml";
/// Largest difference between the graph's and the Rust policy's action components that
/// the export's own check accepts.
pub const TOLERANCE: f32 = 1e-4;
/// Synthetic observations the export's own check runs through both.
const CHECK_SAMPLES: usize = 32;

/// What an export wrote.
#[derive(Debug, Clone)]
pub struct Exported {
    /// The graph.
    pub onnx: PathBuf,
    /// The parameters.
    pub params: PathBuf,
    /// Size of the graph file.
    pub onnx_bytes: usize,
    /// Largest action difference between tract and the Rust policy in the check.
    pub check_error: f32,
    /// Observations the check ran.
    pub check_samples: usize,
}

/// [`vw_files::write_atomic`], its error as an [`ExportError`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    vw_files::write_atomic(path, bytes).map_err(|e| ExportError::io(e.action, &e.path, e.source))
}

/// The `[env]` table of the policy's run config.
#[derive(Debug, Deserialize)]
struct RunEnv {
    #[serde(default)]
    env: EnvConfig,
}

/// The environment settings (crop, vehicle, control period) of the policy in `dir`: its
/// run config's `[env]` table, the defaults where it has none.
pub fn policy_env(dir: &Path) -> Result<EnvConfig> {
    // The full run config (`resolved_config.toml`, or `config.toml` before version 4)
    // also holds the trainer's tables; only `[env]` is read here.
    let (path, table) = vw_policy::policy_dir::read_run_table(dir)?;
    let env = table.get("env").cloned().map(|e| {
        let mut t = toml::Table::new();
        t.insert("env".into(), e);
        t
    });
    let run: RunEnv = match env {
        Some(t) => t
            .try_into()
            .map_err(|e: toml::de::Error| ExportError::BadParams {
                path: path.clone(),
                reason: format!("[env]: {e}"),
            })?,
        None => RunEnv {
            env: EnvConfig::default(),
        },
    };
    run.env.validate()?;
    Ok(run.env)
}

/// Reads `dir`'s policy and encoder into a graph, with the parameters that go beside it.
pub fn build(dir: &Path, assets: &Path) -> Result<(PolicyGraph, DeployParams)> {
    let device = Device::default();
    let ck = load_policy_checkpoint(dir, &device)?;
    if ck.config.action_prior != ActionPrior::None {
        let prior = toml::Value::try_from(ck.config.action_prior)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_else(|| format!("{:?}", ck.config.action_prior));
        return Err(ExportError::StatefulPrior {
            dir: dir.to_path_buf(),
            prior,
        });
    }
    let enc_dir = ck
        .encoder
        .clone()
        .unwrap_or_else(|| vw_swae::bundled_encoder_dir(assets));
    let swae = vw_swae::load_checkpoint(&enc_dir, &device)?;
    if swae.manifest.weights_fnv1a64 != ck.encoder_fnv1a64 {
        return Err(ExportError::Weights(format!(
            "the policy was trained on encoder weights {}, but {} holds {}",
            ck.encoder_fnv1a64,
            enc_dir.display(),
            swae.manifest.weights_fnv1a64
        )));
    }
    let encoder = EncoderWeights::read(
        &swae.model.encoder,
        swae.manifest.crop_size,
        swae.config.model.height_scale,
        &swae.manifest.norm,
    )?;
    let env = policy_env(dir)?;
    if env.crop.size != encoder.crop_size {
        return Err(ExportError::Weights(format!(
            "the policy's env crops {} cells a side, its encoder takes {}",
            env.crop.size, encoder.crop_size
        )));
    }
    let action_map = ck.config.action_map();
    let graph = PolicyGraph {
        encoder,
        norm: ck
            .config
            .norm_obs
            .then(|| NormWeights::from_rms(&ck.obs_rms, ck.config.obs_clip)),
        actor: actor(&ck.model)?,
        action_map,
        tilt_input: ck.config.tilt_input,
    };
    if graph.feature_dim() != ck.model.obs_dim() {
        return Err(ExportError::Weights(format!(
            "the network takes {} inputs, the graph gives it {}",
            ck.model.obs_dim(),
            graph.feature_dim()
        )));
    }
    let vehicle = env.vehicle()?;
    let model_file = dir.join(vw_policy::policy_dir::MODEL_FILE);
    let model_bytes =
        std::fs::read(&model_file).map_err(|e| ExportError::io("reading", &model_file, e))?;
    let params = DeployParams {
        format: FORMAT.into(),
        version: VERSION,
        onnx_file: ONNX_FILE.into(),
        inputs: graph
            .input_names()
            .iter()
            .map(|s| (*s).to_string())
            .collect(),
        output: ACTION.into(),
        crop: CropParams {
            size: env.crop.size,
            cell_size_m: env.crop.cell_size,
            off_map_height_m: match env.crop.off_map {
                OffMap::Height(h) => Some(h),
                OffMap::Clamp => None,
            },
            layout: "row-major; row 0 ahead of the vehicle, column 0 on its left; the \
                     vehicle at the centre; heights minus the ground height under the vehicle"
                .into(),
        },
        action: ActionParams {
            scale: action_map.gain,
            offset: action_map.offset,
            max_speed_forward_m_s: vehicle.drive.max_speed_forward,
            max_speed_reverse_m_s: vehicle.drive.max_speed_reverse,
            max_steering_deg: vehicle.steering.max_angle_deg,
            control_period_s: env.sim.control_dt,
        },
        source: SourceParams {
            policy_dir: dir.display().to_string(),
            model_fnv1a64: format!("{:016x}", vw_files::fnv1a64(&model_bytes)),
            encoder_fnv1a64: ck.encoder_fnv1a64.clone(),
        },
    };
    params
        .validate()
        .map_err(|reason| ExportError::Weights(format!("policy.toml: {reason}")))?;
    Ok((graph, params))
}

/// Exports `dir` (an end-to-end policy; its encoder from `assets` unless its config names
/// one) into `out`: the graph is checked with tract against the Rust policy first, and
/// only a graph that passes is written, each file atomically (a failed check leaves
/// `out` as it was).
pub fn export_policy(dir: &Path, assets: &Path, out: &Path) -> Result<Exported> {
    export_checked(dir, assets, out, &compare)
}

/// How [`export_checked`] checks a graph: the largest action difference, or an error.
pub type Check = dyn Fn(&Agent, &OnnxPolicy, &[Observation]) -> Result<f32>;

/// [`export_policy`] with the check `check` in place of [`compare`] (tests use it to see
/// what a failed check leaves behind).
pub fn export_checked(dir: &Path, assets: &Path, out: &Path, check: &Check) -> Result<Exported> {
    let (graph, params) = build(dir, assets)?;
    let metadata = [
        ("vertiwheel.format", FORMAT.to_string()),
        (
            "vertiwheel.model_fnv1a64",
            params.source.model_fnv1a64.clone(),
        ),
        (
            "vertiwheel.encoder_fnv1a64",
            params.source.encoder_fnv1a64.clone(),
        ),
        ("vertiwheel.inputs", params.inputs.join(",")),
    ];
    let bytes = graph.to_onnx(&metadata).encode_to_vec();
    let agent = Agent::load(dir, assets)?;
    let runtime = OnnxPolicy::from_bytes(&bytes, params.crop.size, graph.tilt_input)?;
    let probes = probe_observations(params.crop.size, CHECK_SAMPLES);
    let check_error = check(&agent, &runtime, &probes)?;
    std::fs::create_dir_all(out).map_err(|e| ExportError::io("creating", out, e))?;
    let params_path = out.join(PARAMS_FILE);
    params.write(&params_path)?;
    let onnx = out.join(ONNX_FILE);
    write_atomic(&onnx, &bytes)?;
    Ok(Exported {
        onnx,
        params: params_path,
        onnx_bytes: bytes.len(),
        check_error,
        check_samples: probes.len(),
    })
}

/// The largest action difference between `agent` and `runtime` on `obs`; an error
/// ([`ExportError::Mismatch`]) beyond [`TOLERANCE`].
pub fn compare(agent: &Agent, runtime: &OnnxPolicy, obs: &[Observation]) -> Result<f32> {
    let want = agent.act_batch(obs, &mut agent.prior_bank(obs.len()))?;
    let got = runtime.act(obs)?;
    let mut worst = (0.0f32, 0usize);
    for (i, (a, b)) in want.iter().zip(&got).enumerate() {
        let d = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
        if d.is_nan() || d > worst.0 {
            worst = (if d.is_nan() { f32::INFINITY } else { d }, i);
        }
    }
    if worst.0 > TOLERANCE {
        return Err(ExportError::Mismatch {
            worst: worst.0,
            index: worst.1,
            tolerance: TOLERANCE,
        });
    }
    Ok(worst.0)
}

/// `n` synthetic observations spread over the inputs' ranges: tilted planes and bumps
/// up to +-0.3 m, every heading error, speeds from reversing to top speed, some tilt.
pub fn probe_observations(size: usize, n: usize) -> Vec<Observation> {
    (0..n)
        .map(|i| {
            let t = i as f32 / n.max(1) as f32;
            let (sx, sy) = ((t * 7.0).sin() * 0.01, (t * 5.0).cos() * 0.01);
            let crop = (0..size * size)
                .map(|k| {
                    let (r, c) = ((k / size) as f32, (k % size) as f32);
                    let bump = 0.1 * ((r * 0.3 + t * 9.0).sin() * (c * 0.2).cos());
                    (sx * (r - 32.0) + sy * (c - 32.0) + bump).clamp(-0.3, 0.3)
                })
                .collect();
            Observation {
                heading_error: (2.0 * t - 1.0) * PI,
                speed: -0.8 + 2.9 * ((t * 13.0).fract()),
                roll: 0.3 * (t * 11.0).sin(),
                pitch: 0.3 * (t * 3.0).cos(),
                crop,
            }
        })
        .collect()
}
