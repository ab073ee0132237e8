//! `certify DIR`: checks every certificate (`*.cert`) in DIR against the scenario file each
//! names (relative to the current directory), with crate `certify`. Prints one line per
//! certificate; exit code 0 when every certificate is valid, 1 when one is not (naming the
//! condition, the state and the row), 2 for bad input.

use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir] = args.as_slice() else {
        eprintln!("usage: certify DIR (checks every DIR/*.cert)");
        return ExitCode::from(2);
    };
    match certify::run_dir(Path::new(dir), &mut std::io::stdout()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("certify: {e}");
            ExitCode::from(2)
        }
    }
}
