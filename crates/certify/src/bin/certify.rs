//! `certify PATH...`: checks every certificate named (a `.cert` file, or a directory standing for
//! every `*.cert` in it) against the scenario file each names (relative to the current
//! directory), with crate `certify`. Prints one line per certificate; exit code 0 when every
//! certificate is valid, 1 when one is not (naming the condition, the state and the row), 2 for
//! bad input.

use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || args.iter().any(|a| a.starts_with('-')) {
        eprintln!("usage: certify PATH... (a certificate FILE.cert, or a DIR: every DIR/*.cert)");
        return ExitCode::from(2);
    }
    let paths: Vec<&Path> = args.iter().map(Path::new).collect();
    match certify::run_paths(&paths, &mut std::io::stdout()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("certify: {e}");
            ExitCode::from(2)
        }
    }
}
