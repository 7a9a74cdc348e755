//! Crop data sets: 64 x 64 local elevation crops sampled at random poses from the
//! curriculum stages and the real scans, and their compact on-disk format.
//!
//! # File format (`.vwcrops`, version 1, little-endian)
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `VWCROPS\0` |
//! | 4 | format version (u32, 2) |
//! | 4 | crop side `size` (u32) |
//! | 8 | crop count `n` (u64) |
//! | 4 | quantum (f32, metres per unit; 1e-4) |
//! | 8 | seed the crops were drawn with (u64) |
//! | 8 | terrain fingerprint (u64, FNV-1a of the source maps; see [`fingerprint`]) |
//! | 4 | number of sources `k` (u32) |
//! | k x (2 + len) | source names (u16 length + UTF-8) |
//! | n x size² x 2 | heights (i16, in quanta), crop after crop, row-major |
//! | n | source index of each crop (u8) |
//! | 8 | FNV-1a 64 checksum of every byte before it |
//!
//! Heights are relative to the ground under the vehicle (the environment's convention), so
//! i16 at 0.1 mm covers +-3.27 m; a crop outside that range is refused when writing.

use std::path::{Path, PathBuf};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vw_terrain::{CropSampler, Heightmap, Pose2, Scan, ScanSet, TerrainPreset};

use crate::config::DatasetConfig;
use crate::error::{Result, SwaeError};
use vw_files::fnv1a64;

const MAGIC: &[u8; 8] = b"VWCROPS\0";
const VERSION: u32 = 2;
const QUANTUM: f32 = 1e-4;
/// ChaCha8 stream of the training crops' poses.
pub const TRAIN_STREAM: u64 = 1;
/// ChaCha8 stream of the held-out crops' poses.
pub const HELDOUT_STREAM: u64 = 2;

/// A set of crops (metres, relative to the ground under the vehicle) with their sources.
#[derive(Debug, Clone, PartialEq)]
pub struct CropDataset {
    size: usize,
    seed: u64,
    terrain: u64,
    crops: Vec<f32>,
    sources: Vec<u8>,
    source_names: Vec<String>,
}

/// A terrain crops are drawn from.
#[derive(Debug, Clone)]
pub struct CropSource {
    /// Short name ("stage1", "scan:1.bmp", ...).
    pub name: String,
    /// The map.
    pub map: Heightmap,
}

/// FNV-1a 64 of the sources' names, grids and heights: crops sampled from other terrain
/// (a re-calibrated preset, a new scan) have another fingerprint.
pub fn fingerprint(sources: &[CropSource]) -> u64 {
    let mut bytes = Vec::new();
    for s in sources {
        bytes.extend_from_slice(s.name.as_bytes());
        bytes.extend_from_slice(&(s.map.nx() as u64).to_le_bytes());
        bytes.extend_from_slice(&(s.map.ny() as u64).to_le_bytes());
        for v in s.map.extent().iter().chain(s.map.heights()) {
            bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        }
    }
    fnv1a64(&bytes)
}

/// Builds the terrains a data set config names: the listed curriculum stages and,
/// if asked, the rock fields of the bundled testbed scans but `held_out_scans`.
pub fn build_sources(config: &DatasetConfig, assets: &Path) -> Result<(Vec<CropSource>, usize)> {
    let mut sources = Vec::new();
    for &stage in &config.stages {
        let map = TerrainPreset::stage(stage)?.build(assets)?;
        sources.push(CropSource {
            name: format!("stage{stage}"),
            map,
        });
    }
    let n_stages = sources.len();
    if config.include_scans {
        let set = ScanSet::testbed()?;
        let numbers = set.numbers()?;
        let kept = set
            .paths(assets)
            .into_iter()
            .zip(numbers)
            .filter(|(_, n)| !config.held_out_scans.contains(n));
        for (path, _) in kept {
            let map = Scan::load(&path, &set.config)?.rock_field()?;
            let file = path.file_name().map_or_else(
                || path.display().to_string(),
                |f| f.to_string_lossy().into_owned(),
            );
            sources.push(CropSource {
                name: format!("scan:{file}"),
                map,
            });
        }
    }
    if sources.len() > usize::from(u8::MAX) {
        return Err(SwaeError::InvalidInput(format!(
            "{} crop sources; at most 255 are supported",
            sources.len()
        )));
    }
    Ok((sources, n_stages))
}

