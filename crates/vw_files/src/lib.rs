//! What every crate that saves a file shares: [`write_atomic`], so that a crash or a full
//! disk never leaves half a file under the final name, and [`fnv1a64`], the checksum the
//! manifests of checkpoints, encoders and exported policies record for their weights;
//! [`toml_table`], how config files are written as their choices over a set of defaults.

use std::io;
use std::path::{Path, PathBuf};

pub mod toml_table;

/// A failed [`write_atomic`]: what it was doing, on which path, and the OS error.
#[derive(Debug, thiserror::Error)]
#[error("{action} {}", path.display())]
pub struct WriteError {
    /// `"writing"` (the temporary file) or `"renaming into"` (the final name).
    pub action: &'static str,
    /// The temporary file when writing, the final path when renaming.
    pub path: PathBuf,
    /// The OS error.
    #[source]
    pub source: io::Error,
}

/// Writes `bytes` to `path` through a temporary file in the same directory
/// (`.<name>.tmp<pid>`) and a rename, so `path` holds either its old content or all of
/// the new. On an error the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let file = path
        .file_name()
        .map_or_else(|| "out".into(), |f| f.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{file}.tmp{}", std::process::id()));
    if let Err(source) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(WriteError {
            action: "writing",
            path: tmp,
            source,
        });
    }
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        WriteError {
            action: "renaming into",
            path: path.to_path_buf(),
            source,
        }
    })
}

/// FNV-1a 64-bit hash of `bytes` (file checksums; not cryptographic).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // From the FNV reference test suite (Noll): "", "a", "foobar".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_write_replaces_the_file_whole_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("weights.bin");
        write_atomic(&path, b"old").unwrap();
        write_atomic(&path, b"new content").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new content");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_failed_write_names_the_path_and_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no_such_dir").join("f.bin");
        let err = write_atomic(&missing, b"x").unwrap_err();
        assert_eq!(err.action, "writing");
        assert!(err.to_string().contains("no_such_dir"), "{err}");
        // Renaming onto a directory fails; the directory and its content stay.
        let target = dir.path().join("target");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("keep"), b"k").unwrap();
        let err = write_atomic(&target, b"x").unwrap_err();
        assert_eq!(err.action, "renaming into");
        assert!(target.join("keep").exists());
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "no temporary file is left");
    }
}
