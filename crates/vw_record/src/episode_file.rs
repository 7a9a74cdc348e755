//! The episode file (`.vwep`): what `vw` hands to the rerun converter
//! (`python/vertiwheel/recording.py`), which turns it into an `.rrd`.
//!
//! Layout: the 8 bytes `VWEP0001`, a little-endian `u64` header length, the header (UTF-8
//! JSON: [`EpisodeMeta`] fields, the terrain's grid, `term_names`, `body_names` and
//! `arrays`, a list of `{name, shape}`), then each array in that order as little-endian
//! `f32`, row-major. Arrays: `terrain` `[ny, nx]` (row 0 at minimum y), `time` `[F]`,
//! `bodies` `[F, 9, 7]` (`x y z qx qy qz qw`), `attitude` `[F, 3]` (roll, pitch, yaw),
//! `crops` `[F, n, n]` (absent without crops), `actions` `[S, 2]`, `rewards` `[S]`,
//! `terms` `[S, T]`, with `F` frames and `S = F - 1` steps.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::episode::{BODY_NAMES, EpisodeRecord};
use crate::error::{RecordError, Result, io_err};

/// The file's first eight bytes.
pub const MAGIC: &[u8; 8] = b"VWEP0001";

/// One array's name and shape in the header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArraySpec {
    /// Name.
    pub name: String,
    /// Shape (row-major).
    pub shape: Vec<usize>,
}

/// The terrain's grid in the header.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// Extent `[x, y]` (m).
    pub extent: [f32; 2],
    /// Minimum corner `[x, y]` (m).
    pub min_corner: [f32; 2],
}

#[derive(Serialize)]
struct Header<'a> {
    format: &'static str,
    #[serde(flatten)]
    meta: &'a crate::episode::EpisodeMeta,
    grid: GridSpec,
    crop_size: usize,
    term_names: &'a [String],
    body_names: [&'static str; 9],
    arrays: Vec<ArraySpec>,
}

fn arrays(record: &EpisodeRecord) -> Vec<(ArraySpec, Vec<f32>)> {
    let f = record.frames.len();
    let s = record.steps.len();
    let t = record.term_names.len();
    let spec = |name: &str, shape: Vec<usize>| ArraySpec {
        name: name.into(),
        shape,
    };
    let map = &record.terrain;
    let mut out = vec![
        (
            spec("terrain", vec![map.ny(), map.nx()]),
            map.heights().to_vec(),
        ),
        (
            spec("time", vec![f]),
            record.frames.iter().map(|fr| fr.time).collect(),
        ),
        (
            spec("bodies", vec![f, BODY_NAMES.len(), 7]),
            record
                .frames
                .iter()
                .flat_map(|fr| fr.bodies.iter().flatten().copied())
                .collect(),
        ),
        (
            spec("attitude", vec![f, 3]),
            record
                .frames
                .iter()
                .flat_map(|fr| [fr.roll, fr.pitch, fr.yaw])
                .collect(),
        ),
    ];
    if record.crop_size > 0 {
        let n = record.crop_size;
        out.push((
            spec("crops", vec![f, n, n]),
            record
                .frames
                .iter()
                .flat_map(|fr| fr.crop.iter().copied())
                .collect(),
        ));
    }
    out.push((
        spec("actions", vec![s, 2]),
        record.steps.iter().flat_map(|st| st.action).collect(),
    ));
    out.push((
        spec("rewards", vec![s]),
        record.steps.iter().map(|st| st.reward).collect(),
    ));
    out.push((
        spec("terms", vec![s, t]),
        record
            .steps
            .iter()
            .flat_map(|st| st.terms.iter().copied())
            .collect(),
    ));
    out
}

