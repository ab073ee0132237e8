//! Helpers shared by the `simulate` end-to-end tests: running the binary, scratch directories.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `simulate` binary with `args`.
pub fn simulate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simulate"))
        .args(args)
        .output()
        .expect("the simulate binary runs")
}

/// A fresh empty directory under the test target directory.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