impl CropDataset {
    /// Samples `count` crops from `sources` with ChaCha8 seeded by `seed` on `stream`.
    ///
    /// Each crop: a source (scans with probability `scan_fraction` when there are scans and
    /// stages, else uniform), a uniform position at least `edge_margin` inside the map, a
    /// uniform heading; heights minus the bilinear ground height under the pose.
    pub fn sample(
        config: &DatasetConfig,
        sources: &[CropSource],
        n_stages: usize,
        count: usize,
        seed: u64,
        stream: u64,
    ) -> Result<Self> {
        config.validate()?;
        if sources.is_empty() {
            return Err(SwaeError::InvalidInput("no crop sources".into()));
        }
        let n_stages = n_stages.min(sources.len());
        let n_scans = sources.len() - n_stages;
        let sampler = CropSampler::new(config.crop)?;
        let len = sampler.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        let mut crops = vec![0.0f32; count * len];
        let mut ids = Vec::with_capacity(count);
        for out in crops.chunks_exact_mut(len) {
            let id = if n_scans > 0 && n_stages > 0 {
                if rng.random::<f32>() < config.scan_fraction {
                    n_stages + rng.random_range(0..n_scans)
                } else {
                    rng.random_range(0..n_stages)
                }
            } else {
                rng.random_range(0..sources.len())
            };
            let map = &sources[id].map;
            let [ex, ey] = map.extent();
            let hx = (0.5 * ex - config.edge_margin).max(0.0);
            let hy = (0.5 * ey - config.edge_margin).max(0.0);
            let x = (rng.random::<f32>() * 2.0 - 1.0) * hx;
            let y = (rng.random::<f32>() * 2.0 - 1.0) * hy;
            let yaw = (rng.random::<f32>() * 2.0 - 1.0) * std::f32::consts::PI;
            let reference = map.height_at_clamped(x, y);
            sampler.sample_into(map, Pose2::new(x, y, yaw), reference, out)?;
            ids.push(id as u8);
        }
        let names = sources.iter().map(|s| s.name.clone()).collect();
        let mut set = Self::new(config.crop.size, seed, crops, ids, names)?;
        set.terrain = fingerprint(sources);
        Ok(set)
    }

    /// Builds a data set from raw parts, checking shapes and values.
    pub fn new(
        size: usize,
        seed: u64,
        crops: Vec<f32>,
        sources: Vec<u8>,
        source_names: Vec<String>,
    ) -> Result<Self> {
        let len = size * size;
        if size < 2 || crops.len() != sources.len() * len {
            return Err(SwaeError::InvalidInput(format!(
                "{} heights for {} crops of {size} x {size}",
                crops.len(),
                sources.len()
            )));
        }
        if let Some(&bad) = sources
            .iter()
            .find(|&&s| usize::from(s) >= source_names.len())
        {
            return Err(SwaeError::InvalidInput(format!(
                "source index {bad} but only {} sources",
                source_names.len()
            )));
        }
        if crops.iter().any(|h| !h.is_finite()) {
            return Err(SwaeError::InvalidInput("non-finite crop height".into()));
        }
        Ok(Self {
            size,
            seed,
            terrain: 0,
            crops,
            sources,
            source_names,
        })
    }

    /// Fingerprint of the terrains the crops were sampled from (0 if built from raw parts).
    pub fn terrain_fingerprint(&self) -> u64 {
        self.terrain
    }

    /// Crop side in cells.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Values per crop (`size * size`).
    pub fn crop_len(&self) -> usize {
        self.size * self.size
    }

    /// Number of crops.
    pub fn len(&self) -> usize {
        self.sources.len()
    }

