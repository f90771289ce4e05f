//! Helpers shared by the end-to-end tests of the `hsim` binary.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the `hsim` binary with `args` and returns its output.
pub fn hsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hsim"))
        .args(args)
        .output()
        .expect("run hsim")
}

/// A fresh, empty temporary folder for one test (`suite` and `tag` keep tests apart).
pub fn tmpdir(suite: &str, tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hsim-{suite}-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
