//! Clocks and statistics shared by the `vw bench` commands.

use std::time::Instant;

/// CPU time of the calling thread (s), from `/proc/thread-self/schedstat` (Linux).
pub(crate) fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Resident memory of this process (bytes), from `/proc/self/status` (Linux).
pub(crate) fn rss_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The median (the upper one of an even count); NaN for no values.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Wall and thread-CPU time of the timed stretches of a loop: `resume` and `pause`
/// around each one, so that untimed work between them (resets, respawns) is left out
/// and the CPU clock is read only at those boundaries, never inside the timed work.
#[derive(Debug)]
pub(crate) struct Stopwatch {
    wall_s: f64,
    cpu_s: Option<f64>,
    started: Option<(Instant, Option<f64>)>,
}

impl Stopwatch {
    /// A stopped watch at zero.
    pub(crate) fn new() -> Self {
        Self {
            wall_s: 0.0,
            cpu_s: Some(0.0),
            started: None,
        }
    }

    /// Starts a timed stretch (no-op if running).
    pub(crate) fn resume(&mut self) {
        if self.started.is_none() {
            self.started = Some((Instant::now(), thread_cpu_s()));
        }
    }

    /// Ends the timed stretch (no-op if stopped).
    pub(crate) fn pause(&mut self) {
        if let Some((t0, c0)) = self.started.take() {
            self.wall_s += t0.elapsed().as_secs_f64();
            self.cpu_s = match (self.cpu_s, c0, thread_cpu_s()) {
                (Some(sum), Some(a), Some(b)) => Some(sum + (b - a)),
                _ => None,
            };
        }
    }

    /// Timed wall seconds.
    pub(crate) fn wall_s(&self) -> f64 {
        self.wall_s
    }

    /// Timed CPU seconds of this thread (`None` where the OS does not say).
    pub(crate) fn cpu_s(&self) -> Option<f64> {
        self.cpu_s
    }
}
