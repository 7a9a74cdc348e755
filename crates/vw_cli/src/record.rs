//! Recordings from the command line: episode files to `.rrd` (through the pinned rerun
//! SDK) and GIF replays; shared by `vw eval --record`, `vw sim drive --record` and
//! `vw replay`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use vw_record::{EpisodeRecord, episodes_to_rrd, replay_gif, write_episode};

/// Converts episode files to `.rrd` files beside them (same stem), then removes the
/// episode files unless `keep`. Returns the recordings.
pub fn convert_all(episodes: &[PathBuf], keep: bool) -> Result<Vec<PathBuf>> {
    let pairs: Vec<(PathBuf, PathBuf)> = episodes
        .iter()
        .map(|e| (e.clone(), e.with_extension("rrd")))
        .collect();
    episodes_to_rrd(&pairs).context("writing the rerun recordings")?;
    if !keep {
        for e in episodes {
            std::fs::remove_file(e).with_context(|| format!("removing {}", e.display()))?;
        }
    }
    Ok(pairs.into_iter().map(|(_, r)| r).collect())
}

/// What to write for one recorded episode.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// Write `<stem>.rrd`.
    pub rrd: bool,
    /// Write `<stem>.gif`, every `gif_stride`-th step a frame.
    pub gif: bool,
    /// Frame stride of the GIF.
    pub gif_stride: usize,
    /// Keep `<stem>.vwep` after converting it.
    pub keep_episode: bool,
}

/// Writes `record` as `dir/<stem>.{vwep,rrd,gif}` as `outputs` says; returns the files.
pub fn write_outputs(
    record: &EpisodeRecord,
    dir: &Path,
    stem: &str,
    outputs: &Outputs,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = Vec::new();
    if outputs.gif {
        let gif = dir.join(format!("{stem}.gif"));
        replay_gif(record, outputs.gif_stride.max(1), &gif)
            .with_context(|| format!("writing {}", gif.display()))?;
        files.push(gif);
    }
    if outputs.rrd || outputs.keep_episode {
        let episode = dir.join(format!("{stem}.vwep"));
        write_episode(record, &episode)?;
        if outputs.rrd {
            files.extend(convert_all(
                std::slice::from_ref(&episode),
                outputs.keep_episode,
            )?);
        }
        if outputs.keep_episode {
            files.push(episode);
        }
    }
    Ok(files)
}