/// Checks that every frame and step has the sizes the header will claim.
fn check(record: &EpisodeRecord, path: &Path) -> Result<()> {
    let bad = |reason: String| RecordError::BadEpisode {
        path: path.to_path_buf(),
        reason,
    };
    if record.frames.is_empty() {
        return Err(RecordError::Empty);
    }
    if record.steps.len() + 1 != record.frames.len() {
        return Err(bad(format!(
            "{} frames for {} steps (expected one more frame than steps)",
            record.frames.len(),
            record.steps.len()
        )));
    }
    let cells = record.crop_size * record.crop_size;
    for (k, fr) in record.frames.iter().enumerate() {
        if fr.bodies.len() != BODY_NAMES.len() || fr.crop.len() != cells {
            return Err(bad(format!(
                "frame {k}: {} bodies, {} crop cells (expected {}, {cells})",
                fr.bodies.len(),
                fr.crop.len(),
                BODY_NAMES.len()
            )));
        }
    }
    if let Some(k) = record
        .steps
        .iter()
        .position(|st| st.terms.len() != record.term_names.len())
    {
        return Err(bad(format!("step {k}: term count differs from term_names")));
    }
    Ok(())
}

/// Writes `record` to `path` (see the module docs for the layout).
pub fn write_episode(record: &EpisodeRecord, path: &Path) -> Result<()> {
    check(record, path)?;
    let arrays = arrays(record);
    let map = &record.terrain;
    let header = Header {
        format: "vertiwheel-episode",
        meta: &record.meta,
        grid: GridSpec {
            nx: map.nx(),
            ny: map.ny(),
            extent: map.extent(),
            min_corner: map.min_corner(),
        },
        crop_size: record.crop_size,
        term_names: &record.term_names,
        body_names: BODY_NAMES,
        arrays: arrays.iter().map(|(s, _)| s.clone()).collect(),
    };
    let json = serde_json::to_vec(&header)?;
    let total: usize = arrays.iter().map(|(_, v)| v.len() * 4).sum();
    let mut bytes = Vec::with_capacity(16 + json.len() + total);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&json);
    for (_, values) in &arrays {
        for v in values {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    let mut file = std::fs::File::create(path).map_err(io_err(path))?;
    file.write_all(&bytes).map_err(io_err(path))
}

/// An episode file read back: its header (JSON) and arrays by name.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeFile {
    /// The header.
    pub header: serde_json::Value,
    /// `(spec, values)` in file order.
    pub arrays: Vec<(ArraySpec, Vec<f32>)>,
}

impl EpisodeFile {
    /// The array `name`, if present.
    pub fn array(&self, name: &str) -> Option<&(ArraySpec, Vec<f32>)> {
        self.arrays.iter().find(|(s, _)| s.name == name)
    }
}

/// Reads an episode file, checking magic, header and array sizes.
pub fn read_episode(path: &Path) -> Result<EpisodeFile> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    let bad = |reason: &str| RecordError::BadEpisode {
        path: path.to_path_buf(),
        reason: reason.into(),
    };
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err(bad("no VWEP0001 magic"));
    }
    let mut len8 = [0u8; 8];
    len8.copy_from_slice(&bytes[8..16]);
    let len = usize::try_from(u64::from_le_bytes(len8)).map_err(|_| bad("header too long"))?;
    let body = bytes.get(16..).ok_or_else(|| bad("truncated"))?;
    let json = body
        .get(..len)
        .ok_or_else(|| bad("header runs past the end"))?;
    let header: serde_json::Value = serde_json::from_slice(json)?;
    let specs: Vec<ArraySpec> = serde_json::from_value(header["arrays"].clone())?;
    let mut data = &body[len..];
    let mut arrays = Vec::with_capacity(specs.len());
    for spec in specs {
        let n: usize = spec.shape.iter().product();
        let (head, rest) = data
            .split_at_checked(n * 4)
            .ok_or_else(|| bad(&format!("array `{}` runs past the end", spec.name)))?;
        let values = head
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        arrays.push((spec, values));
        data = rest;
    }
    if !data.is_empty() {
        return Err(bad("bytes after the last array"));
    }
    Ok(EpisodeFile { header, arrays })
}
