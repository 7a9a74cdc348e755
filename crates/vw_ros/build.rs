//! Points rosrust's message generator at the message definitions kept in `msg/`
//! (`<package>/msg/<Name>.msg`), so the `ros` feature builds without a ROS install.

fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    println!("cargo:rustc-env=ROSRUST_MSG_PATH={dir}/msg");
    println!("cargo:rerun-if-changed=msg");
    println!("cargo:rerun-if-changed=build.rs");
}
