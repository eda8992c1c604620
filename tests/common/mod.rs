//! Helpers the command-line tests share.
#![allow(dead_code)]

use std::process::{Command, Output};

use serde_json::Value;

/// Runs `tinker ARGS` from the source tree; it must succeed.
pub fn run_tinker(args: &[&str]) -> Output {
    run_tinker_in(std::path::Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

/// Runs `tinker ARGS` from `dir`; it must succeed.
pub fn run_tinker_in(dir: &std::path::Path, args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the tinker binary runs");
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs `tinker ARGS`, which must succeed and print one JSON object.
pub fn tinker(args: &[&str]) -> Value {
    serde_json::from_slice(&run_tinker(args).stdout).expect("one JSON object")
}

/// A scratch directory for this test process.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tinker-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
