//! One decision (batch 1) of an exported policy through tract, beside the same decision
//! through the Rust policy (`vw_policy::Agent`), on one core:
//! `cargo run --release -p vw_export --example bench_decision -- POLICY_DIR [REPEATS]`.
//! Exports the policy to a temporary directory first; prints the medians in microseconds.

use std::path::PathBuf;
use std::time::Instant;

use vw_export::{OnnxPolicy, export_policy};
use vw_policy::Agent;

fn median_us(mut f: impl FnMut(), repeats: usize) -> f64 {
    for _ in 0..repeats / 10 + 1 {
        f();
    }
    let mut t: Vec<f64> = (0..repeats)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(
        args.next()
            .ok_or("usage: bench_decision POLICY_DIR [REPEATS]")?,
    );
    let repeats: usize = args.next().map_or(Ok(2000), |r| r.parse())?;
    let assets = vw_terrain::asset_dir();
    let out = std::env::temp_dir().join(format!("vw-bench-onnx-{}", std::process::id()));
    let report = export_policy(&dir, &assets, &out)?;
    let agent = Agent::load(&dir, &assets)?;
    let tract = OnnxPolicy::load(&report.onnx, 64, agent.uses_tilt())?;
    let obs = vw_export::export::probe_observations(64, 1);
    let mut priors = agent.prior_bank(1);
    let rust = median_us(
        || {
            let _ = agent.act_batch(&obs, &mut priors);
        },
        repeats,
    );
    let onnx = median_us(
        || {
            let _ = tract.act(&obs);
        },
        repeats,
    );
    println!(
        "one decision, batch 1, median of {repeats}: tract {onnx:.1} us, Rust policy {rust:.1} us"
    );
    std::fs::remove_dir_all(&out)?;
    Ok(())
}
