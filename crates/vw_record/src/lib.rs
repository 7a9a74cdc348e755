//! Recordings of Vertiwheel episodes, for people to watch:
//!
//! - [`EpisodeRecorder`] / [`DriveRecorder`]: an episode as data (terrain, the nine
//!   bodies' poses at every control step, the crops the policy saw, actions, reward
//!   terms, roll and pitch, the termination), written as an episode file
//!   ([`write_episode`]) that the pinned Python rerun SDK turns into an `.rrd`
//!   ([`episodes_to_rrd`]);
//! - [`EvalRecorder`]: every chosen trial of `vw_eval::evaluate_recorded`;
//! - [`replay_gif`]: an animated top-down replay (`vw_viz::save_replay_gif`);
//! - [`EventWriter`]: training curves as TensorBoard event files, flushed per record.

mod convert;
mod episode;
mod episode_file;
mod error;
mod eval_recorder;
mod tfevents;

pub use convert::{CONVERTER, RERUN_SDK, StreamConverter, episodes_to_rrd, python};
pub use episode::{
    BODY_NAMES, DriveRecorder, EpisodeMeta, EpisodeRecord, EpisodeRecorder, Frame, StepRecord,
    VehicleShape,
};
pub use episode_file::{ArraySpec, EpisodeFile, GridSpec, MAGIC, read_episode, write_episode};
pub use error::{RecordError, Result};
pub use eval_recorder::{EvalRecorder, trial_meta, trial_stem};
pub use tfevents::{EventWriter, Scalar, read_scalars};

/// Writes `record` as an animated top-down replay (GIF), every `stride`-th step a frame.
pub fn replay_gif(record: &EpisodeRecord, stride: usize, path: &std::path::Path) -> Result<()> {
    let m = &record.meta;
    let track = vw_viz::ReplayTrack {
        time: record.frames.iter().map(|f| f.time).collect(),
        pose: record
            .frames
            .iter()
            .map(|f| {
                let c = f.bodies.first().copied().unwrap_or_default();
                [c[0], c[1], f.yaw]
            })
            .collect(),
        roll_deg: record.frames.iter().map(|f| f.roll.to_degrees()).collect(),
        pitch_deg: record.frames.iter().map(|f| f.pitch.to_degrees()).collect(),
    };
    let [hx, hy, _] = m.vehicle.chassis_half_extents;
    let opts = vw_viz::ReplayOptions {
        title: if m.source == "eval" {
            format!(
                "stage {} · {} · trial {} · {}",
                m.stage, m.approach, m.index, m.termination
            )
        } else {
            format!("vw sim drive · {} · {}", m.approach, m.termination)
        },
        stride,
        frame_ms: (m.control_dt * 1000.0 * stride as f32).round().max(20.0) as u32,
        footprint: [2.0 * hx, 2.0 * hy + m.vehicle.wheel_width],
        goal: m.goal.map(|g| ((g[0], g[1]), m.goal_radius)),
        ..vw_viz::ReplayOptions::default()
    };
    Ok(vw_viz::save_replay_gif(
        &record.terrain,
        &track,
        &opts,
        path,
    )?)
}
