//! Scripted drives: a list of (duration, speed, steering) segments.
//!
//! Text format, one segment per line: `duration_s speed_mps steering_deg` separated by
//! spaces or commas; `#` starts a comment. Example:
//!
//! ```text
//! # accelerate straight, then turn left
//! 2.0  1.0  0
//! 1.5  1.0  25
//! ```

use std::path::Path;

use crate::error::{Result, SimError};
use crate::state::DriveCommand;

/// One held command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// How long it is held (s).
    pub duration: f32,
    /// The command.
    pub command: DriveCommand,
}

/// A command script.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CommandScript {
    /// Segments in order.
    pub segments: Vec<Segment>,
}

/// Built-in scripts: name, description, text.
const PRESETS: &[(&str, &str, &str)] = &[
    ("straight", "3.5 s straight at 1 m/s", "3.5 1.0 0\n"),
    (
        "slalom",
        "1 m/s, steering +-25 deg every 1.5 s",
        "1.0 1.0 0\n1.5 1.0 25\n1.5 1.0 -25\n1.5 1.0 25\n1.5 1.0 -25\n",
    ),
    (
        "circle",
        "0.8 m/s at full left lock for 8 s",
        "8.0 0.8 30\n",
    ),
    (
        "crawl",
        "0.4 m/s straight for 8 s (rock crawling)",
        "8.0 0.4 0\n",
    ),
    (
        "stop_and_go",
        "1.5 m/s, brake, reverse, forward",
        "2.0 1.5 0\n1.0 0 0\n1.5 -0.6 0\n2.0 1.0 10\n",
    ),
];

impl CommandScript {
    /// Names and descriptions of the built-in scripts.
    pub fn presets() -> impl Iterator<Item = (&'static str, &'static str)> {
        PRESETS.iter().map(|(n, d, _)| (*n, *d))
    }

    /// A built-in script by name, if there is one.
    pub fn preset(name: &str) -> Option<Self> {
        PRESETS
            .iter()
            .find(|(n, _, _)| *n == name)
            .and_then(|(n, _, text)| Self::parse(text, n).ok())
    }

    /// A built-in script name, or else a script file path.
    pub fn preset_or_file(spec: &str) -> Result<Self> {
        match Self::preset(spec) {
            Some(s) => Ok(s),
            None => Self::from_file(spec),
        }
    }

    /// Reads a script file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses script text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self> {
        let err = |line: usize, message: String| SimError::Script {
            origin: origin.to_string(),
            line,
            message,
        };
        let mut segments = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let fields: Vec<&str> = line
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .collect();
            if fields.len() != 3 {
                return Err(err(
                    i + 1,
                    format!("expected `duration_s speed_mps steering_deg`, got {line:?}"),
                ));
            }
            let mut v = [0.0f32; 3];
            for (k, f) in fields.iter().enumerate() {
                v[k] = f
                    .parse::<f32>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| err(i + 1, format!("{f:?} is not a finite number")))?;
            }
            if v[0] <= 0.0 {
                return Err(err(i + 1, format!("duration {} must be > 0", v[0])));
            }
            segments.push(Segment {
                duration: v[0],
                command: DriveCommand::new(v[1], v[2].to_radians()),
            });
        }
        if segments.is_empty() {
            return Err(err(0, "no segments".into()));
        }
        Ok(Self { segments })
    }

    /// Total duration (s).
    pub fn duration(&self) -> f32 {
        self.segments.iter().map(|s| s.duration).sum()
    }

    /// The command for each control step of `control_dt` seconds.
    pub fn control_steps(&self, control_dt: f32) -> Vec<DriveCommand> {
        let mut out = Vec::new();
        let mut t_end = 0.0f64;
        for s in &self.segments {
            t_end += f64::from(s.duration);
            while ((out.len() as f64) + 0.5) * f64::from(control_dt) < t_end {
                out.push(s.command);
            }
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_expands() {
        let s = CommandScript::parse("# c\n1.0, 1.0, 0\n0.5 -0.5 10 # x\n", "t").unwrap();
        assert_eq!(s.segments.len(), 2);
        let steps = s.control_steps(0.1);
        assert_eq!(steps.len(), 15);
        assert!((steps[14].steering - 10f32.to_radians()).abs() < 1e-6);
        for (name, _) in CommandScript::presets() {
            assert!(CommandScript::preset(name).is_some(), "{name}");
        }
    }

    #[test]
    fn rejects_bad_lines() {
        let e = CommandScript::parse("1 nan 0\n", "f.txt")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("f.txt"), "{e}");
        assert!(CommandScript::parse("1 2\n", "f").is_err());
        assert!(CommandScript::parse("-1 2 0\n", "f").is_err());
    }
}