    /// Whether there are no crops.
    pub fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }

    /// Seed the crops were drawn with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// All heights (m), crop after crop.
    pub fn crops(&self) -> &[f32] {
        &self.crops
    }

    /// Crop `i` (m).
    pub fn crop(&self, i: usize) -> &[f32] {
        let len = self.crop_len();
        &self.crops[i * len..(i + 1) * len]
    }

    /// Source index of each crop.
    pub fn sources(&self) -> &[u8] {
        &self.sources
    }

    /// Source names.
    pub fn source_names(&self) -> &[String] {
        &self.source_names
    }

    /// The first `n` crops (or all).
    pub fn head(&self, n: usize) -> Self {
        let n = n.min(self.len());
        Self {
            size: self.size,
            seed: self.seed,
            terrain: self.terrain,
            crops: self.crops[..n * self.crop_len()].to_vec(),
            sources: self.sources[..n].to_vec(),
            source_names: self.source_names.clone(),
        }
    }

    /// Serialises in the `.vwcrops` format.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let limit = f32::from(i16::MAX) * QUANTUM;
        if let Some(h) = self.crops.iter().find(|h| h.abs() > limit) {
            return Err(SwaeError::InvalidInput(format!(
                "crop height {h} m outside the storable +-{limit} m"
            )));
        }
        let mut out = Vec::with_capacity(64 + self.crops.len() * 2 + self.len() + 8);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(self.size as u32).to_le_bytes());
        out.extend_from_slice(&(self.len() as u64).to_le_bytes());
        out.extend_from_slice(&QUANTUM.to_le_bytes());
        out.extend_from_slice(&self.seed.to_le_bytes());
        out.extend_from_slice(&self.terrain.to_le_bytes());
        out.extend_from_slice(&(self.source_names.len() as u32).to_le_bytes());
        for name in &self.source_names {
            let bytes = name.as_bytes();
            let n = bytes.len().min(usize::from(u16::MAX));
            out.extend_from_slice(&(n as u16).to_le_bytes());
            out.extend_from_slice(&bytes[..n]);
        }
        for &h in &self.crops {
            let q = (h / QUANTUM).round() as i16;
            out.extend_from_slice(&q.to_le_bytes());
        }
        out.extend_from_slice(&self.sources);
        let sum = fnv1a64(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Parses the `.vwcrops` format; `origin` names the file in errors.
    pub fn from_bytes(bytes: &[u8], origin: &Path) -> Result<Self> {
        let bad = |reason: String| SwaeError::BadDataset {
            path: origin.to_path_buf(),
            reason,
        };
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(bad("not a crop data set (bad magic)".into()));
        }
        if bytes.len() < 8 + 4 + 4 + 8 + 4 + 8 + 8 + 4 + 8 {
            return Err(bad(format!("truncated: only {} bytes", bytes.len())));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        let mut r = Reader {
            bytes: body,
            pos: MAGIC.len(),
        };
        let version = r.u32().map_err(&bad)?;
        if version != VERSION {
            return Err(bad(format!(
                "format version {version}, this build reads {VERSION}"
            )));
        }
        let size = r.u32().map_err(&bad)? as usize;
        let count = r.u64().map_err(&bad)?;
        let quantum = f32::from_bits(r.u32().map_err(&bad)?);
        let seed = r.u64().map_err(&bad)?;
        let terrain = r.u64().map_err(&bad)?;
        let n_sources = r.u32().map_err(&bad)? as usize;
        if !(2..=1024).contains(&size) {
            return Err(bad(format!("crop side {size} out of range")));
        }
        if !(quantum.is_finite() && quantum > 0.0) {
            return Err(bad(format!("quantum {quantum} is not a positive number")));
        }
        if n_sources == 0 || n_sources > 255 {
            return Err(bad(format!("{n_sources} sources (need 1..=255)")));
        }
        let mut names = Vec::with_capacity(n_sources);
        for _ in 0..n_sources {
            let n = usize::from(r.u16().map_err(&bad)?);
            let raw = r.take(n).map_err(&bad)?;
            names.push(
                String::from_utf8(raw.to_vec())
                    .map_err(|_| bad("source name is not UTF-8".into()))?,
            );
        }
        let len = size * size;
        let expected = usize::try_from(count)
            .ok()
            .and_then(|c| c.checked_mul(len * 2 + 1))
            .and_then(|b| b.checked_add(r.pos));
        if expected != Some(body.len()) {
            return Err(bad(format!(
                "{} bytes, but the header promises {count} crops of {size} x {size} \
                 (truncated or padded)",
                bytes.len()
            )));
        }
        let stored = u64::from_le_bytes(tail.try_into().map_err(|_| bad("checksum".into()))?);
        let actual = fnv1a64(body);
        if stored != actual {
            return Err(bad(format!(
                "checksum mismatch (stored {stored:016x}, computed {actual:016x}): the file is corrupted"
            )));
        }
        let count = count as usize;
        let raw = r.take(count * len * 2).map_err(&bad)?;
        let crops = raw
            .chunks_exact(2)
            .map(|b| f32::from(i16::from_le_bytes([b[0], b[1]])) * quantum)
            .collect();
        let sources = r.take(count).map_err(&bad)?.to_vec();
        let mut set =
            Self::new(size, seed, crops, sources, names).map_err(|e| bad(e.to_string()))?;
        set.terrain = terrain;
        Ok(set)
    }

    /// Writes the data set to `path` (atomically: a temporary file, then a rename).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        crate::write_atomic(path, &self.to_bytes()?)
    }

    /// Reads a data set written by [`save`](Self::save).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| SwaeError::io("reading", path, e))?;
        Self::from_bytes(&bytes, path)
    }
}

/// The training and held-out sets a config describes, both sampled from the same terrains
/// with separate streams of `seed`.
pub fn generate_datasets(
    config: &DatasetConfig,
    assets: &Path,
    seed: u64,
) -> Result<(CropDataset, CropDataset)> {
    let (sources, n_stages) = build_sources(config, assets)?;
    let train = CropDataset::sample(
        config,
        &sources,
        n_stages,
        config.train_crops,
        seed,
        TRAIN_STREAM,
    )?;
    let heldout = CropDataset::sample(
        config,
        &sources,
        n_stages,
        config.heldout_crops,
        seed,
        HELDOUT_STREAM,
    )?;
    Ok((train, heldout))
}

/// Standard file names of the two sets inside a data set directory.
pub fn dataset_paths(dir: &Path) -> (PathBuf, PathBuf) {
    (dir.join("train.vwcrops"), dir.join("heldout.vwcrops"))
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> std::result::Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end {
            Some(end) => {
                let s = &self.bytes[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(format!("truncated at byte {}", self.pos)),
        }
    }
    fn u16(&mut self) -> std::result::Result<u16, String> {
        let b = self.take(2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self) -> std::result::Result<u32, String> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self) -> std::result::Result<u64, String> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
}
