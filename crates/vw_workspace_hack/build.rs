//! Empty: present so that cargo resolves this crate's `[build-dependencies]` (the host
//! feature pins, see Cargo.toml).

fn main() {}
