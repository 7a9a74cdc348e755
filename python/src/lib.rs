//! `vertiwheel._core`: the native half of the `vertiwheel` Python package.
//!
//! Thin pyo3 wrappers around [`vw_env::RockCrawlEnv`], [`vw_env::VecEnv`] and the
//! trained policy ([`vw_policy::Agent`]), with the paper's latent observation encoded
//! here ([`latent`]); the
//! Gymnasium classes themselves (spaces, `render_mode`, info dicts, registration) are the
//! pure-Python `vertiwheel/__init__.py`. Observations leave Rust as numpy arrays that own
//! the Rust buffers (no per-element copies); stepping and resetting run with the GIL
//! released. Every Rust error becomes a Python exception (see [`errors`]); pyo3 turns any
//! panic into `pyo3_runtime.PanicException` rather than unwinding into the interpreter.

mod autoreset;
mod config;
mod env;
mod errors;
mod latent;
mod policy;
mod render;
mod vector;

use pyo3::prelude::*;

/// The module `vertiwheel._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ENV_ID", vw_env::ENV_ID)?;
    errors::register(m)?;
    m.add_class::<env::Env>()?;
    m.add_class::<vector::VecEnv>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(config::default_asset_dir, m)?)?;
    m.add_function(wrap_pyfunction!(config::terrain_presets, m)?)?;
    m.add_function(wrap_pyfunction!(config::default_config_toml, m)?)?;
    Ok(())
}
