//! Records the git revision, where one is known, for the logs' metadata and `hsim --version`.
use std::process::Command;

fn main() {
    let rev = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    println!("cargo:rustc-env=HSIM_GIT_REVISION={rev}");
    let version = std::env::var("CARGO_PKG_VERSION").unwrap_or_default();
    let long = if rev.is_empty() {
        format!("{version} (git revision unknown)")
    } else {
        format!("{version} (git {rev})")
    };
    println!("cargo:rustc-env=HSIM_LONG_VERSION={long}");
    println!("cargo:rerun-if-changed=../../.git/HEAD");
    println!("cargo:rerun-if-changed=../../.git/refs");
}
