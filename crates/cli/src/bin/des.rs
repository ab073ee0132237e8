//! `des`: the automata toolbox on files (see `docs/des.md`). Each subcommand lives in its own
//! module under `cli::commands`.
//!
//! Exit codes: 0 the command ran (also when a boolean answer is `false`), 2 bad input or a usage
//! error (clap's own code for usage errors), with one line on standard error.

use std::io::Write as _;
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::commands::Cli::parse();
    match cli::commands::run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line, whatever the message contains.
            let message = format!("{e:#}").replace(['\n', '\r'], " ");
            let _ = writeln!(std::io::stderr(), "des: {message}");
            ExitCode::from(2)
        }
    }
}
