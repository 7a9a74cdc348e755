//! TensorBoard event files (`events.out.tfevents.*`), the format cleanrl,
//! Stable-Baselines3 and rsl_rl log their training curves in: a sequence of TFRecords
//! (`u64` length, masked CRC-32C of the length, an `Event` protobuf, masked CRC-32C of
//! the data), the first holding `file_version = "brain.Event:2"`, each later one a
//! `Summary` of scalar values at a step. Written record by record and flushed, so
//! TensorBoard (or [`read_scalars`]) sees every iteration while a run goes on.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{RecordError, Result, io_err};

/// CRC-32C (Castagnoli), bitwise; event files are small.
fn crc32c(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0x82F6_3B78 & mask);
        }
    }
    !crc
}

/// TFRecord's masked CRC.
fn masked_crc(data: &[u8]) -> u32 {
    let c = crc32c(data);
    (c.rotate_right(15)).wrapping_add(0xa282_ead8)
}

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A length-delimited protobuf field.
fn bytes_field(field: u32, data: &[u8], out: &mut Vec<u8>) {
    varint(u64::from(field << 3 | 2), out);
    varint(data.len() as u64, out);
    out.extend_from_slice(data);
}

/// `Event { wall_time = 1 (double), step = 2 (int64), file_version = 3 | summary = 5 }`.
fn event(wall_time: f64, step: i64, payload: (u32, &[u8])) -> Vec<u8> {
    let mut e = vec![1 << 3 | 1];
    e.extend_from_slice(&wall_time.to_le_bytes());
    varint(2 << 3, &mut e);
    varint(step as u64, &mut e);
    bytes_field(payload.0, payload.1, &mut e);
    e
}

/// `Summary { repeated Value value = 1 }`, `Value { tag = 1, simple_value = 2 (float) }`.
fn summary(scalars: &[(&str, f32)]) -> Vec<u8> {
    let mut s = Vec::new();
    for (tag, value) in scalars {
        let mut v = Vec::new();
        bytes_field(1, tag.as_bytes(), &mut v);
        v.push(2 << 3 | 5);
        v.extend_from_slice(&value.to_le_bytes());
        bytes_field(1, &v, &mut s);
    }
    s
}

/// Writes one event file; every [`EventWriter::scalars`] call is flushed to disk.
#[derive(Debug)]
pub struct EventWriter {
    path: PathBuf,
    file: BufWriter<File>,
}

fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl EventWriter {
    /// Creates `dir` (if needed) and a new `events.out.tfevents.<secs>.vw.<pid>` in it,
    /// starting with the file-version record.
    pub fn create(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let wall = now();
        let path = dir.join(format!(
            "events.out.tfevents.{}.vw.{}",
            wall as u64,
            std::process::id()
        ));
        let file = File::create(&path).map_err(io_err(&path))?;
        let mut w = Self {
            path,
            file: BufWriter::new(file),
        };
        w.record(&event(wall, 0, (3, b"brain.Event:2")))?;
        Ok(w)
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn record(&mut self, data: &[u8]) -> Result<()> {
        let len = (data.len() as u64).to_le_bytes();
        let mut rec = Vec::with_capacity(data.len() + 16);
        rec.extend_from_slice(&len);
        rec.extend_from_slice(&masked_crc(&len).to_le_bytes());
        rec.extend_from_slice(data);
        rec.extend_from_slice(&masked_crc(data).to_le_bytes());
        let path = self.path.clone();
        self.file.write_all(&rec).map_err(io_err(&path))?;
        self.file.flush().map_err(io_err(&path))
    }

    /// Logs `scalars` (tag, value) at `step` and flushes. Non-finite values are skipped
    /// (TensorBoard cannot plot them).
    pub fn scalars(&mut self, step: u64, scalars: &[(&str, f32)]) -> Result<()> {
        let finite: Vec<(&str, f32)> = scalars
            .iter()
            .copied()
            .filter(|(_, v)| v.is_finite())
            .collect();
        let step = i64::try_from(step).unwrap_or(i64::MAX);
        self.record(&event(now(), step, (5, &summary(&finite))))
    }
}

/// One scalar read back: `(step, tag, value)`.
pub type Scalar = (i64, String, f32);

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn varint(&mut self) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = *self.data.get(self.pos)?;
            self.pos += 1;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }

    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let s = self.data.get(self.pos..self.pos.checked_add(n)?)?;
        self.pos += n;
        Some(s)
    }

    /// Next `(field, wire type, payload)`; varints as their 8 little-endian bytes.
    fn field(&mut self) -> Option<(u64, u64, Vec<u8>)> {
        let key = self.varint()?;
        let (field, wire) = (key >> 3, key & 7);
        let payload = match wire {
            0 => self.varint()?.to_le_bytes().to_vec(),
            1 => self.take(8)?.to_vec(),
            2 => {
                let n = usize::try_from(self.varint()?).ok()?;
                self.take(n)?.to_vec()
            }
            5 => self.take(4)?.to_vec(),
            _ => return None,
        };
        Some((field, wire, payload))
    }
}

