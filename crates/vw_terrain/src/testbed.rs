//! The bundled testbed scans by number, split once into training and held-out scans.

use std::path::{Path, PathBuf};

use crate::error::{Result, TerrainError};
use crate::preset::ScanSet;

/// The testbed scans held out of training, so that results on them measure how a policy
/// does on rock it has never seen: no policy trains on them (naming one in `vw_env`'s
/// terrain variety is a config error) and SWAE pretraining leaves them out by default
/// (`vw_swae`'s `dataset.held_out_scans`).
pub const HELD_OUT_SCANS: [u32; 3] = [10, 11, 12];

/// The number of a testbed scan file: `scan_07.bmp` is 7. `None` for any other name.
pub fn scan_number(file: &str) -> Option<u32> {
    let stem = file.strip_prefix("scan_")?;
    let digits = stem.split('.').next()?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Whether scan `number` is one of [`HELD_OUT_SCANS`].
pub fn is_held_out(number: u32) -> bool {
    HELD_OUT_SCANS.contains(&number)
}

/// The bundled scans' numbers, in file order (1-12 and 19).
pub fn testbed_scans() -> Result<Vec<u32>> {
    ScanSet::testbed()?.numbers()
}

/// The bundled scans that are not held out, in file order (1-9 and 19).
pub fn training_scans() -> Result<Vec<u32>> {
    Ok(testbed_scans()?
        .into_iter()
        .filter(|&n| !is_held_out(n))
        .collect())
}

impl ScanSet {
    /// The number of each scan of the set ([`scan_number`] of its file), in file order;
    /// an error if a file is not named `scan_NN.*`.
    pub fn numbers(&self) -> Result<Vec<u32>> {
        self.files
            .iter()
            .map(|f| {
                scan_number(f).ok_or_else(|| {
                    TerrainError::invalid("files", f, "scan files are named scan_NN.<ext>")
                })
            })
            .collect()
    }

    /// The path of scan `number`, resolved against `assets`; an error if the set has none.
    pub fn path_of(&self, assets: &Path, number: u32) -> Result<PathBuf> {
        let numbers = self.numbers()?;
        let i = numbers.iter().position(|&n| n == number).ok_or_else(|| {
            TerrainError::invalid("scan", number, "not a scan of this set (see its files)")
        })?;
        Ok(self.paths(assets).swap_remove(i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_scans_split_into_training_and_held_out() {
        let all = testbed_scans().unwrap();
        assert_eq!(all, [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 19]);
        assert_eq!(training_scans().unwrap(), [1, 2, 3, 4, 5, 6, 7, 8, 9, 19]);
        assert!(HELD_OUT_SCANS.iter().all(|n| all.contains(n)));
    }

    #[test]
    fn scan_numbers_come_from_file_names() {
        assert_eq!(scan_number("scan_07.bmp"), Some(7));
        assert_eq!(scan_number("scan_19.png"), Some(19));
        assert_eq!(scan_number("scan_.bmp"), None);
        assert_eq!(scan_number("rock_07.bmp"), None);
        let set = ScanSet::testbed().unwrap();
        let p = set.path_of(Path::new("/a"), 11).unwrap();
        assert!(
            p.ends_with("terrain/testbed/scan_11.bmp"),
            "{}",
            p.display()
        );
        assert!(set.path_of(Path::new("/a"), 13).is_err());
    }
}
