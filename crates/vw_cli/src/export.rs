//! `vw export`: a trained end-to-end policy as `policy.onnx` + `policy.toml`
//! (docs/ONNX.md).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

/// Arguments of `vw export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Policy directory: a training checkpoint or a bundled policy (`assets/policy`).
    #[arg(long)]
    policy: PathBuf,
    /// Output directory; `policy.onnx` and `policy.toml` are written into it.
    #[arg(long)]
    out: PathBuf,
}

/// Exports, checks the written graph against the Rust policy, says what it wrote.
pub fn run(args: &ExportArgs, assets: &Path) -> anyhow::Result<()> {
    let report = vw_export::export_policy(&args.policy, assets, &args.out)
        .with_context(|| format!("exporting {}", args.policy.display()))?;
    println!(
        "wrote {} ({} bytes) and {}",
        report.onnx.display(),
        report.onnx_bytes,
        report.params.display()
    );
    println!(
        "checked with tract against the Rust policy on {} observations: largest action \
         difference {:.1e} (tolerance {:.0e})",
        report.check_samples,
        report.check_error,
        vw_export::TOLERANCE
    );
    Ok(())
}
