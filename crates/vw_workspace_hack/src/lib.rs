//! No code: this crate only pins dependency features (see its Cargo.toml), so that the
//! default build and the `ros` build share their compiled dependencies.
