//! Shared by the CLI test files: run the `vw` binary built for this test run.
#![allow(clippy::expect_used, dead_code)] // a failure to spawn is a test failure; not every file uses every helper

use std::process::{Command, Output};

/// Runs `vw` with `args` and waits for it.
pub fn vw(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vw"))
        .args(args)
        .output()
        .expect("vw runs")
}

/// Its stderr, as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}
