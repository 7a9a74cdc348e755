//! Episode files to rerun recordings (`.rrd`), through the pinned Python `rerun-sdk`.
//!
//! The converter is `python/vertiwheel/recording.py`, compiled into `vw` and run with
//! `$VW_PYTHON` (default `python3`), which needs only `numpy` and the pinned
//! `rerun-sdk` ([`RERUN_SDK`]); the Rust `rerun` crate would add about 520 crates
//! (gRPC, TLS, Arrow) to the build (README, "Dependencies").

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::error::{RecordError, Result};

/// The converter's source, run with `python -c`.
pub const CONVERTER: &str = include_str!("../../../python/vertiwheel/recording.py");

/// The rerun SDK (and viewer) version recordings are written with.
pub const RERUN_SDK: &str = "0.46.1";

/// The Python interpreter to run the converter with: `$VW_PYTHON`, or `python3`.
pub fn python() -> PathBuf {
    std::env::var_os("VW_PYTHON").map_or_else(|| PathBuf::from("python3"), PathBuf::from)
}

/// Converts each `(episode file, rrd)` pair in one Python process.
pub fn episodes_to_rrd(pairs: &[(PathBuf, PathBuf)]) -> Result<()> {
    if pairs.is_empty() {
        return Ok(());
    }
    let py = python();
    let mut cmd = Command::new(&py);
    cmd.arg("-c").arg(CONVERTER).arg("convert");
    for (episode, rrd) in pairs {
        cmd.arg(episode).arg(rrd);
    }
    run(cmd, &py)
}

fn install_hint() -> String {
    format!(
        "a Python with numpy and rerun-sdk=={RERUN_SDK} (`pip install rerun-sdk=={RERUN_SDK} \
         numpy`, or `pip install './python[record]'`); set VW_PYTHON to its interpreter"
    )
}

fn spawn_error(py: &Path, e: &std::io::Error) -> RecordError {
    RecordError::Converter(format!(
        "cannot run `{}` ({e}): recordings need {}",
        py.display(),
        install_hint()
    ))
}

fn failed(py: &Path, stderr: &[u8]) -> RecordError {
    let stderr = String::from_utf8_lossy(stderr);
    let last = stderr.trim().lines().last().unwrap_or("").to_string();
    RecordError::Converter(format!(
        "the rerun converter ({}) failed: {last}\n(recordings need {})",
        py.display(),
        install_hint()
    ))
}

fn run(mut cmd: Command, py: &Path) -> Result<()> {
    let out = cmd.output().map_err(|e| spawn_error(py, &e))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(failed(py, &out.stderr))
    }
}

/// A converter process that turns episode files into `.rrd`s as they are handed to it,
/// while the caller goes on (its Python start-up and conversions overlap the
/// evaluation).
#[derive(Debug)]
pub struct StreamConverter {
    py: PathBuf,
    child: Child,
    stdin: Option<ChildStdin>,
}

impl StreamConverter {
    /// Starts `$VW_PYTHON -c <converter> stream`; a missing interpreter is an error now.
    pub fn start() -> Result<Self> {
        let py = python();
        let mut child = Command::new(&py)
            .arg("-c")
            .arg(CONVERTER)
            .arg("stream")
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| spawn_error(&py, &e))?;
        let stdin = child.stdin.take();
        Ok(Self { py, child, stdin })
    }

    /// Queues `episode` to be written as `rrd`. A converter that already stopped shows
    /// here as a broken pipe; [`StreamConverter::finish`] then says why.
    pub fn send(&mut self, episode: &Path, rrd: &Path) -> Result<()> {
        let (Some(e), Some(r)) = (episode.to_str(), rrd.to_str()) else {
            return Err(RecordError::Converter(format!(
                "paths must be UTF-8 without tabs: {}",
                episode.display()
            )));
        };
        let stdin = self
            .stdin
            .as_mut()
            .ok_or_else(|| RecordError::Converter("converter already finished".into()))?;
        writeln!(stdin, "{e}\t{r}")
            .and_then(|()| stdin.flush())
            .map_err(|_| RecordError::Converter("the rerun converter stopped early".into()))
    }

    /// Waits for every queued conversion; an error if any failed.
    pub fn finish(mut self) -> Result<()> {
        drop(self.stdin.take());
        let out = self
            .child
            .wait_with_output()
            .map_err(|e| spawn_error(&self.py, &e))?;
        if out.status.success() {
            Ok(())
        } else {
            Err(failed(&self.py, &out.stderr))
        }
    }
}
