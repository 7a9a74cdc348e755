//! Rust errors as Python exceptions.
//!
//! Every exception raised by `vertiwheel` derives from `vertiwheel.VertiwheelError` *and*
//! from the built-in exception a Python user would expect, so both `except ValueError`
//! and `except vertiwheel.VertiwheelError` work:
//!
//! | class          | also a              | raised for                                        |
//! |----------------|---------------------|---------------------------------------------------|
//! | `ConfigError`  | `ValueError`        | bad stage, unknown terrain, out-of-range config    |
//! | `ActionError`  | `ValueError`        | NaN / infinite action, wrong action shape or count |
//! | `ObservationError` | `ValueError`    | a policy given a wrong-shaped or non-finite observation |
//! | `AssetError`   | `FileNotFoundError` | a scan or config file that cannot be read          |
//! | `ResetNeeded`  | `RuntimeError`      | `step` before `reset` or after the episode ended   |
//! | `VertiwheelError` itself (a `RuntimeError`) | | anything else (no valid task, simulator) |
//!
//! The classes are made with Python's `type(name, bases, dict)` at import, because
//! `pyo3::create_exception!` takes a single base class.

use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use vw_env::EnvError;
use vw_terrain::TerrainError;

/// Which of the package's exception classes an error maps to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `VertiwheelError` (a `RuntimeError`).
    Base,
    /// `ConfigError` (a `ValueError`).
    Config,
    /// `ActionError` (a `ValueError`).
    Action,
    /// `ObservationError` (a `ValueError`).
    Observation,
    /// `AssetError` (a `FileNotFoundError`).
    Asset,
    /// `ResetNeeded` (a `RuntimeError`).
    Reset,
}

struct Classes {
    base: Py<PyType>,
    config: Py<PyType>,
    action: Py<PyType>,
    observation: Py<PyType>,
    asset: Py<PyType>,
    reset: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

fn make_class<'py>(
    py: Python<'py>,
    name: &str,
    doc: &str,
    bases: &[Bound<'py, PyType>],
) -> PyResult<Py<PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__doc__", doc)?;
    dict.set_item("__module__", "vertiwheel")?;
    let bases = PyTuple::new(py, bases)?;
    let class = py
        .get_type::<PyType>()
        .call1((name, bases, dict))?
        .cast_into::<PyType>()?;
    Ok(class.unbind())
}

fn classes(py: Python<'_>) -> PyResult<&Classes> {
    CLASSES.get_or_try_init(py, || {
        let base = make_class(
            py,
            "VertiwheelError",
            "Base class of every error raised by vertiwheel.",
            &[py.get_type::<PyRuntimeError>()],
        )?;
        let b = base.bind(py).clone();
        Ok(Classes {
            config: make_class(
                py,
                "ConfigError",
                "An invalid environment configuration (stage, terrain, config value).",
                &[b.clone(), py.get_type::<PyValueError>()],
            )?,
            action: make_class(
                py,
                "ActionError",
                "An invalid action: not finite, or the wrong shape.",
                &[b.clone(), py.get_type::<PyValueError>()],
            )?,
            observation: make_class(
                py,
                "ObservationError",
                "An observation a policy cannot act on: wrong crop shape, or not finite.",
                &[b.clone(), py.get_type::<PyValueError>()],
            )?,
            asset: make_class(
                py,
                "AssetError",
                "A data file (terrain scan, config file, policy) that cannot be read.",
                &[b.clone(), py.get_type::<PyFileNotFoundError>()],
            )?,
            reset: make_class(
                py,
                "ResetNeeded",
                "step() called before reset() or after the episode ended.",
                &[b, py.get_type::<PyRuntimeError>()],
            )?,
            base,
        })
    })
}

/// The class for `kind`.
pub fn class(py: Python<'_>, kind: Kind) -> PyResult<Bound<'_, PyType>> {
    let c = classes(py)?;
    let class = match kind {
        Kind::Base => &c.base,
        Kind::Config => &c.config,
        Kind::Action => &c.action,
        Kind::Observation => &c.observation,
        Kind::Asset => &c.asset,
        Kind::Reset => &c.reset,
    };
    Ok(class.bind(py).clone())
}

/// A Python exception of `kind` with `message`.
pub fn err(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| match class(py, kind) {
        Ok(class) => PyErr::from_type(class, message),
        Err(e) => e,
    })
}

/// The exception class an environment error belongs to.
pub fn kind_of(e: &EnvError) -> Kind {
    match e {
        EnvError::InvalidConfig { .. } | EnvError::ConfigParse { .. } => Kind::Config,
        EnvError::InvalidAction { .. } | EnvError::ActionCount { .. } => Kind::Action,
        EnvError::NeedsReset(_) => Kind::Reset,
        EnvError::Io { .. } => Kind::Asset,
        EnvError::Terrain(t) => match t {
            TerrainError::Io { .. } => Kind::Asset,
            TerrainError::UnknownPreset { .. }
            | TerrainError::InvalidParameter { .. }
            | TerrainError::PresetParse { .. }
            | TerrainError::InvalidExtent { .. }
            | TerrainError::InvalidHeightRange { .. } => Kind::Config,
            _ => Kind::Base,
        },
        EnvError::Sim(s) => match s {
            vw_sim::SimError::Io { .. } => Kind::Asset,
            vw_sim::SimError::InvalidConfig { .. }
            | vw_sim::SimError::InvalidModel { .. }
            | vw_sim::SimError::ModelParse { .. }
            // A start given in reset options that is not finite or off the map.
            | vw_sim::SimError::InvalidSpawn { .. } => Kind::Config,
            vw_sim::SimError::InvalidCommand { .. } => Kind::Action,
            _ => Kind::Base,
        },
        EnvError::NoValidTask { .. } | EnvError::Check(_) => Kind::Base,
        // EnvError is not exhaustive-marked, but new variants land here.
        #[allow(unreachable_patterns)]
        _ => Kind::Base,
    }
}

/// Converts an environment error; `context` says what was being done.
pub fn env_err(context: &str, e: &EnvError) -> PyErr {
    let mut message = format!("{context}: {e}");
    if let EnvError::Terrain(TerrainError::Io { .. }) = e {
        message.push_str(
            " (the terrain's data files were not found: pass assets=DIR, or set \
             VW_ASSET_DIR, to a directory holding terrain/testbed/*.bmp)",
        );
    }
    err(kind_of(e), message)
}

/// Registers the classes in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    for (name, kind) in [
        ("VertiwheelError", Kind::Base),
        ("ConfigError", Kind::Config),
        ("ActionError", Kind::Action),
        ("ObservationError", Kind::Observation),
        ("AssetError", Kind::Asset),
        ("ResetNeeded", Kind::Reset),
    ] {
        m.add(name, class(py, kind)?)?;
    }
    Ok(())
}