fn fields(data: &[u8]) -> Option<Vec<(u64, u64, Vec<u8>)>> {
    let mut r = Reader { data, pos: 0 };
    let mut out = Vec::new();
    while r.pos < data.len() {
        out.push(r.field()?);
    }
    Some(out)
}

fn scalars_of(event: &[u8]) -> Option<Vec<Scalar>> {
    let fs = fields(event)?;
    let mut step = 0i64;
    let mut out = Vec::new();
    for (f, _, p) in &fs {
        if *f == 2 {
            step = i64::from_le_bytes(p.as_slice().try_into().ok()?);
        }
    }
    for (f, _, p) in fs.iter().filter(|(f, w, _)| *f == 5 && *w == 2) {
        let _ = f;
        for (_, _, value) in fields(p)? {
            let mut tag = String::new();
            let mut simple = None;
            for (vf, _, vp) in fields(&value)? {
                match vf {
                    1 => tag = String::from_utf8(vp).ok()?,
                    2 => simple = Some(f32::from_le_bytes(vp.as_slice().try_into().ok()?)),
                    _ => {}
                }
            }
            if let Some(v) = simple {
                out.push((step, tag, v));
            }
        }
    }
    Some(out)
}

/// Every scalar in an event file, checking each record's CRCs. A record cut short at the
/// end (a writer mid-write) ends the read; a bad CRC is an error.
pub fn read_scalars(path: &Path) -> Result<Vec<Scalar>> {
    let data = std::fs::read(path).map_err(io_err(path))?;
    let bad = |offset: usize, reason: &str| RecordError::BadEvents {
        path: path.to_path_buf(),
        offset: offset as u64,
        reason: reason.into(),
    };
    let mut out = Vec::new();
    let mut pos = 0;
    while pos + 12 <= data.len() {
        let len_bytes = &data[pos..pos + 8];
        let crc =
            u32::from_le_bytes([data[pos + 8], data[pos + 9], data[pos + 10], data[pos + 11]]);
        if crc != masked_crc(len_bytes) {
            return Err(bad(pos, "length CRC mismatch"));
        }
        let len = usize::try_from(u64::from_le_bytes(len_bytes.try_into().unwrap_or([0; 8])))
            .map_err(|_| bad(pos, "length too large"))?;
        let Some(end) = (pos + 12).checked_add(len).filter(|e| e + 4 <= data.len()) else {
            break;
        };
        let body = &data[pos + 12..end];
        let crc = u32::from_le_bytes([data[end], data[end + 1], data[end + 2], data[end + 3]]);
        if crc != masked_crc(body) {
            return Err(bad(pos, "data CRC mismatch"));
        }
        out.extend(scalars_of(body).ok_or_else(|| bad(pos, "not an Event protobuf"))?);
        pos = end + 4;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_matches_the_standard_check_value() {
        // The CRC-32C check value of "123456789" (RFC 3720).
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
    }

    #[test]
    fn scalars_round_trip_and_corruption_is_caught() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = EventWriter::create(dir.path()).unwrap();
        w.scalars(2048, &[("charts/SPS", 900.0), ("losses/entropy", f32::NAN)])
            .unwrap();
        w.scalars(4096, &[("charts/SPS", 950.5)]).unwrap();
        let read = read_scalars(w.path()).unwrap();
        assert_eq!(
            read,
            vec![
                (2048, "charts/SPS".to_string(), 900.0),
                (4096, "charts/SPS".to_string(), 950.5)
            ]
        );
        let mut bytes = std::fs::read(w.path()).unwrap();
        let n = bytes.len();
        bytes[n - 6] ^= 0xff;
        std::fs::write(w.path(), &bytes).unwrap();
        let err = read_scalars(w.path()).unwrap_err();
        assert!(err.to_string().contains("CRC"), "{err}");
    }
}
