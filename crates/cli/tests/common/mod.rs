//! Helpers shared by the end-to-end tests: running the binaries, test data, scratch directories.
//! Each test crate uses some of them, hence the `dead_code` allowances.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `des` binary with `args`.
#[allow(dead_code)]
pub fn des(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_des"))
        .args(args)
        .output()
        .expect("the des binary runs")
}

/// The path of the test data file `name` (under `tests/data`).
#[allow(dead_code)]
pub fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

/// Runs the `simulate` binary with `args`.
#[allow(dead_code)]
pub fn simulate(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simulate"))
        .args(args)
        .output()
        .expect("the simulate binary runs")
}

/// A fresh empty directory under the test target directory.
#[allow(dead_code)]
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
