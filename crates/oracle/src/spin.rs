//! SPIN as the second oracle: runs SPIN's breadth-first search on a Promela model and reads the
//! number of states it stored, for the tests that compare it with the checker's count
//! (`checker::promela`, `formation::promela`; DESIGN.md section 8). The verifier is generated
//! with `spin -a -o2` and compiled with `-DBFS -DNOREDUCE`, so SPIN stores every reachable state
//! of the model, without partial-order reduction.

use std::path::Path;
use std::process::Command;

/// Why SPIN gave no state count.
#[derive(Debug, thiserror::Error)]
pub enum SpinError {
    /// A file of the run could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// A step (`spin`, `cc`, `./pan`) did not start or failed.
    #[error("`{command}` failed: {output}")]
    Step {
        /// The command line.
        command: String,
        /// What it printed (standard output, then error), or why it did not start.
        output: String,
    },
    /// SPIN's output has no `states, stored` line that can be read.
    #[error("no state count in SPIN's output:\n{0}")]
    NoCount(String),
}

/// `Err` with the tool that is missing (`spin` or the C compiler `cc`), for a test's printed
/// reason to skip.
pub fn tools() -> Result<(), String> {
    for tool in ["spin", "cc"] {
        if Command::new(tool).arg("-V").output().is_err()
            && Command::new(tool).arg("--version").output().is_err()
        {
            return Err(format!(
                "`{tool}` is not installed (apt-get install spin gcc)"
            ));
        }
    }
    Ok(())
}

/// What a SPIN test calls first: `true` when SPIN and a C compiler are installed, otherwise
/// `false` after printing why the test skips.
pub fn for_tests() -> bool {
    match tools() {
        Ok(()) => true,
        Err(why) => {
            eprintln!("spin tests skipped: {why}");
            false
        }
    }
}

/// Writes `model` to `dir/model.pml`, runs SPIN's breadth-first search on it in `dir`, and
/// returns the number of states SPIN stored.
pub fn states_stored(dir: &Path, model: &str) -> Result<u64, SpinError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| SpinError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let file = dir.join("model.pml");
    std::fs::write(&file, model).map_err(io(&file))?;
    let run = |program: &str, args: &[&str]| -> Result<String, SpinError> {
        let command = format!("{program} {}", args.join(" "));
        let o = Command::new(program)
            .args(args)
            .current_dir(dir)
            .output()
            .map_err(|e| SpinError::Step {
                command: command.clone(),
                output: e.to_string(),
            })?;
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        if !o.status.success() {
            return Err(SpinError::Step {
                command,
                output: format!("{stdout}{}", String::from_utf8_lossy(&o.stderr)),
            });
        }
        Ok(stdout)
    };
    run("spin", &["-a", "-o2", "model.pml"])?;
    run("cc", &["-O1", "-DBFS", "-DNOREDUCE", "-o", "pan", "pan.c"])?;
    let out = run("./pan", &["-m1000000"])?;
    out.lines()
        .find(|l| l.contains("states, stored"))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .ok_or(SpinError::NoCount(out))
}
