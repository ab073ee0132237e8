//! `des`: the automata toolbox on files (see `docs/des.md`). Each subcommand lives in its own
//! module under `cli::commands`.
//!
//! Exit codes (`docs/des.md`, "Contract"): 0 the command ran (also when a boolean answer is
//! `false` or `unknown`), 2 bad input or a usage error (clap's own code for usage errors), with
//! one line on standard error; 3 a limit (`--max-states`, `--memory`) stopped the construction
//! of a command's `-o OUT` result: no output is written, and standard error gets one line
//! `des: WHAT: unknown: REASON` (under `--json`, standard output gets one object with
//! `"verdict": "unknown"` and `"output": null` instead).

use std::io::Write as _;
use std::process::ExitCode;

use clap::Parser as _;

fn main() -> ExitCode {
    let cli = match cli::commands::Cli::try_parse() {
        Ok(cli) => cli,
        // A flag's value that does not parse (`--memory 12X`) is bad input: one line.
        Err(e) if e.kind() == clap::error::ErrorKind::ValueValidation => {
            let text = e.to_string();
            let first = text.lines().next().unwrap_or_default();
            let message = first.strip_prefix("error: ").unwrap_or(first);
            let _ = writeln!(std::io::stderr(), "des: {message}");
            return ExitCode::from(2);
        }
        Err(e) => e.exit(),
    };
    let Err(e) = cli::commands::run(&cli) else {
        return ExitCode::SUCCESS;
    };
    match e.downcast::<cli::budget::Stopped>() {
        Ok(stopped) => {
            if cli.json {
                let _ = writeln!(std::io::stdout(), "{}", stopped.to_json());
            } else {
                let message = stopped.to_string().replace(['\n', '\r'], " ");
                let _ = writeln!(std::io::stderr(), "des: {message}");
            }
            ExitCode::from(3)
        }
        Err(e) => {
            // One line, whatever the message contains.
            let message = format!("{e:#}").replace(['\n', '\r'], " ");
            let _ = writeln!(std::io::stderr(), "des: {message}");
            ExitCode::from(2)
        }
    }
}
