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

/// A tiny `vw train` config of the `rl` learner (no prior, no warm start): 2 envs x 16
/// steps an iteration (32 samples), no validation; `total_steps` in all, a checkpoint
/// every `checkpoint_every` iterations.
pub fn tiny_train_config(total_steps: usize, checkpoint_every: usize) -> String {
    format!(
        "total_steps = {total_steps}\n\
         checkpoint_every = {checkpoint_every}\n\
         [ppo]\n\
         num_envs = 2\n\
         num_steps = 16\n\
         num_minibatches = 2\n\
         update_epochs = 2\n\
         [validation]\n\
         every = 0\n"
    )
}
