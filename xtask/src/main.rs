//! `cargo xtask`: project automation (matklad's xtask pattern: automation in Rust, not shell).
//!
//! - `cargo xtask test [ARGS...]`: sets up the libFAUDES oracle (a Python venv `.venv` at the
//!   repository root with `faudes` installed, created when missing), then runs every test of the
//!   workspace (`cargo test --workspace --no-fail-fast --all-targets`, then the doc tests) with
//!   `AVIARY_FAUDES_PYTHON` pointing at the venv and `AVIARY_REQUIRE_ORACLE=1`, so that the
//!   differential tests run and cannot silently skip. `ARGS` go to both `cargo test` runs.
//! - `cargo xtask oracle-setup`: only the venv part.
//! - `cargo xtask bench-compare [ARGS...]`: runs `benches/compare_faudes.py` (the transfer line,
//!   ours against libFAUDES on the same files) with the venv's Python.
//!
//! See docs/oracle.md.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};

/// The libFAUDES Python bindings the oracle is tested with.
const FAUDES_REQUIREMENT: &str = "faudes==2.34.5";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (cmd, rest) = match args.split_first() {
        Some((c, r)) => (c.as_str(), r),
        None => ("help", &[][..]),
    };
    let outcome = match cmd {
        "test" => test(rest),
        "oracle-setup" => oracle_python().map(|p| {
            println!("libFAUDES oracle ready: {}", p.display());
            true
        }),
        "bench-compare" => bench_compare(rest),
        "help" | "--help" | "-h" => {
            print_usage();
            Ok(true)
        }
        other => {
            eprintln!("xtask: unknown command '{other}'");
            print_usage();
            return ExitCode::from(2);
        }
    };
    match outcome {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("xtask: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn print_usage() {
    eprintln!(
        "usage: cargo xtask <command>\n\
         \n\
         commands:\n  \
           test [ARGS...]           set up the libFAUDES oracle (.venv), run every test\n  \
           oracle-setup             only create .venv with faudes\n  \
           bench-compare [ARGS...]  transfer line: ours vs libFAUDES (benches/compare_faudes.py)"
    );
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the repository root")
        .to_path_buf()
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

fn imports_faudes(python: &Path) -> bool {
    Command::new(python)
        .args(["-c", "import faudes"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn run(cmd: &mut Command, what: &str) -> Result<bool> {
    let status = cmd
        .status()
        .with_context(|| format!("cannot start {what}"))?;
    Ok(status.success())
}

/// The venv's Python with `faudes` importable, creating `.venv` and installing `faudes` when
/// needed.
fn oracle_python() -> Result<PathBuf> {
    let root = repo_root();
    let venv = root.join(".venv");
    let python = venv.join("bin/python");
    if python.exists() && imports_faudes(&python) {
        return Ok(python);
    }
    if !python.exists() {
        eprintln!("xtask: creating the oracle venv {}", venv.display());
        let ok = run(
            Command::new("python3").args(["-m", "venv"]).arg(&venv),
            "python3 -m venv",
        )
        .context("python3 is needed for the libFAUDES oracle")?;
        if !ok || !python.exists() {
            // A half-made venv (ensurepip missing) would make every later run fail the same way.
            let _ = std::fs::remove_dir_all(&venv);
            bail!(
                "`python3 -m venv {}` failed; on Debian/Ubuntu install the venv module with \
                 `apt-get install python3-venv` and rerun",
                venv.display()
            );
        }
    }
    eprintln!(
        "xtask: installing {FAUDES_REQUIREMENT} into {}",
        venv.display()
    );
    let ok = run(
        Command::new(&python).args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            FAUDES_REQUIREMENT,
        ]),
        "pip",
    )?;
    if !ok {
        bail!(
            "`{} -m pip install {FAUDES_REQUIREMENT}` failed (is PyPI reachable?)",
            python.display()
        );
    }
    if !imports_faudes(&python) {
        bail!(
            "{} still cannot `import faudes` after installing it",
            python.display()
        );
    }
    Ok(python)
}

fn test(args: &[String]) -> Result<bool> {
    let python = oracle_python()?;
    eprintln!("xtask: libFAUDES oracle: {}", python.display());
    let root = repo_root();
    let mut all_ok = true;
    for (what, selection) in [
        ("unit, integration and oracle tests", "--all-targets"),
        ("doc tests", "--doc"),
    ] {
        eprintln!("xtask: cargo test --workspace {selection} ({what})");
        let ok = run(
            Command::new(cargo())
                .current_dir(&root)
                .args(["test", "--workspace", "--no-fail-fast", selection])
                .args(args)
                .env("AVIARY_FAUDES_PYTHON", &python)
                .env("AVIARY_REQUIRE_ORACLE", "1"),
            "cargo test",
        )?;
        if !ok {
            eprintln!("xtask: {what} FAILED");
            all_ok = false;
        }
    }
    if all_ok {
        eprintln!("xtask: all tests passed (libFAUDES oracle tests included)");
    }
    Ok(all_ok)
}

fn bench_compare(args: &[String]) -> Result<bool> {
    let python = oracle_python()?;
    let root = repo_root();
    run(
        Command::new(&python)
            .current_dir(&root)
            .arg(root.join("benches/compare_faudes.py"))
            .args(args),
        "benches/compare_faudes.py",
    )
}
